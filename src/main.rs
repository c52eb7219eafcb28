//! The `gelcad` command line: parses arguments, calls the library, prints. No physics here.
//!
//! Exit codes: 0 success, 1 a run that failed (or a capability that is missing), 2 bad input.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use gelcad::design::{self, LoadedDesign, Override};
use gelcad::output::Artifacts;
use gelcad::pipeline::{self, StageStatus};
use gelcad::sim::{Progress, Silent};

#[derive(Parser)]
#[command(
    name = "gelcad",
    version,
    about = "Design, simulate and mold electroactive polymer gel robots",
    long_about = "Design, simulate and mold electroactive polymer gel robots.\n\n\
        Exit codes: 0 success, 1 a failed run, 2 bad input (the message names file, line and key)."
)]
struct Cli {
    /// No progress bars or summaries on stderr (errors are still printed).
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Args, Clone, Default)]
struct SetArgs {
    /// Override a design value: dotted.path=value in TOML syntax (repeatable),
    /// e.g. --set simulate.dt=0.5 --set material.adsorption=2.4e-2
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
}

#[derive(Subcommand)]
enum Command {
    /// The main job: simulate, plot and emit molds for DESIGN (or the embedded default design)
    /// into ./gelcad-out/<name>/.
    Run {
        /// Design file (TOML). Without it, the embedded default design (cross-plate) runs.
        design: Option<PathBuf>,
        /// Output folder [default: ./gelcad-out/<design name>]
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        set: SetArgs,
    },
    /// Check design files and report every problem with file, line and column.
    Check {
        /// Design files (TOML).
        #[arg(required = true)]
        designs: Vec<PathBuf>,
        #[command(flatten)]
        set: SetArgs,
    },
    /// Simulate DESIGN and write result.json (plus CSV and plots) into --out.
    Simulate {
        /// Design file (TOML).
        design: PathBuf,
        /// Output folder [default: ./gelcad-out/<design name>]
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also run N seeds of `simulate.scatter` (from its seed on) and write the spread of
        /// every observable's final value to seeds.json and seeds.csv.
        #[arg(long, value_name = "N")]
        seeds: Option<u64>,
        #[command(flatten)]
        set: SetArgs,
    },
    /// Write the mold STL files and mold.json for DESIGN.
    Mold {
        /// Design file (TOML).
        design: PathBuf,
        /// Output folder for the STL files and mold.json (created if needed).
        #[arg(long)]
        out: PathBuf,
        /// Fail (exit 1, write only mold.json) when a manufacturability check fails.
        #[arg(long)]
        strict: bool,
        /// Mold kind, over the design's mold.kind [default: from the design; auto chooses by
        /// the faces: both flat → spacer, one flat → open, none → two-part]
        #[arg(long, value_enum)]
        kind: Option<KindArg>,
        #[command(flatten)]
        set: SetArgs,
    },
    /// Plot the electric field of a program step, or print it at probe points.
    Field {
        /// Design file (TOML).
        design: PathBuf,
        /// Program step (counted from 1).
        #[arg(long, default_value_t = 1)]
        step: usize,
        /// Output folder for field-stepN.png and field-stepN.csv (created if needed).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Points "x,y,z;x,y,z;..." (mm): print x,y,z,phi,ix,iy,iz as CSV on stdout
        /// (V, mA/mm²).
        #[arg(long, allow_hyphen_values = true)]
        probe: Option<String>,
        #[command(flatten)]
        set: SetArgs,
    },
    /// Write the 3-D body mesh of DESIGN (VTK: lattice.vtk hexahedra, surface.vtk tagged faces).
    Mesh {
        /// Design file (TOML).
        design: PathBuf,
        /// Output folder (created if needed).
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        set: SetArgs,
    },
    /// Simulate several designs and tabulate their final observables side by side (the runs
    /// go over the cores and share a field where the electrodes are the same; same files
    /// whatever the thread count, RAYON_NUM_THREADS).
    Compare {
        /// Design files (TOML), two or more.
        #[arg(required = true, num_args = 2..)]
        designs: Vec<PathBuf>,
        /// Output folder: the table (printed, and comparison.csv, comparison.md), compare.csv
        /// (every final value), overlay.png, filmstrips-iso.png and -side.png, index.html,
        /// and each design's results in its own folder.
        #[arg(long)]
        out: PathBuf,
        /// Also run N seeds of each design's `simulate.scatter` and write compare-seeds.csv
        /// (each observable's spread per design) and each design's seeds.json and seeds.csv.
        #[arg(long, value_name = "N")]
        seeds: Option<u64>,
        #[command(flatten)]
        set: SetArgs,
    },
    /// Simulate DESIGN over a grid of one or two of its numbers (--grid), or for each value of
    /// one (--param with --values), and tabulate the observables (the runs go over the cores
    /// and share the field; same files whatever the thread count).
    #[command(
        after_help = "With --grid (a phase diagram): each cell is written to DIR/cells/ as it \
        finishes, so a rerun into the same DIR runs only the cells that are missing or failed \
        (and a new --score re-scores finished cells without running them). Writes sweep.csv \
        (one row per cell: the values, score, pass, model, final values, error) and, with \
        --score, heatmap.png with the criterion's boundary and the score table on stdout. \
        A score is an expression over the observables: X (final value), X_max, X_min, \
        X_tmax, X_tmin (extremes and when they are first reached), t_end and at(\"X\", t), \
        e.g. --score 'turned_over > 0.5' or --score center_height_max --boundary 4.\n\n\
        Example: gelcad sweep designs/beam-turnover.toml \
        --grid 'program.step[0].duration=10:100:10' \
        --grid 'program.step[1].duration=10:50:10' --score 'turned_over > 0.5' --out DIR"
    )]
    Sweep {
        /// Design file (TOML).
        design: PathBuf,
        /// An axis of the grid: PATH=LO:HI:STEP or PATH=V1,V2,… (TOML values), e.g.
        /// 'program.step[0].duration=10:100:10' (once or twice)
        #[arg(long = "grid", value_name = "PATH=VALUES", conflicts_with_all = ["param", "values"])]
        grid: Vec<String>,
        /// What to map: an expression over the observables (see below); a comparison makes
        /// each cell pass or fail
        #[arg(long, requires = "grid", allow_hyphen_values = true)]
        score: Option<String>,
        /// A numeric score's criterion: cells scoring at least this pass, and the map draws
        /// the boundary between them and the rest
        #[arg(long, requires = "score", allow_hyphen_values = true)]
        boundary: Option<f64>,
        /// Run on this many threads [default: every core]
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
        jobs: Option<u16>,
        /// Dotted path of the one parameter of a list sweep, e.g. material.adsorption
        #[arg(long, required_unless_present = "grid", requires = "values")]
        param: Option<String>,
        /// The list sweep's values in TOML syntax, comma-separated, e.g. 0.015,0.02,0.025
        /// (commas inside [..], {..} or quotes belong to the value: --values
        /// '[1,1,1],[1.2,1.2,1]')
        #[arg(long, requires = "param")]
        values: Vec<String>,
        /// Output folder for sweep.csv and the cells (a list sweep: each value's results).
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        set: SetArgs,
    },
    /// Calibrate design numbers from observations: one --param from one --observe by a map
    /// and bisection (e.g. the solution's conductivity from the starfish's centre height after
    /// its 40 s preparation), or several together against observations of several scenes by
    /// least squares.
    #[command(
        after_help = "One --param and one --observe: the value for which the observable \
        takes the observed value at the observed time (a map on a √2 grid, then bisection).\n\n\
        Several: least squares on the relative residuals (model − observed)/|observed| (or over \
        a tolerance, ±TOL), Levenberg–Marquardt on ln(parameter), each step's scenes and \
        Jacobian columns run in parallel. Each observation names its scene (DESIGN:...) or \
        uses the positional DESIGN; --set applies to every scene. Prints the fitted values with \
        their uncertainty (from the Jacobian at the solution), each observation's residual and \
        the correlation matrix, and says which parameters the observations do not \
        determine.\n\n\
        Writes calibration.json (everything, every run) and material.toml (the tables to paste \
        into a design, with their provenance). A joint fit whose parameters are not all \
        determined, or that did not converge, writes calibration.json only and exits 1."
    )]
    Calibrate {
        /// Design file (TOML): the scene of every observation that names no design.
        design: Option<PathBuf>,
        /// Dotted path of a positive number to fit, e.g. solution.conductivity (repeatable:
        /// the parameters are fitted together)
        #[arg(long = "param", required = true, value_name = "PATH")]
        params: Vec<String>,
        /// Hold the ratio A/B at its start value, the one of A and B given as --param carrying
        /// the other: --param material.youngs_modulus --tie
        /// material.youngs_modulus/material.density moves E and ρ along the cantilever table's
        /// E/ρ line (docs/physics.md §3.4) (repeatable)
        #[arg(long = "tie", value_name = "A/B")]
        ties: Vec<String>,
        /// An observation [DESIGN:]OBSERVABLE@TIME=VALUE[±TOL], e.g. center_height@40=6 or
        /// designs/beam-uniform.toml:tip_x@30=12.3±0.2 (s, and the observable's unit: mm or
        /// rad; ±3% is relative; +- for ±) (repeatable)
        #[arg(long = "observe", required = true, value_name = "OBSERVATION")]
        observe: Vec<String>,
        /// Output folder for calibration.json and material.toml.
        #[arg(long)]
        out: PathBuf,
        /// Joint fits: at most this many Levenberg–Marquardt steps.
        #[arg(long, default_value_t = 30, value_name = "N")]
        max_iterations: usize,
        #[command(flatten)]
        set: SetArgs,
    },
    /// Search polarity strings for a shape (docs/physics.md §6.2): every string of --length
    /// symbols at every --intervals value, run in parallel (resumable in DIR/cells), ranked by
    /// a performance function or an expression; writes ranking.csv, best.toml (the design with
    /// the best string, runnable) and best.png (its filmstrip).
    #[command(
        after_help = "--score f1, f2, f3, f01 or f10 ranks by the book's performance functions \
        of the final tangent angles (C, S, E, J, L; kinematic scenes): a string and its \
        complement then run once, the complement scored on the mirrored shape. Any other \
        --score is an expression over the observables as for sweep --grid, and every string \
        runs. The strings are driven at the base design's first step's current density (or \
        voltage), one step per symbol.\n\n\
        Example (the book's E): gelcad search designs/wave-formation.toml --set \
        'program.step[0].current_density=0.1' --length 8 --intervals 10:120:10 --score f3 --out DIR"
    )]
    Search {
        /// Base design file (TOML): a uniform field; its program is replaced by each string.
        design: PathBuf,
        /// Symbols per string.
        #[arg(long, default_value_t = 8)]
        length: u32,
        /// Seconds per symbol: LO:HI:STEP or a list, e.g. 10:120:10 or 30,60,90.
        #[arg(long, allow_hyphen_values = true)]
        intervals: String,
        /// f1, f2, f3, f01, f10, or an expression over the observables (higher is better).
        #[arg(long, allow_hyphen_values = true)]
        score: String,
        /// Run on this many threads [default: every core]
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
        jobs: Option<u16>,
        /// Output folder for ranking.csv, best.toml, best.png and the cells.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        set: SetArgs,
    },
    /// Simulate DESIGN and write the open-loop schedule it followed (times and voltages per
    /// held interval, CSV) for hardware: `until` events and operators placed at the gel become
    /// the times and electrodes of this run.
    ExportProgram {
        /// Design file (TOML).
        design: PathBuf,
        /// The CSV file to write (columns: docs/result-format.md, `program.csv`).
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        set: SetArgs,
    },
    /// Run every observation of the book gelcad can simulate and judge it: one table of
    /// observation, section, book value, gelcad value, tolerance, pass/fail and wall time.
    Scorecard(ScorecardArgs),
    /// Identify adsorption a and dissociation d from an observed tip time series.
    Fit {
        /// CSV with header t,tip_angle or t,tip_x,tip_y
        obs: PathBuf,
        /// Design of the identification experiment [default: the embedded beam-identify].
        #[arg(long)]
        design: Option<PathBuf>,
        /// Output folder for fit.json and material.toml.
        #[arg(long)]
        out: PathBuf,
        /// One-point calibration, e.g. x@30=12.3 (tip x = 12.3 mm at 30 s), d held fixed.
        #[arg(long)]
        one_point: Option<String>,
        #[command(flatten)]
        set: SetArgs,
    },
}

/// `gelcad scorecard`'s arguments.
#[derive(Args)]
struct ScorecardArgs {
    /// Run only the checks marked quick (the kinematic ones and the cheapest lattice scenes).
    #[arg(long)]
    quick: bool,
    /// Run only these observations (ids as in the table's first column; repeatable).
    #[arg(long, value_name = "ID")]
    only: Vec<String>,
    /// Output folder for scorecard.json, scorecard.csv and scorecard.md.
    #[arg(long)]
    out: PathBuf,
    /// Also replace the table between the scorecard markers of this Markdown file (the full
    /// card only: not with --quick or --only), e.g. docs/VALIDATION.md.
    #[arg(long)]
    doc: Option<PathBuf>,
    /// Exit 1 when an observation fails or a scene errs.
    #[arg(long)]
    strict: bool,
    /// Applied to every scene of the card (a mechanism or a parameter tried on all of it,
    /// e.g. --set material.saturation=0.5); not with --doc.
    #[command(flatten)]
    set: SetArgs,
}

/// Mold kinds on the command line.
#[derive(Clone, Copy, clap::ValueEnum)]
enum KindArg {
    Open,
    TwoPart,
    Spacer,
}

/// A failure with its exit code.
enum Failure {
    /// Bad input: exit 2.
    Input(String),
    /// A run that could not be completed: exit 1.
    Run(String),
}

type CmdResult = Result<(), Failure>;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let quiet = cli.quiet;
    let outcome = match cli.command {
        Command::Run { design, out, set } => cmd_run(design.as_deref(), out, &set, quiet),
        Command::Check { designs, set } => cmd_check(&designs, &set, quiet),
        Command::Simulate {
            design,
            out,
            seeds,
            set,
        } => cmd_simulate(&design, out, seeds, &set, quiet),
        Command::Mold {
            design,
            out,
            strict,
            kind,
            set,
        } => cmd_mold(&design, &out, strict, kind, &set, quiet),
        Command::Field {
            design,
            step,
            out,
            probe,
            set,
        } => cmd_field(&design, step, out, probe.as_deref(), &set, quiet),
        Command::Mesh { design, out, set } => cmd_mesh(&design, &out, &set, quiet),
        Command::Search {
            design,
            length,
            intervals,
            score,
            jobs,
            out,
            set,
        } => cmd_search(
            &design,
            &SearchArgs {
                length,
                intervals: &intervals,
                score: &score,
                jobs: jobs.map(usize::from),
            },
            &out,
            &set,
            quiet,
        ),
        Command::ExportProgram { design, out, set } => {
            cmd_export_program(&design, &out, &set, quiet)
        }
        Command::Compare {
            designs,
            out,
            seeds,
            set,
        } => cmd_compare(&designs, &out, seeds, &set, quiet),
        Command::Sweep {
            design,
            grid,
            score,
            boundary,
            jobs,
            param,
            values,
            out,
            set,
        } => match param {
            Some(param) => cmd_sweep(&design, &param, &values, &out, &set, quiet),
            None => cmd_grid(
                &design,
                &GridArgs {
                    grid: &grid,
                    score: score.as_deref(),
                    boundary,
                    jobs: jobs.map(usize::from),
                },
                &out,
                &set,
                quiet,
            ),
        },
        Command::Calibrate {
            design,
            params,
            ties,
            observe,
            out,
            max_iterations,
            set,
        } => cmd_calibrate(
            design.as_deref(),
            &Calibrate {
                params: &params,
                ties: &ties,
                observe: &observe,
                max_iterations,
            },
            &out,
            &set,
            quiet,
        ),
        Command::Scorecard(args) => cmd_scorecard(&args, quiet),
        Command::Fit {
            obs,
            design,
            out,
            one_point,
            set,
        } => cmd_fit(
            &obs,
            design.as_deref(),
            &out,
            one_point.as_deref(),
            &set,
            quiet,
        ),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(msg)) => {
            eprintln!("{msg}");
            ExitCode::from(2)
        }
        Err(Failure::Run(msg)) => {
            eprintln!("{msg}");
            ExitCode::from(1)
        }
    }
}

fn overrides(set: &SetArgs) -> Result<Vec<Override>, Failure> {
    set.set
        .iter()
        .map(|s| Override::parse(s).map_err(|e| Failure::Input(format!("error: {e}"))))
        .collect()
}

/// Loads DESIGN (or the embedded default) with the --set overrides.
fn load(path: Option<&Path>, set: &SetArgs) -> Result<LoadedDesign, Failure> {
    let ov = overrides(set)?;
    let loaded = match path {
        Some(p) => pipeline::load_file(p, &ov),
        None => pipeline::load_default(&ov),
    };
    loaded.map_err(|e| Failure::Input(e.to_string()))
}

fn default_out(out: Option<PathBuf>, loaded: &LoadedDesign) -> PathBuf {
    out.unwrap_or_else(|| Path::new("gelcad-out").join(&loaded.design.name))
}

fn write(files: &Artifacts, dir: &Path, quiet: bool) -> CmdResult {
    let written = files
        .write_to(dir)
        .map_err(|e| Failure::Run(format!("error: {e}")))?;
    if !quiet {
        for p in written {
            eprintln!("  wrote {}", p.display());
        }
    }
    Ok(())
}

/// The output folder's writability, checked after the design loads and before anything runs:
/// a calibration of 25 simulations should not find an unwritable `--out` at its end.
fn writable(dir: &Path) -> CmdResult {
    gelcad::output::check_writable(dir).map_err(|e| Failure::Run(format!("error: {e}")))
}

fn progress(quiet: bool) -> Box<dyn Progress> {
    if quiet || !std::io::stderr().is_terminal() {
        Box::new(Silent)
    } else {
        Box::new(Bar::default())
    }
}

/// Progress of a study's parallel runs: one line on stderr as each finishes (none when quiet).
fn finished_line(labels: &[String], quiet: bool) -> impl Fn(usize, f64) + Sync + '_ {
    let done = std::sync::atomic::AtomicUsize::new(0);
    move |k, wall| {
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if !quiet {
            eprintln!("  [{n}/{}] {} ({wall:.1} s)", labels.len(), labels[k]);
        }
    }
}

/// A progress bar on stderr, for terminals only.
#[derive(Default)]
struct Bar {
    bar: std::cell::RefCell<Option<indicatif::ProgressBar>>,
}

impl Progress for Bar {
    fn start(&self, total: u64, what: &str) {
        let bar = indicatif::ProgressBar::new(total);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{msg} [{bar:40}] {pos}/{len} steps ({eta} left)",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(what.to_string());
        *self.bar.borrow_mut() = Some(bar);
    }
    fn advance(&self, steps: u64) {
        if let Some(b) = &*self.bar.borrow() {
            b.inc(steps);
        }
    }
    fn finish(&self) {
        if let Some(b) = self.bar.borrow_mut().take() {
            b.finish_and_clear();
        }
    }
}

fn cmd_mold(
    path: &Path,
    out: &Path,
    strict: bool,
    kind: Option<KindArg>,
    set: &SetArgs,
    quiet: bool,
) -> CmdResult {
    use gelcad::design::MoldKind;
    use gelcad::mold::{self, MoldBuildOptions, MoldError};
    let loaded = load(Some(path), set)?;
    writable(out)?;
    let options = MoldBuildOptions {
        kind: kind.map(|k| match k {
            KindArg::Open => MoldKind::Open,
            KindArg::TwoPart => MoldKind::TwoPart,
            KindArg::Spacer => MoldKind::Spacer,
        }),
        ..MoldBuildOptions::default()
    };
    let fail = |e: MoldError| {
        let msg = format!("error: {}: {e}", loaded.source);
        if e.is_bad_input() {
            Failure::Input(msg)
        } else {
            Failure::Run(msg)
        }
    };
    let set = mold::build(&loaded, &options).map_err(fail)?;
    let (files, report) = mold::artifacts(&set, strict);
    if !quiet {
        eprint!("{}", report.summary());
    }
    write(&files, out, quiet)?;
    let failed = set.failed();
    if strict && !failed.is_empty() {
        return Err(Failure::Run(format!(
            "error: {}: {} manufacturability check(s) failed under --strict ({}); no STL \
             written, see {}",
            loaded.source,
            failed.len(),
            failed
                .iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            out.join("mold.json").display()
        )));
    }
    Ok(())
}

fn cmd_check(paths: &[PathBuf], set: &SetArgs, quiet: bool) -> CmdResult {
    let ov = overrides(set)?;
    let mut failures = Vec::new();
    for p in paths {
        match pipeline::load_file(p, &ov) {
            Ok(l) => {
                if !quiet {
                    let (model, reason) = gelcad::sim::choose_model(&l.design);
                    eprintln!("ok: {} ({}: {})", p.display(), model.name(), reason);
                }
            }
            Err(e) => failures.push(e.to_string()),
        }
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(Failure::Input(failures.join("\n")))
    }
}

fn cmd_simulate(
    path: &Path,
    out: Option<PathBuf>,
    seeds: Option<u64>,
    set: &SetArgs,
    quiet: bool,
) -> CmdResult {
    let loaded = load(Some(path), set)?;
    check_seeds(seeds, &loaded)?;
    let dir = default_out(out, &loaded);
    writable(&dir)?;
    let bar = progress(quiet);
    let (result, mut files) = pipeline::simulate_files(&loaded, None, bar.as_ref())
        .map_err(|e| Failure::Run(format!("error: {}: {e}", loaded.source)))?;
    if let Some(n) = seeds {
        let study = seed_study(&loaded, n, &result)?;
        if !quiet {
            for name in ["center_height", "curvature_x", "curvature_y", "turned_over"] {
                if let Some(s) = study.spread.get(name) {
                    eprintln!(
                        "  {name} over {n} seeds: mean {:.4}, std {:.4}, {:.4} … {:.4}",
                        s.mean, s.std, s.min, s.max
                    );
                }
            }
            if let Some(rate) = study.turned_over_rate {
                eprintln!("  turned over in {:.0} % of the seeds", 100.0 * rate);
            }
        }
        add_seed_files(&mut files, "", &study)?;
    }
    if !quiet {
        eprintln!(
            "{}: {} model — {}",
            loaded.design.name,
            result.model.name(),
            result.model_reason
        );
    }
    write(&files, &dir, quiet)
}

fn cmd_run(path: Option<&Path>, out: Option<PathBuf>, set: &SetArgs, quiet: bool) -> CmdResult {
    let loaded = load(path, set)?;
    let dir = default_out(out, &loaded);
    writable(&dir)?;
    let bar = progress(quiet);
    let run = pipeline::run(&loaded, bar.as_ref());
    if !quiet {
        eprintln!("gelcad run {} ({})", loaded.design.name, loaded.source);
        for s in &run.stages {
            let tag = match s.status {
                StageStatus::Done => "done",
                StageStatus::Skipped => "skipped",
                StageStatus::Failed => "FAILED",
            };
            eprintln!("  {:<9} {:<8} {}", s.name, tag, s.detail);
        }
    }
    write(&run.artifacts, &dir, quiet)?;
    if run.succeeded() {
        Ok(())
    } else {
        Err(Failure::Run(format!(
            "error: gelcad run {}: not every stage completed (see above and {}/run.json)",
            loaded.design.name,
            dir.display()
        )))
    }
}

/// `gelcad mesh`: the design's lattice as VTK (`lattice.vtk`, `surface.vtk`). A design that
/// loads but cannot be meshed (e.g. a resolution coarser than a feature) is bad input, exit 2;
/// a folder that cannot be written is a failed run, exit 1.
fn cmd_mesh(path: &Path, out: &Path, set: &SetArgs, quiet: bool) -> CmdResult {
    let loaded = load(Some(path), set)?;
    let files = gelcad::report::mesh_files(&loaded)
        .map_err(|e| Failure::Input(format!("error: {}: {e}", loaded.source)))?;
    write(&files, out, quiet)
}

/// `gelcad fit`: identifies a and d (or a alone, --one-point) and writes fit.json and
/// material.toml (the snippet to paste into a design).
fn cmd_fit(
    obs: &Path,
    design: Option<&Path>,
    out: &Path,
    one_point: Option<&str>,
    set: &SetArgs,
    quiet: bool,
) -> CmdResult {
    use gelcad::fit::identify::{self, FitError, FitOptions, Observations, OnePoint};
    let loaded = match design {
        Some(p) => Some(load(Some(p), set)?),
        None if !set.set.is_empty() => {
            return Err(Failure::Input(
                "error: gelcad fit: --set changes a design: give it with --design".into(),
            ));
        }
        None => None,
    };
    let point = one_point
        .map(OnePoint::parse)
        .transpose()
        .map_err(|e| Failure::Input(format!("error: {e}")))?;
    // With --one-point the series is not needed; read it anyway only when it is given and exists.
    let observations = if point.is_some() && !obs.exists() {
        Observations {
            t: Vec::new(),
            observed: identify::Observed::TipAngle(Vec::new()),
            source: obs.display().to_string(),
        }
    } else {
        Observations::read(obs).map_err(|e| Failure::Input(format!("error: {e}")))?
    };
    writable(out)?;
    let report = identify::fit(
        &observations,
        loaded.as_ref(),
        &FitOptions { one_point: point },
    )
    .map_err(|e| match e {
        FitError::Csv { .. } | FitError::Io { .. } | FitError::OnePoint(_) => {
            Failure::Input(format!("error: {e}"))
        }
        other => Failure::Run(format!("error: gelcad fit: {other}")),
    })?;
    if !quiet {
        eprintln!(
            "{} fit on {} ({} samples): a = {:.4e} ± {:.1e}, d = {:.4e} ± {:.1e} (half-life {:.0} s)",
            report.method,
            report.design,
            report.samples,
            report.adsorption,
            report.adsorption_uncertainty,
            report.dissociation,
            report.dissociation_uncertainty,
            report.half_life
        );
        for n in &report.notes {
            eprintln!("  note: {n}");
        }
        eprint!("{}", report.material_snippet);
    }
    let json = serde_json::to_vec_pretty(&report)
        .map_err(|e| Failure::Run(format!("error: cannot encode fit.json: {e}")))?;
    let mut files = Artifacts::new();
    files.add("fit.json", json);
    files.add(
        "material.toml",
        report.material_snippet.clone().into_bytes(),
    );
    write(&files, out, quiet)
}

/// Final observables of several results as CSV: one row per design, one column per observable.
fn final_table(rows: &[(String, gelcad::sim::SimResult)], first_column: &str) -> String {
    let mut keys: Vec<&String> = Vec::new();
    for (_, r) in rows {
        for k in r.final_values.keys() {
            if !keys.contains(&k) {
                keys.push(k);
            }
        }
    }
    keys.sort();
    let mut out = format!("{first_column},model");
    for k in &keys {
        out.push_str(&format!(",{k}"));
    }
    out.push('\n');
    for (label, r) in rows {
        // A swept array or table value holds commas: quote it (RFC 4180).
        let label = gelcad::report::csv_field(label);
        out.push_str(&format!("{label},{}", r.model.name()));
        for k in &keys {
            match r.final_values.get(*k) {
                Some(v) => out.push_str(&format!(",{v}")),
                None => out.push(','),
            }
        }
        out.push('\n');
    }
    out
}

/// `--seeds N` needs a design with imperfections to draw, and at least one seed.
fn check_seeds(seeds: Option<u64>, loaded: &LoadedDesign) -> CmdResult {
    match seeds {
        Some(n) if loaded.design.simulate.scatter.is_none() || n == 0 => {
            Err(Failure::Input(format!(
                "error: --seeds {n} with {}: needs at least one seed and a design with \
                 simulate.scatter (e.g. --set 'simulate.scatter={{ thickness = 0.05, modulus = \
                 0.05, seed = 1 }}')",
                loaded.source
            )))
        }
        _ => Ok(()),
    }
}

/// The seed study of `loaded`, whose own run (its first seed) is `first`.
fn seed_study(
    loaded: &LoadedDesign,
    n: u64,
    first: &gelcad::sim::SimResult,
) -> Result<gelcad::sim::seeds::SeedStudy, Failure> {
    gelcad::sim::seeds::study(loaded, n, Some(first))
        .map_err(|e| Failure::Run(format!("error: {} with seeds: {e}", loaded.source)))
}

/// seeds.json and seeds.csv of `study`, under `prefix` (a design's folder in `compare`).
fn add_seed_files(
    files: &mut Artifacts,
    prefix: &str,
    study: &gelcad::sim::seeds::SeedStudy,
) -> CmdResult {
    let json =
        serde_json::to_string_pretty(study).map_err(|e| Failure::Run(format!("error: {e}")))?;
    files.add(format!("{prefix}seeds.json"), (json + "\n").into_bytes());
    files.add(format!("{prefix}seeds.csv"), study.csv().into_bytes());
    Ok(())
}

fn cmd_compare(
    paths: &[PathBuf],
    out: &Path,
    seeds: Option<u64>,
    set: &SetArgs,
    quiet: bool,
) -> CmdResult {
    let loaded: Vec<LoadedDesign> = paths
        .iter()
        .map(|p| load(Some(p), set))
        .collect::<Result<_, _>>()?;
    for l in &loaded {
        check_seeds(seeds, l)?;
    }
    // Each design's results go to OUT/<name>/ and its row is labelled by name: two designs of
    // one name would overwrite each other and give two rows no one can tell apart.
    for (k, l) in loaded.iter().enumerate() {
        if let Some(first) = loaded[..k].iter().find(|f| f.design.name == l.design.name) {
            return Err(Failure::Input(format!(
                "error: gelcad compare: {} and {} are both named `{}`: their results would \
                 overwrite each other in {}; give each design its own name (--set applies to \
                 all)",
                first.source,
                l.source,
                l.design.name,
                out.join(&l.design.name).display()
            )));
        }
    }
    writable(out)?;
    let labels: Vec<String> = loaded.iter().map(|l| l.design.name.clone()).collect();
    let fields = gelcad::field::FieldCache::new();
    let runs = pipeline::simulate_files_all(&loaded, &fields, &finished_line(&labels, quiet));
    let mut files = Artifacts::new();
    let mut rows = Vec::new();
    for (l, run) in loaded.iter().zip(runs) {
        let (result, sim_files) =
            run.map_err(|e| Failure::Run(format!("error: {}: {e}", l.source)))?;
        for name in sim_files.names() {
            files.add(
                format!("{}/{name}", l.design.name),
                sim_files.get(name).unwrap_or_default().to_vec(),
            );
        }
        rows.push((l.design.name.clone(), result));
    }
    files.add("compare.csv", final_table(&rows, "design").into_bytes());
    let mut studies = Vec::new();
    if let Some(n) = seeds {
        let mut spread = String::from("design,observable,mean,std,min,max\n");
        for (l, (_, result)) in loaded.iter().zip(&rows) {
            let study = seed_study(l, n, result)?;
            for (name, s) in &study.spread {
                spread += &format!(
                    "{},{name},{},{},{},{}\n",
                    l.design.name, s.mean, s.std, s.min, s.max
                );
            }
            if let Some(rate) = study.turned_over_rate {
                spread += &format!("{},turned_over_rate,{rate},,,\n", l.design.name);
            }
            add_seed_files(&mut files, &format!("{}/", l.design.name), &study)?;
            studies.push(study);
        }
        files.add("compare-seeds.csv", spread.into_bytes());
    }
    let designs: Vec<&LoadedDesign> = loaded.iter().collect();
    let results: Vec<&gelcad::sim::SimResult> = rows.iter().map(|(_, r)| r).collect();
    let (extra, table) = gelcad::report::compare::comparison_files(
        &designs,
        &results,
        seeds.map(|_| studies.as_slice()),
        &fields,
    )
    .map_err(|e| Failure::Run(format!("error: gelcad compare: {e}")))?;
    for name in extra.names() {
        files.add(name, extra.get(name).unwrap_or_default().to_vec());
    }
    if !quiet {
        print!("{table}");
    }
    write(&files, out, quiet)
}

fn cmd_sweep(
    path: &Path,
    param: &str,
    values: &[String],
    out: &Path,
    set: &SetArgs,
    quiet: bool,
) -> CmdResult {
    let values: Vec<String> = values
        .iter()
        .flat_map(|v| gelcad::study::grid::split_values(v))
        .collect();
    // Every variant loads before the first runs: a bad value, then an unwritable folder, is
    // reported before any simulation.
    let variants = values
        .iter()
        .map(|v| {
            let mut args = set.clone();
            args.set.push(format!("{param}={v}"));
            load(Some(path), &args)
        })
        .collect::<Result<Vec<_>, _>>()?;
    writable(out)?;
    let labels: Vec<String> = values.iter().map(|v| format!("{param}={v}")).collect();
    let runs = pipeline::simulate_files_all(
        &variants,
        &gelcad::field::FieldCache::new(),
        &finished_line(&labels, quiet),
    );
    let mut files = Artifacts::new();
    let mut rows = Vec::new();
    for ((v, l), (label, run)) in values.iter().zip(&variants).zip(labels.iter().zip(runs)) {
        let (result, sim_files) =
            run.map_err(|e| Failure::Run(format!("error: {} with {param}={v}: {e}", l.source)))?;
        for name in sim_files.names() {
            files.add(
                format!("{}/{name}", sanitize(label)),
                sim_files.get(name).unwrap_or_default().to_vec(),
            );
        }
        rows.push((v.clone(), result));
    }
    let table = final_table(&rows, param);
    if !quiet {
        print!("{table}");
    }
    files.add("sweep.csv", table.into_bytes());
    write(&files, out, quiet)
}

/// `gelcad search`'s own arguments.
struct SearchArgs<'a> {
    length: u32,
    intervals: &'a str,
    score: &'a str,
    jobs: Option<usize>,
}

/// `gelcad search`: every string at every interval, ranked; the best as a design and a
/// filmstrip.
fn cmd_search(
    path: &Path,
    args: &SearchArgs<'_>,
    out: &Path,
    set: &SetArgs,
    quiet: bool,
) -> CmdResult {
    use gelcad::study::{Study, cells, grid, search};
    let input = |e: String| Failure::Input(format!("error: {e}"));
    let base = load(Some(path), set)?;
    let magnitude = search::magnitude(&base.design).map_err(input)?;
    let objective = search::Objective::parse(args.score).map_err(input)?;
    let strings = search::strings(args.length, objective.mirrors()).map_err(input)?;
    let intervals = grid::Axis::parse(&format!("program.interval={}", args.intervals))
        .map_err(|e| input(e.replacen("--grid program.interval=", "--intervals ", 1)))?;
    match &intervals.numbers {
        Some(n) if n.iter().all(|x| x.is_finite() && *x > 0.0) => {}
        _ => {
            return Err(input(format!(
                "--intervals {}: expected seconds > 0, e.g. 10:120:10 or 30,60",
                args.intervals
            )));
        }
    }
    let symbols = grid::Axis::new(
        "program.symbols".into(),
        strings.iter().map(|s| format!("\"{s}\"")).collect(),
    );
    let grid = grid::Grid::new(vec![symbols, intervals]).map_err(input)?;
    let bytes = read_design(path)?;
    let base_fingerprint = study_fingerprint(
        &bytes,
        &format!("search {}={}", magnitude.0, magnitude.1),
        set,
    );
    let mut designs = Vec::with_capacity(grid.len());
    let mut fingerprints = Vec::with_capacity(grid.len());
    for cell in grid.cells() {
        let own = grid.overrides(&cell);
        let mut l = base.clone();
        let p = &mut l.design.program;
        p.symbols = Some(strings[cell.at[0]].clone());
        p.interval = grid.axes[1].numbers.as_ref().map(|n| n[cell.at[1]]);
        (p.current_density, p.voltage) = match magnitude.0 {
            "current_density" => (Some(magnitude.1), None),
            _ => (None, Some(magnitude.1)),
        };
        p.step.clear();
        p.repeat = 1;
        p.expand_symbols();
        l.design.simulate.duration = None;
        l.overrides.extend(own.iter().cloned());
        if matches!(objective, search::Objective::Shape(_))
            && gelcad::sim::choose_model(&l.design).0 != gelcad::sim::ModelKind::Kinematic
        {
            return Err(input(format!(
                "--score {}: a performance function reads the kinematic strip's tangent \
                 angles, and {} runs on the lattice model; rank by an expression instead",
                args.score, base.source
            )));
        }
        fingerprints.push(cell_fingerprint(&base_fingerprint, &own));
        designs.push(l);
    }
    let study = Study {
        base_fingerprint,
        grid,
        designs,
        fingerprints,
        score: None,
        boundary: None,
    };
    study.check_dir(out).map_err(input)?;
    writable(out)?;
    let total = study.grid.len();
    let bar = study_bar(quiet, "search [{bar:40}] {pos}/{len} runs ({eta} left)");
    let finished = |n: usize, of: usize, _: &cells::CellRecord| {
        if let Some(b) = &bar {
            b.set_length(of as u64);
            b.set_position(n as u64);
        }
    };
    let outcome = study
        .run(out, args.jobs, &finished)
        .map_err(|e| Failure::Run(format!("error: {e}")))?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let (ranked, errors) = search::rank(&study.grid, &outcome.cells, &objective);
    let mut files = study
        .files(&outcome.cells, &study.scores(&outcome.cells))
        .map_err(|e| Failure::Run(format!("error: {e}")))?;
    files.add("ranking.csv", search::ranking_csv(&ranked).into_bytes());
    if let Some(best) = ranked.first() {
        let provenance = format!(
            "Found by `{}`:\nstring {} at {} s per symbol, {} = {:.4}, best of {} programs \
             ({total} runs{}).",
            command_line(),
            best.symbols,
            best.interval,
            objective.name(),
            best.score,
            ranked.len(),
            if objective.mirrors() {
                "; a string and its complement run once"
            } else {
                ""
            }
        );
        let text = std::str::from_utf8(&bytes).map_err(|e| input(e.to_string()))?;
        let design = search::design_text(
            text,
            &overrides(set)?,
            &search::Best {
                symbols: &best.symbols,
                interval: &best.interval,
                magnitude,
                name: &format!("{}-{}-{}s", base.design.name, best.symbols, best.interval),
                about: &format!(
                    "{}: polarity string {} at {} s per symbol, {} = {:.4} (gelcad search)",
                    base.design.name,
                    best.symbols,
                    best.interval,
                    objective.name(),
                    best.score
                ),
                provenance: &provenance,
            },
        )
        .map_err(|e| Failure::Run(format!("error: {e}")))?;
        // The best design as written, loaded and run again: it must stand on its own.
        let loaded = pipeline::load_bytes("best.toml", design.as_bytes(), &[])
            .map_err(|e| Failure::Run(format!("error: best.toml does not load: {e}")))?;
        let run = gelcad::sim::simulate(&loaded, None, &gelcad::sim::Silent)
            .map_err(|e| Failure::Run(format!("error: best.toml: {e}")))?;
        let title = format!(
            "{} at {} s per symbol: {} = {:.4}",
            best.symbols,
            best.interval,
            objective.name(),
            best.score
        );
        let png = gelcad::report::plot_snapshots(&run, &title)
            .map_err(|e| Failure::Run(format!("error: best.png: {e}")))?;
        files.add("best.toml", design.into_bytes());
        files.add("best.png", png);
    }
    if !quiet {
        eprintln!(
            "  {} of {total} runs made, {} kept from {}",
            outcome.ran,
            total - outcome.ran,
            out.join("cells").display()
        );
        println!("rank  symbols  interval s  {}", objective.name());
        for (k, r) in ranked.iter().take(10).enumerate() {
            println!(
                "{:4}  {:>w$}  {:>10}  {:.4}",
                k + 1,
                r.symbols,
                r.interval,
                r.score,
                w = args.length.max(7) as usize
            );
        }
    }
    write(&files, out, quiet)?;
    if errors.is_empty() {
        return Ok(());
    }
    Err(Failure::Run(format!(
        "error: {} of {total} runs failed or could not be scored:\n{}",
        errors.len(),
        first_five(&errors, "")
    )))
}

/// `gelcad export-program`: the schedule of one run as CSV.
fn cmd_export_program(path: &Path, out: &Path, set: &SetArgs, quiet: bool) -> CmdResult {
    let loaded = load(Some(path), set)?;
    if out.is_dir() {
        return Err(Failure::Input(format!(
            "error: --out {} is a folder; give the CSV file to write, e.g. {}",
            out.display(),
            out.join("program.csv").display()
        )));
    }
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        writable(parent)?;
    }
    let bar = progress(quiet);
    let result = gelcad::sim::simulate(&loaded, None, bar.as_ref())
        .map_err(|e| Failure::Run(format!("error: {}: {e}", loaded.source)))?;
    let end = result.times.last().copied().unwrap_or(0.0);
    let rows = gelcad::control::schedule(&loaded.design, &result.switches, end)
        .map_err(|e| Failure::Run(format!("error: {}: {e}", loaded.source)))?;
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| Failure::Run(format!("error: cannot create {}: {e}", parent.display())))?;
    }
    gelcad::output::write_atomic(out, &gelcad::report::schedule_csv(&loaded.design, &rows))
        .map_err(|e| Failure::Run(format!("error: {e}")))?;
    if !quiet {
        eprintln!(
            "  {} intervals over {} s; wrote {}",
            rows.len(),
            gelcad::num::num(end),
            out.display()
        );
    }
    Ok(())
}

/// A study's progress bar on a terminal (its length set as the cells to run are known);
/// `None` when quiet or not a terminal.
fn study_bar(quiet: bool, template: &str) -> Option<indicatif::ProgressBar> {
    (!quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(0);
        if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
            bar.set_style(style.progress_chars("=> "));
        }
        bar
    })
}

/// A study's design file, as bytes (what its fingerprint reads).
fn read_design(path: &Path) -> Result<Vec<u8>, Failure> {
    std::fs::read(path)
        .map_err(|e| Failure::Input(format!("error: cannot read {}: {e}", path.display())))
}

/// What makes a study's cells what they are, before their own values: the gelcad version,
/// the design's bytes, the study's kind (`what`) and its fixed `--set` arguments.
fn study_fingerprint(design: &[u8], what: &str, set: &SetArgs) -> String {
    let parts: Vec<&[u8]> = [
        env!("CARGO_PKG_VERSION").as_bytes(),
        design,
        what.as_bytes(),
    ]
    .into_iter()
    .chain(set.set.iter().map(|s| s.as_bytes()))
    .collect();
    gelcad::study::cells::fingerprint(&parts)
}

/// One cell's fingerprint: the study's, then the cell's own `--set` arguments.
fn cell_fingerprint(study: &str, own: &[String]) -> String {
    let parts: Vec<&[u8]> = [study.as_bytes()]
        .into_iter()
        .chain(own.iter().map(|s| s.as_bytes()))
        .collect();
    gelcad::study::cells::fingerprint(&parts)
}

/// The first five of `items`, one a line, with "… and N more" (and `hint`) for the rest.
fn first_five(items: &[String], hint: &str) -> String {
    let shown = items.len().min(5);
    let more = if items.len() > shown {
        format!("\n  … and {} more{hint}", items.len() - shown)
    } else {
        String::new()
    };
    format!("  {}{more}", items[..shown].join("\n  "))
}

/// `gelcad sweep --grid`'s own arguments.
struct GridArgs<'a> {
    grid: &'a [String],
    score: Option<&'a str>,
    boundary: Option<f64>,
    jobs: Option<usize>,
}

/// `gelcad sweep --grid`: every cell of one or two axes, resumable in `out/cells/`, scored,
/// tabulated and mapped.
fn cmd_grid(path: &Path, args: &GridArgs<'_>, out: &Path, set: &SetArgs, quiet: bool) -> CmdResult {
    use gelcad::study::{Study, cells, grid, score::Score};
    let input = |e: String| Failure::Input(format!("error: {e}"));
    let axes = args
        .grid
        .iter()
        .map(|g| grid::Axis::parse(g))
        .collect::<Result<Vec<_>, _>>()
        .map_err(input)?;
    let grid = grid::Grid::new(axes).map_err(input)?;
    let score = args.score.map(Score::parse).transpose().map_err(input)?;
    if let Some(b) = args.boundary.filter(|b| !b.is_finite()) {
        return Err(input(format!("--boundary {b}: expected a finite number")));
    }
    let base_fingerprint = study_fingerprint(&read_design(path)?, "sweep", set);
    // Every cell loads before the first runs: a bad value is reported before any simulation.
    let mut designs = Vec::with_capacity(grid.len());
    let mut fingerprints = Vec::with_capacity(grid.len());
    for cell in grid.cells() {
        let own = grid.overrides(&cell);
        let mut with = set.clone();
        with.set.extend(own.iter().cloned());
        designs.push(load(Some(path), &with)?);
        fingerprints.push(cell_fingerprint(&base_fingerprint, &own));
    }
    let study = Study {
        base_fingerprint,
        grid,
        designs,
        fingerprints,
        score,
        boundary: args.boundary,
    };
    study.check_score().map_err(input)?;
    study.check_dir(out).map_err(input)?;
    writable(out)?;
    let bar = study_bar(quiet, "sweep [{bar:40}] {pos}/{len} cells ({eta} left)");
    let finished = |n: usize, total: usize, c: &cells::CellRecord| {
        let label = c.set.join(" ");
        let status = match &c.error {
            Some(e) => format!("failed: {e}"),
            None => format!("{:.1} s", c.wall_seconds),
        };
        match &bar {
            Some(b) => {
                b.set_length(total as u64);
                b.set_position(n as u64);
                if c.error.is_some() {
                    b.println(format!("  cell {} ({label}) {status}", c.index));
                }
            }
            None if !quiet => eprintln!("  cell {n}/{total} ({label}): {status}"),
            None => {}
        }
    };
    let total = study.grid.len();
    let outcome = study
        .run(out, args.jobs, &finished)
        .map_err(|e| Failure::Run(format!("error: {e}")))?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let scores = study.scores(&outcome.cells);
    if !quiet {
        eprintln!(
            "  {} of {total} cells run, {} kept from {}",
            outcome.ran,
            total - outcome.ran,
            out.join("cells").display()
        );
        if let Some(summary) = study.summary(&scores) {
            print!("{summary}");
        }
    }
    let files = study
        .files(&outcome.cells, &scores)
        .map_err(|e| Failure::Run(format!("error: {e}")))?;
    write(&files, out, quiet)?;
    let failed: Vec<String> = outcome
        .cells
        .iter()
        .zip(&scores)
        .filter_map(|(c, s)| {
            let why = c
                .error
                .clone()
                .or(s.as_ref().and_then(|r| r.as_ref().err().cloned()))?;
            Some(format!("cell {} ({}): {why}", c.index, c.set.join(" ")))
        })
        .collect();
    if failed.is_empty() {
        return Ok(());
    }
    Err(Failure::Run(format!(
        "error: {} of {total} cells failed (a rerun into {} retries them):\n{}",
        failed.len(),
        out.display(),
        first_five(&failed, " (sweep.csv's error column)")
    )))
}

/// `gelcad calibrate`'s own arguments.
struct Calibrate<'a> {
    params: &'a [String],
    ties: &'a [String],
    observe: &'a [String],
    max_iterations: usize,
}

/// `gelcad calibrate`: one parameter from one observation by bisection, or several together by
/// least squares; writes calibration.json and material.toml.
fn cmd_calibrate(
    design: Option<&Path>,
    args: &Calibrate<'_>,
    out: &Path,
    set: &SetArgs,
    quiet: bool,
) -> CmdResult {
    use gelcad::fit::calibrate::CalibrationError;
    use gelcad::fit::joint::{ObservationSpec, Parameter};
    let specs = args
        .observe
        .iter()
        .map(|o| {
            ObservationSpec::parse(o).map_err(|e| Failure::Input(format!("error: --observe {e}")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let parameters = Parameter::from_args(args.params, args.ties)
        .map_err(|e| Failure::Input(format!("error: {e}")))?;
    let mut paths: Vec<PathBuf> = Vec::new();
    for (spec, text) in specs.iter().zip(args.observe) {
        let path = match (&spec.design, design) {
            (Some(d), _) => PathBuf::from(d),
            (None, Some(d)) => d.to_path_buf(),
            (None, None) => {
                return Err(Failure::Input(format!(
                    "error: --observe {text}: no design: give DESIGN, or name the observation's \
                     own, e.g. --observe designs/tip-swing.toml:{text}"
                )));
            }
        };
        paths.push(path);
    }
    let base = overrides(set)?;
    // Every scene loads (with --set) before the folder is checked and anything runs.
    let mut scenes: Vec<PathBuf> = Vec::new();
    for p in &paths {
        if !scenes.contains(p) {
            pipeline::load_file(p, &base).map_err(|e| Failure::Input(e.to_string()))?;
            scenes.push(p.clone());
        }
    }
    writable(out)?;
    let failure = |e: CalibrationError| match e {
        // Design errors render with their `error: ` and location.
        CalibrationError::Design(e) => Failure::Input(e.to_string()),
        CalibrationError::Input(m) => Failure::Input(format!("error: {m}")),
        e => Failure::Run(format!("error: gelcad calibrate: {e}")),
    };
    let command = command_line();
    let mut files = Artifacts::new();
    if parameters.len() == 1 && specs.len() == 1 && parameters[0].tied.is_empty() {
        let (path, spec) = (&paths[0], &specs[0]);
        if spec.tolerance.is_some() && !quiet {
            eprintln!("note: a tolerance has no use with one observation of one parameter");
        }
        let load = |extra: &[design::Override]| -> Result<LoadedDesign, design::DesignError> {
            let all: Vec<design::Override> = base.iter().chain(extra).cloned().collect();
            pipeline::load_file(path, &all)
        };
        let bar = progress(quiet);
        let c = gelcad::fit::calibrate::calibrate(
            &load,
            &parameters[0].path,
            &spec.target,
            bar.as_ref(),
        )
        .map_err(|e| match e {
            e @ (CalibrationError::Design(_) | CalibrationError::Input(_)) => failure(e),
            e => Failure::Run(format!("error: gelcad calibrate {}: {e}", path.display())),
        })?;
        if !quiet {
            one_point_summary(&c);
        }
        let json =
            serde_json::to_string_pretty(&c).map_err(|e| Failure::Run(format!("error: {e}")))?;
        files.add("calibration.json", (json + "\n").into_bytes());
        files.add(
            "material.toml",
            c.material_toml(Some(&command)).into_bytes(),
        );
        return write(&files, out, quiet);
    }
    let c = joint(&parameters, &specs, args, &paths, &base, quiet).map_err(failure)?;
    let mut c = c;
    c.command = Some(command);
    if !quiet {
        eprint!("{}", c.summary());
    }
    let json = serde_json::to_string_pretty(&c).map_err(|e| Failure::Run(format!("error: {e}")))?;
    files.add("calibration.json", (json + "\n").into_bytes());
    if c.usable() {
        files.add("material.toml", c.material_toml().into_bytes());
    }
    write(&files, out, quiet)?;
    if c.usable() {
        return Ok(());
    }
    let why: Vec<String> = (!c.stop.converged)
        .then(|| c.stop.message.clone())
        .into_iter()
        .chain(c.uncertainty.not_determined.iter().cloned())
        .collect();
    Err(Failure::Run(format!(
        "error: gelcad calibrate: {}; material.toml not written (see {})",
        why.join("; "),
        out.join("calibration.json").display()
    )))
}

/// The joint fit: one scene per design file (`--set` applied to each), the observations on
/// them, a progress line per step on stderr.
fn joint(
    parameters: &[gelcad::fit::joint::Parameter],
    specs: &[gelcad::fit::joint::ObservationSpec],
    args: &Calibrate<'_>,
    paths: &[PathBuf],
    base: &[Override],
    quiet: bool,
) -> Result<gelcad::fit::joint::JointCalibration, gelcad::fit::calibrate::CalibrationError> {
    use gelcad::fit::joint::{self, Observation, Scene};
    use gelcad::fit::least_squares::Options;
    use std::sync::Arc;
    let mut scenes: Vec<(PathBuf, Arc<Scene>)> = Vec::new();
    let mut observations = Vec::new();
    for ((spec, path), text) in specs.iter().zip(paths).zip(args.observe) {
        let scene = match scenes.iter().find(|(p, _)| p == path) {
            Some((_, s)) => s.clone(),
            None => {
                let (file, base) = (path.clone(), base.to_vec());
                let s = Arc::new(Scene {
                    label: path.display().to_string(),
                    load: Box::new(move |extra: &[Override]| {
                        let all: Vec<Override> = base.iter().chain(extra).cloned().collect();
                        pipeline::load_file(&file, &all)
                    }),
                });
                scenes.push((path.clone(), s.clone()));
                s
            }
        };
        let label = match &spec.design {
            Some(_) => text.trim().to_string(),
            None => format!("{}:{}", path.display(), text.trim()),
        };
        observations.push(Observation::series_at(
            label,
            scene,
            spec.target.clone(),
            spec.tolerance,
        ));
    }
    let options = Options {
        max_iterations: args.max_iterations,
        ..Options::default()
    };
    if !quiet {
        eprintln!(
            "calibrating {} parameter(s) against {} observation(s) of {} scene(s): each step \
             runs every scene once, and its Jacobian {} more per scene (in parallel)",
            parameters.len(),
            observations.len(),
            scenes.len(),
            parameters.len()
        );
    }
    joint::calibrate_joint(parameters, &observations, &options, &mut |step| {
        if !quiet {
            let values: Vec<String> = parameters
                .iter()
                .zip(&step.values)
                .map(|(p, v)| format!("{} = {:.6}", p.path, gelcad::num::num(*v)))
                .collect();
            use gelcad::fit::least_squares::Outcome;
            let outcome = match step.outcome {
                Outcome::Start => "start and its Jacobian",
                Outcome::Accepted => "accepted",
                Outcome::Rejected => "rejected (no decrease)",
                Outcome::Failed => "rejected (a run failed)",
                Outcome::Small => "below the step criterion, stop",
            };
            eprintln!(
                "  step {}: {outcome} (Σr² {:.3e}, damping {:.1e}); {}; {} runs",
                step.iteration,
                step.sum_of_squares,
                step.damping,
                values.join(", "),
                step.runs
            );
        }
    })
}

fn one_point_summary(c: &gelcad::fit::calibrate::Calibration) {
    eprintln!(
        "{}: {} = {:.4} (was {}) gives {} = {} at {} s; {:.2} % of {} per 1 % of the observation; {} runs",
        c.design,
        c.parameter,
        c.value,
        c.start,
        c.target.observable,
        c.target.value,
        c.target.time,
        100.0 * c.relative_change_per_percent,
        c.parameter,
        c.trials.len()
    );
    if c.crossings > 1 {
        eprintln!(
            "  note: {} intervals of the map cross the observation; the one nearest the design's value was taken (calibration.json lists every run)",
            c.crossings
        );
    }
    for j in &c.jumps {
        eprintln!(
            "  note: skipped a jump of {} across {j}",
            c.target.observable
        );
    }
}

/// The command line as a shell would take it back, `gelcad` first (for provenance).
fn command_line() -> String {
    let quote = |a: String| {
        if !a.is_empty()
            && a.chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_./=:@,+%".contains(c))
        {
            a
        } else {
            format!("'{}'", a.replace('\'', "'\\''"))
        }
    };
    std::iter::once("gelcad".to_string())
        .chain(std::env::args().skip(1).map(quote))
        .collect::<Vec<_>>()
        .join(" ")
}

/// A folder name for a parameter value.
fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.=".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Field errors that mean the input was bad (exit 2) rather than the run failing (exit 1).
fn field_failure(source: &str, e: gelcad::field::FieldError) -> Failure {
    use gelcad::field::FieldError as F;
    let msg = format!("error: {source}: {e}");
    match e {
        F::Singular(_) => Failure::Run(msg),
        _ => Failure::Input(msg),
    }
}

/// "x,y,z;x,y,z;..." in mm, inside the largest tank a design may describe.
fn parse_probe(text: &str) -> Result<Vec<nalgebra::Point3<f64>>, Failure> {
    use gelcad::design::validate::MAX_LENGTH;
    text.split(';')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .enumerate()
        .map(|(k, s)| {
            let v: Vec<f64> = s
                .split(',')
                .map(|c| c.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| ())
                .and_then(|v: Vec<f64>| {
                    if v.len() == 3 && v.iter().all(|c| c.is_finite() && c.abs() <= MAX_LENGTH) {
                        Ok(v)
                    } else {
                        Err(())
                    }
                })
                .map_err(|()| {
                    Failure::Input(format!(
                        "error: --probe: point {} `{s}`: expected three finite numbers x,y,z \
                         (mm, each within ±{MAX_LENGTH} mm)",
                        k + 1
                    ))
                })?;
            Ok(nalgebra::Point3::new(v[0], v[1], v[2]))
        })
        .collect()
}

fn cmd_field(
    path: &Path,
    step: usize,
    out: Option<PathBuf>,
    probe: Option<&str>,
    set: &SetArgs,
    quiet: bool,
) -> CmdResult {
    let loaded = load(Some(path), set)?;
    if out.is_none() && probe.is_none() {
        return Err(Failure::Input(
            "error: gelcad field: give --out DIR (figure and grid CSV) and/or --probe \"x,y,z;...\""
                .into(),
        ));
    }
    let points = probe.map(parse_probe).transpose()?;
    if points.as_ref().is_some_and(|p| p.is_empty()) {
        return Err(Failure::Input("error: --probe: no points given".into()));
    }
    let design = &loaded.design;
    if step == 0 || step > design.program.step.len() {
        return Err(Failure::Input(format!(
            "error: {}: --step {step}: the program has {} step(s), counted from 1",
            loaded.source,
            design.program.step.len()
        )));
    }
    let index = step - 1;
    let field = gelcad::field::DesignField::from_design(design)
        .map_err(|e| field_failure(&loaded.source, e))?;
    let solver = field
        .step(design, index)
        .map_err(|e| field_failure(&loaded.source, e))?;
    if let Some(points) = points {
        let mut csv = String::from("x,y,z,phi,ix,iy,iz\n");
        for p in &points {
            let s = solver
                .try_sample(p)
                .map_err(|e| field_failure(&format!("{} --probe", loaded.source), e))?;
            let i = s.current_density;
            csv.push_str(&format!(
                "{},{},{},{},{},{},{}\n",
                p.x, p.y, p.z, s.phi, i.x, i.y, i.z
            ));
        }
        print!("{csv}");
    }
    if let Some(dir) = out {
        let (png, csv) =
            gelcad::report::field::step_figure(design, &field, index).map_err(|e| match e {
                gelcad::report::ReportError::Field(e) => field_failure(&loaded.source, e),
                e => Failure::Run(format!("error: {}: {e}", loaded.source)),
            })?;
        let mut files = Artifacts::new();
        files.add(format!("field-step{step}.png"), png);
        files.add(format!("field-step{step}.csv"), csv.into_bytes());
        if !quiet {
            eprintln!("{}: step {step}, {} solver", design.name, field.name());
        }
        write(&files, &dir, quiet)?;
    }
    Ok(())
}

fn cmd_scorecard(args: &ScorecardArgs, quiet: bool) -> CmdResult {
    use gelcad::scorecard::{self, Status};
    let all = scorecard::checks();
    let unknown: Vec<&String> = args
        .only
        .iter()
        .filter(|id| !all.iter().any(|c| c.id == id.as_str()))
        .collect();
    if !unknown.is_empty() {
        let ids: Vec<&str> = all.iter().map(|c| c.id).collect();
        return Err(Failure::Input(format!(
            "error: --only {}: no such observation; the scorecard has: {}",
            unknown
                .iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            ids.join(", ")
        )));
    }
    let doc = match &args.doc {
        Some(_) if args.quick || !args.only.is_empty() || !args.set.set.is_empty() => {
            return Err(Failure::Input(
                "error: --doc takes the shipped defaults' full card; drop --quick, --only and --set"
                    .into(),
            ));
        }
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| Failure::Input(format!("error: --doc {}: {e}", path.display())))?;
            scorecard::replace_in_doc(&text, "")
                .map_err(|e| Failure::Input(format!("error: --doc {}: {e}", path.display())))?;
            Some((path, text))
        }
        None => None,
    };
    let extra = overrides(&args.set)?;
    writable(&args.out)?;
    let checks: Vec<scorecard::Check> = if args.only.is_empty() {
        all
    } else {
        all.into_iter()
            .filter(|c| args.only.iter().any(|id| id == c.id))
            .collect()
    };
    let say = |scene: &str, wall: f64, done: usize, total: usize| {
        if !quiet {
            eprintln!("  [{done}/{total}] {scene} ({wall:.1} s)");
        }
    };
    let card = scorecard::run(&checks, args.quick, &extra, &say);
    if !quiet {
        for r in &card.rows {
            eprintln!("{:>10}  {}: {}", r.status.word(), r.id, r.gelcad);
        }
        eprintln!("{}", card.summary());
    }
    let mut files = Artifacts::new();
    let json =
        serde_json::to_string_pretty(&card).map_err(|e| Failure::Run(format!("error: {e}")))?;
    files.add("scorecard.json", (json + "\n").into_bytes());
    files.add("scorecard.csv", card.csv().into_bytes());
    files.add("scorecard.md", card.markdown().into_bytes());
    write(&files, &args.out, quiet)?;
    if let Some((path, text)) = doc {
        let updated = scorecard::replace_in_doc(&text, &card.markdown())
            .map_err(|e| Failure::Run(format!("error: {e}")))?;
        let mut one = Artifacts::new();
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
        let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
        one.add(name.unwrap_or_default(), updated.into_bytes());
        write(&one, dir.unwrap_or(Path::new(".")), quiet)?;
    }
    let bad = card.count(Status::Fail) + card.count(Status::Error);
    if args.strict && bad > 0 {
        return Err(Failure::Run(format!(
            "error: {bad} observations fail or err (--strict)"
        )));
    }
    Ok(())
}
