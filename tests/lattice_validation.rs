//! Validation of the 3-D lattice model (issue [lattice], docs/VALIDATION.md "Lattice model"):
//! the self-weight cantilever in air against the book's table (docs/physics.md §3.4) and Euler–Bernoulli,
//! and active bending of a clamped strip in a uniform field against the multi-link model
//! (docs/physics.md §3.1).

mod support;

use gelcad::body::lattice::Scene;
use gelcad::design::{LoadedDesign, Override};
use gelcad::pipeline::load_bytes;
use gelcad::sim::Silent;
use gelcad::sim::simulate;
use support::lattice;

/// docs/physics.md §3.4's table: thickness h, free length L, measured v_max (mm) and E (Pa).
const TABLE: [(f64, f64, f64, f64); 5] = gelcad::scorecard::CANTILEVER;
const RHO: f64 = 2.2; // mg/mm³, docs/physics.md §3.4, as in `scorecard::cantilever_design`
const G: f64 = 9810.0; // mm/s²

/// A strip of free length `l` held horizontally in air, clamped over one cell at −x, with
/// `n` cells along the free length and `layers` particle layers.
fn cantilever(h: f64, l: f64, e: f64, n: usize, layers: u32) -> LoadedDesign {
    let text = gelcad::scorecard::cantilever_design(h, l, e, n, layers);
    load_bytes("cantilever.toml", text.as_bytes(), &[]).expect("valid cantilever design")
}

/// Static tip deflection of the lattice cantilever (mid-plane of the free end), mm.
fn lattice_deflection(h: f64, l: f64, e: f64, n: usize, layers: u32) -> f64 {
    let loaded = cantilever(h, l, e, n, layers);
    let scene = Scene::new(&loaded).expect("scene");
    let z0 = scene.observables(None).tip.z;
    let result = simulate(&lattice(&loaded), None, &Silent).expect("run");
    let z = *result.series["tip_z"].last().unwrap();
    z0 - z
}

/// Euler–Bernoulli self-weight cantilever: v = w L⁴ / (8 E I), w = ρ b h g, I = b h³ / 12.
fn euler_bernoulli(h: f64, l: f64, e_pa: f64) -> f64 {
    1.5 * RHO * G * l.powi(4) / (e_pa * 1e3 * h * h)
}

/// Cells along the free length at the default 1 mm resolution.
fn default_cells(l: f64) -> usize {
    (l / 1.0).round() as usize
}

#[test]
fn cantilever_matches_the_book_table_at_default_resolution() {
    // docs/physics.md §3.4 / issue [lattice] item 4: within 10 % of the measured v_max on every row.
    for (h, l, v, e) in TABLE {
        let d = lattice_deflection(h, l, e, default_cells(l), 2);
        let rel = d / v - 1.0;
        assert!(
            rel.abs() < 0.10,
            "h {h} L {l}: lattice {d:.3} mm vs measured {v} mm ({:+.1} %)",
            100.0 * rel
        );
    }
}

#[test]
fn small_cantilever_deflection_matches_euler_bernoulli() {
    // Within 5 % of v = w L⁴ / (8 E I) where the deflection is small (v/L < 0.15: rows 1 and
    // 3 of the table; the others sag 20–30 % of their length, where the linear formula itself
    // overstates the deflection).
    for (h, l, _, e) in TABLE {
        let eb = euler_bernoulli(h, l, e);
        if eb / l >= 0.15 {
            continue;
        }
        let d = lattice_deflection(h, l, e, default_cells(l), 2);
        let rel = d / eb - 1.0;
        assert!(
            rel.abs() < 0.05,
            "h {h} L {l}: lattice {d:.4} mm vs Euler–Bernoulli {eb:.4} mm ({:+.1} %)",
            100.0 * rel
        );
    }
}

#[test]
fn cantilever_converges_under_refinement() {
    // Row 1 refined in plane and through the thickness together, so cells keep their shape
    // (6 × 2 → 12 × 3 cells along × layers): the refined sag moves by less than 1 % of the
    // Euler–Bernoulli value and both stay within 3 % of it (measured −0.9 % and −1.4 %; the
    // 24 × 5 row of docs/VALIDATION.md, left out here for run time, is −0.7 %: a 5 mm strip
    // clamped across its width is a little stiffer than the beam). Refining in plane alone
    // makes cells tall and shear-soft, and is refused (the stable range in docs/VALIDATION.md).
    let (h, l, _, e) = TABLE[0];
    let eb = euler_bernoulli(h, l, e);
    let err: Vec<f64> = [(6, 2), (12, 3)]
        .iter()
        .map(|&(n, layers)| lattice_deflection(h, l, e, n, layers) / eb - 1.0)
        .collect();
    assert!(
        (err[1] - err[0]).abs() < 0.01,
        "refining moved the sag: {err:?}"
    );
    assert!(err.iter().all(|e| e.abs() < 0.03), "errors {err:?}");
}

/// Prints the convergence table of docs/VALIDATION.md:
/// `cargo test --release --test lattice_validation -- --ignored --nocapture`.
#[test]
#[ignore = "prints the docs/VALIDATION.md table; slow"]
fn cantilever_table() {
    println!(
        "| h | L | v measured | v EB | cells along × layers | lattice | vs EB | vs measured |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (h, l, v, e) in TABLE {
        let eb = euler_bernoulli(h, l, e);
        let n0 = default_cells(l);
        for (n, layers) in [(n0, 2), (2 * n0, 3), (4 * n0, 5), (n0, 3)] {
            let d = lattice_deflection(h, l, e, n, layers);
            println!(
                "| {h} | {l} | {v} | {eb:.3} | {n} × {layers} | {d:.3} | {:+.1} % | {:+.1} % |",
                100.0 * (d / eb - 1.0),
                100.0 * (d / v - 1.0)
            );
        }
    }
}

/// The multi-link model's small-bend tip angle for a clamped strip of free length `l` and
/// thickness `h` normal to a uniform current `i` (docs/physics.md §3.1 continuum limit: every joint turns by
/// 2 p_dv α / h per mm, α(t) = (a i / d)(1 − e^{−d t}) while the strip stays normal to the field).
fn kinematic_tip_angle(t: f64, i: f64, a: f64, d: f64, p_dv: f64, l: f64, h: f64) -> f64 {
    let alpha = a * i / d * (1.0 - (-d * t).exp());
    2.0 * p_dv * alpha * l / h
}

#[test]
fn clamped_strip_bends_like_the_kinematic_model() {
    // beam-uniform (16 mm free, 5 wide, 1 thick, a = 2.0e-2, d = 2.01e-3, p_dv = 1) with the
    // current lowered to 0.005 mA/mm² so the whole 60 s stays in the small-bend regime
    // (tip angle ≤ 0.2 rad); the lattice's tip angle within 10 % of the kinematic prediction
    // every 10 s (issue [lattice] item 3).
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/designs/beam-uniform.toml");
    let overrides = [
        set("simulate.model=lattice"),
        set("program.step[0].current_density=0.005"),
    ];
    let loaded = gelcad::pipeline::load_file(std::path::Path::new(path), &overrides).unwrap();
    let result = simulate(&lattice(&loaded), None, &Silent).unwrap();
    let m = loaded.material;
    for (k, &t) in result.times.iter().enumerate() {
        if t < 9.99 || (t.round() as i64) % 10 != 0 {
            continue;
        }
        let lattice = result.series["tip_angle"][k];
        let kin = kinematic_tip_angle(t, 0.005, m.adsorption, m.dissociation, 1.0, 16.0, 1.0);
        assert!(
            (lattice / kin - 1.0).abs() < 0.10,
            "t {t}: lattice tip angle {lattice:.4} rad vs kinematic {kin:.4} rad"
        );
    }
}

/// Tip sag of a cantilever `width` mm wide (free length `l`, thickness `h`, modulus `e`), with
/// `cells` along and `layers` through, and Poisson ratio `nu` (None: the springs' own 1/4).
fn plate_deflection(
    (h, l, e): (f64, f64, f64),
    width: f64,
    (cells, layers): (usize, u32),
    nu: Option<f64>,
) -> f64 {
    let text = gelcad::scorecard::cantilever_design(h, l, e, cells, layers)
        .replace("width = 5.0", &format!("width = {width}"));
    let overrides: Vec<Override> = nu
        .map(|nu| set(&format!("material.poisson_ratio={nu}")))
        .into_iter()
        .collect();
    let loaded = load_bytes("plate.toml", text.as_bytes(), &overrides).expect("valid design");
    let scene = Scene::new(&loaded).expect("scene");
    let z0 = scene.observables(None).tip.z;
    let result = simulate(&lattice(&loaded), None, &Silent).expect("run");
    z0 - *result.series["tip_z"].last().unwrap()
}

#[test]
fn poisson_ratio_stiffens_a_wide_plate_as_plate_theory_says() {
    // Plate theory (Timoshenko, Theory of Plates and Shells, §1–2): a plate bent to a cylinder
    // has flexural rigidity E h³ / (12 (1 − ν²)), so a clamped plate much wider than long sags
    // (1 − ν²) times the Euler–Bernoulli beam's w L⁴ / (8 E I). A 12 mm × 24 mm plate, 1 mm
    // thick, E = 1e6 Pa (a sag of 5 % of L, small), 24 cells along and 3 layers: within 8 %
    // of plate theory for ν = 1/4 (the springs alone) and ν = 0.45 (the volume term), and the
    // 0.45 plate stiffer than the 1/4 one by the theory's factor (1 − 0.45²)/(1 − 0.25²) within
    // 8 % (the 48 × 5 row of docs/VALIDATION.md halves both errors).
    let beam = (1.0, 12.0, 1e6);
    let eb = 1.5 * RHO * G * 12f64.powi(4) / (1e6 * 1e3);
    let mut sag = Vec::new();
    for nu in [0.25, 0.45] {
        let d = plate_deflection(beam, 24.0, (24, 3), (nu > 0.25).then_some(nu));
        let theory = eb * (1.0 - nu * nu);
        assert!(
            (d / theory - 1.0).abs() < 0.08,
            "ν {nu}: plate sags {d:.4} mm vs plate theory {theory:.4} mm"
        );
        sag.push(d);
    }
    let ratio = sag[1] / sag[0];
    let theory = (1.0 - 0.45f64.powi(2)) / (1.0 - 0.25f64.powi(2));
    assert!(
        (ratio / theory - 1.0).abs() < 0.08,
        "ν 0.45 over ν 1/4: {ratio:.4} vs plate theory {theory:.4}"
    );
}

#[test]
fn poisson_volume_term_on_the_table_strip_and_its_layer_bound() {
    // ν = 0.45 against the springs alone on the book's first table strip (5 mm wide, 6.2 mm
    // long) at 12 × 3: the clamp holds the root's width and thickness, so a near-incompressible
    // strip this short is stiffer than the beam formula, yet within 20 % of the
    // Euler–Bernoulli value the book's E was read with (docs/physics.md §3.4); two layers are
    // refused (docs/VALIDATION.md "Poisson ratio").
    let (h, l, _, e) = TABLE[0];
    let eb = euler_bernoulli(h, l, e);
    let plain = plate_deflection((h, l, e), 5.0, (12, 3), None);
    let honoured = plate_deflection((h, l, e), 5.0, (12, 3), Some(0.45));
    assert!(honoured < plain, "{honoured} vs {plain}");
    assert!((honoured / eb - 1.0).abs() < 0.20, "{honoured} vs EB {eb}");
    let text = gelcad::scorecard::cantilever_design(h, l, e, 6, 2);
    let err = load_bytes(
        "two.toml",
        text.as_bytes(),
        &[set("material.poisson_ratio=0.45")],
    )
    .expect_err("two layers refused");
    let msg = format!("{err}");
    assert!(msg.contains("at least 3 particle layers"), "{msg}");
    assert!(msg.contains("this scene has 2"), "{msg}");
    assert!(msg.contains("set simulate.layers to at least 3"), "{msg}");
    // Layers that follow the resolution: the remedy is a resolution that gives three.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/designs/free-a-minus.toml");
    let err = gelcad::pipeline::load_file(
        std::path::Path::new(path),
        &[set("material.poisson_ratio=0.45")],
    )
    .expect_err("two layers refused");
    let msg = format!("{err}");
    assert!(msg.contains("`material.poisson_ratio`"), "{msg}");
    assert!(
        msg.contains("set simulate.resolution to 0.500 mm or finer"),
        "{msg}"
    );
    let fine = gelcad::pipeline::load_file(
        std::path::Path::new(path),
        &[
            set("material.poisson_ratio=0.45"),
            set("simulate.resolution=0.5"),
        ],
    );
    assert!(fine.is_ok(), "the remedy loads: {:?}", fine.err());
}

/// Prints the "Poisson ratio" table of docs/VALIDATION.md:
/// `cargo test --release --test lattice_validation poisson_table -- --ignored --nocapture`.
#[test]
#[ignore = "prints the docs/VALIDATION.md table; slow"]
fn poisson_table() {
    let beam = (1.0, 12.0, 1e6);
    let eb = 1.5 * RHO * G * 12f64.powi(4) / (1e6 * 1e3);
    println!("| ν | width | cells along × layers | sag | / EB | / plate theory |");
    println!("|---|---|---|---|---|---|");
    for nu in [None, Some(0.45)] {
        let n = nu.unwrap_or(0.25);
        for width in [4.0, 24.0] {
            for (cells, layers) in [(12, 2), (24, 3), (48, 5)] {
                if nu.is_some() && layers < 3 {
                    continue;
                }
                let d = plate_deflection(beam, width, (cells, layers), nu);
                println!(
                    "| {n} | {width} | {cells} × {layers} | {d:.4} | {:.3} | {:.3} |",
                    d / eb,
                    d / (eb * (1.0 - n * n))
                );
            }
        }
    }
}

/// docs/physics.md §2.2, absorption, in the lattice: with d = 0 every face ends at α = ±a·q_cap/2
/// once q_cap has passed through it (see the kinematic test), so a clamped strip normal to the
/// field stops at the tip angle 2 p_dv α L / h = a q_cap L / h. beam-uniform in the lattice, a
/// = 2e-2, q_cap = 1 mC/mm² at 0.1 mA/mm² (the faces reach it after 10 s, later as they
/// tilt): 0.32 rad, the lattice within 10 % as in the test above, and still to 1e-3 rad over
/// the last 10 s of 40.
#[test]
fn absorbing_clamped_strip_stops_where_the_law_says() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/designs/beam-uniform.toml");
    let overrides = [
        set("simulate.model=lattice"),
        set("material.absorption_capacity=1.0"),
        set("material.dissociation=0.0"),
        set("program.step[0].duration=40.0"),
    ];
    let loaded = gelcad::pipeline::load_file(std::path::Path::new(path), &overrides).unwrap();
    let result = simulate(&lattice(&loaded), None, &Silent).unwrap();
    let angle = |t: f64| result.value_at("tip_angle", t).unwrap();
    let want = loaded.material.adsorption * 1.0 * 16.0 / 1.0;
    assert!(
        (angle(40.0) / want - 1.0).abs() < 0.10,
        "tip angle {:.4} rad vs {want:.4}",
        angle(40.0)
    );
    assert!((angle(40.0) - angle(30.0)).abs() < 1e-3, "still bending");
}

/// Tip angle of a clamped 16 × 5 × 1 mm strip in air without gravity whose top faces hold α
/// = `alpha` and bottom faces −α (no field), at equilibrium; `cells` along the free length and
/// `layers` through.
fn surface_strain_tip_angle(cells: usize, layers: u32, alpha: f64) -> f64 {
    let text = gelcad::scorecard::cantilever_design(1.0, 16.0, 3.5e4, cells, layers);
    let loaded = load_bytes(
        "strip.toml",
        text.as_bytes(),
        &[set("environment.gravity_scale=0.0")],
    )
    .expect("valid design");
    let mut scene = Scene::new(&loaded).expect("scene");
    scene.bend_by_surface_strain(alpha).expect("steps")
}

#[test]
fn surface_strain_bends_a_two_layer_strip_as_the_multi_link_model() {
    // docs/physics.md §3.2: a strain −p_l α on the top and +p_l α on the bottom bends two
    // layers to κ = 2 p_l α / h, and p_l = p_dv there, so a clamped strip of free length L
    // turns its tip by 2 p_dv α L / h (0.16 rad at α = 5e-3, L = 16 mm, h = 1 mm, p_dv = 1)
    // without any field: within 5 %.
    let want = 2.0 * 5e-3 * 16.0 / 1.0;
    let got = surface_strain_tip_angle(16, 2, 5e-3);
    assert!(
        (got / want - 1.0).abs() < 0.05,
        "tip angle {got:.4} rad vs {want:.4}"
    );
}

/// Prints the layer-factor table of docs/VALIDATION.md "Stable ranges":
/// `cargo test --release --test lattice_validation layer_factor_table -- --ignored --nocapture`.
#[test]
#[ignore = "prints the docs/VALIDATION.md table"]
fn layer_factor_table() {
    let want = 2.0 * 5e-3 * 16.0 / 1.0;
    println!("| cells along × layers | tip angle | vs 2 p_dv α L / h |");
    println!("|---|---|---|");
    for (cells, layers) in [(16, 2), (16, 3), (16, 4), (32, 3), (32, 4), (32, 5)] {
        let got = surface_strain_tip_angle(cells, layers, 5e-3);
        println!(
            "| {cells} × {layers} | {got:.4} | {:+.1} % |",
            100.0 * (got / want - 1.0)
        );
    }
}

fn set(arg: &str) -> Override {
    Override::parse(arg).unwrap()
}

/// The two linear solvers (`simulate.linear_solver`) solve the same equations: a plate that
/// does not fold ends where it ends with either, to round-off, and "auto" takes the envelope for
/// a thin strip and the supernodal factor for a plate (docs/PERFORMANCE.md "Linear solver",
/// where each wins on the benchmark).
#[test]
fn both_linear_solvers_give_the_same_plate_and_auto_picks_per_body() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs");
    let load = |name: &str, extra: &[&str]| {
        let sets: Vec<Override> = extra.iter().map(|a| set(a)).collect();
        gelcad::pipeline::load_file(&root.join(format!("{name}.toml")), &sets).unwrap()
    };
    let strip = Scene::new(&load("free-a-minus", &[])).unwrap();
    let plate = Scene::new(&load("cross-plate", &[])).unwrap();
    use gelcad::body::lattice::solver::LinearSolver;
    assert_eq!(strip.body.linear_solver(), LinearSolver::Envelope);
    assert_eq!(plate.body.linear_solver(), LinearSolver::Sparse);
    let height = |solver: &str| {
        let loaded = load(
            "cross-plate",
            &[
                "simulate.duration=5",
                &format!("simulate.linear_solver={solver}"),
            ],
        );
        let result = simulate(&loaded, None, &Silent).unwrap();
        *result.series["center_height"].last().unwrap()
    };
    let (envelope, sparse) = (height("envelope"), height("sparse"));
    assert!(
        envelope > 0.1,
        "the cross should have risen in 5 s: {envelope} mm"
    );
    assert!(
        (envelope - sparse).abs() < 1e-9 * envelope.abs().max(1.0),
        "envelope {envelope} mm vs sparse {sparse} mm"
    );
}
