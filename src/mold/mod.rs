//! Molds for casting a design's gel (docs/physics.md §5.2): the cavity is the gel shrunk by its swelling
//! factors, surrounded by an open block, a two-part mold or a spacer frame; every part is checked
//! to be a valid closed solid, the mold is checked for manufacture (tool radius, walls, printer
//! resolution), and the parts are written as binary STL with `mold.json`.
//!
//! ```text
//! LoadedDesign ─► GelShape ─► Cavity (mold scale, sampled) ─► parts (open | two-part | spacer)
//!                                                          ─► checks ─► MoldSet ─► STL + mold.json
//! ```
//!
//! Call [`build`] then [`write`]; `gelcad mold` and the mold stage of `gelcad run` do exactly
//! that.

mod cavity;
mod check;
mod manufacture;
mod mesh;
mod parts;
mod planar;
mod report;
mod stl;

use std::path::Path;

use crate::design::{Design, LoadedDesign, MoldKind};
use crate::geometry::{Faces, GelShape, GeometryError};
use crate::output::Artifacts;

pub use cavity::{Cavity, flat_faces, gel_volume};
pub use check::{MeshCheck, check};
pub use manufacture::{Check, Status, shrunk_arc_radius};
pub use mesh::{Bounds, Mesh};
pub use report::{CavityReport, MoldReport, PartReport};
pub use stl::to_bytes as stl_bytes;

/// Relative tolerance on the cavity volume against gel volume / (sx sy sz).
pub const VOLUME_TOLERANCE: f64 = 0.005;

/// Why molds could not be made or written.
#[derive(Debug, thiserror::Error)]
pub enum MoldError {
    #[error("{0}")]
    Geometry(#[from] GeometryError),
    /// The options ask for a mold that cannot be made.
    #[error("{0}")]
    Input(String),
    /// The design asks for a mold that cannot be made; `key` is the design value to change.
    /// [`preflight`] finds these when the design loads.
    #[error("{message}")]
    Design { key: &'static str, message: String },
    /// A part failed the validity checks (a bug: nothing is written).
    #[error("mold part {part} is not a valid solid: {problems}")]
    Mesh { part: String, problems: String },
    #[error("internal error: {0}")]
    Internal(String),
    #[error("{0}")]
    Output(#[from] crate::output::OutputError),
    /// `--strict` and a manufacturability check failed; only `mold.json` was written.
    #[error(
        "{count} manufacturability check(s) failed under --strict: {names}; no STL written, see {report}"
    )]
    Strict {
        count: usize,
        names: String,
        report: String,
    },
}

impl MoldError {
    /// Bad input (exit 2 at the CLI), as opposed to a failed run (exit 1).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            MoldError::Input(_) | MoldError::Design { .. } | MoldError::Geometry(_)
        )
    }

    pub(crate) fn design(key: &'static str, message: impl Into<String>) -> MoldError {
        MoldError::Design {
            key,
            message: message.into(),
        }
    }
}

/// Choices made at the call site, over the design's `[mold]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct MoldBuildOptions {
    /// Overrides `mold.kind` (e.g. `--kind two-part`); `None` keeps the design's.
    pub kind: Option<MoldKind>,
    /// Thinnest wall accepted by the wall check, mm. 1 mm: printed resin and machined plastic
    /// thinner than that chips or flexes when the gel is peeled out.
    pub min_wall: f64,
    /// Overrides `mold.surface_resolution`, mm.
    pub surface_resolution: Option<f64>,
}

impl Default for MoldBuildOptions {
    fn default() -> Self {
        MoldBuildOptions {
            kind: None,
            min_wall: 1.0,
            surface_resolution: None,
        }
    }
}

/// One written solid.
#[derive(Debug, Clone)]
pub struct Part {
    /// Short name (`lower`, `upper`, `open`, `spacer`, `cavity`).
    pub name: String,
    /// File name inside the output folder.
    pub file: String,
    /// What it is and how to use it.
    pub role: String,
    pub mesh: Mesh,
    pub check: MeshCheck,
}

/// Everything a mold consists of, checked, ready to write.
#[derive(Debug, Clone)]
pub struct MoldSet {
    pub design: String,
    pub source: String,
    pub kind: MoldKind,
    pub kind_reason: String,
    pub swelling: [f64; 3],
    pub tool_radius: f64,
    pub wall: f64,
    pub min_wall: f64,
    pub surface_resolution: f64,
    pub printer_resolution: Option<f64>,
    /// The mold parts.
    pub parts: Vec<Part>,
    /// The cast gel at mold scale (the cavity as a solid).
    pub cavity: Part,
    /// The gel's volume, swollen, mm³ (integrated independently of the mesh).
    pub gel_volume: f64,
    /// `gel_volume / (sx sy sz)`.
    pub expected_cavity_volume: f64,
    pub cavity_thickness: (f64, f64),
    pub block_min: [f64; 3],
    pub block_max: [f64; 3],
    pub checks: Vec<Check>,
    /// How to read the orientation mark.
    pub orientation_mark: String,
}

impl MoldSet {
    /// Checks that failed (warnings excluded).
    pub fn failed(&self) -> Vec<&Check> {
        self.checks
            .iter()
            .filter(|c| c.status == Status::Failed)
            .collect()
    }
}

/// The mold kind for a gel, and why.
fn choose_kind(shape: &GelShape, asked: MoldKind) -> Result<(MoldKind, bool, String), MoldError> {
    let (top_flat, bottom_flat) = flat_faces(shape);
    let uniform = matches!(
        shape.faces,
        Faces::Symmetric(crate::geometry::ThicknessLaw::Uniform(_))
    ) || (top_flat && bottom_flat);
    // Open molds keep the flat face on top; turn the gel over when only its bottom is flat.
    let flip = !top_flat && bottom_flat;
    match asked {
        MoldKind::Auto => Ok(if top_flat && bottom_flat {
            (
                MoldKind::Spacer,
                false,
                "both faces flat: cast between glass plates in a spacer frame".into(),
            )
        } else if top_flat || bottom_flat {
            (
                MoldKind::Open,
                flip,
                format!(
                    "one face flat ({}): an open mold with the flat face as the pour surface",
                    if top_flat { "top" } else { "bottom" }
                ),
            )
        } else {
            (
                MoldKind::TwoPart,
                false,
                "both faces shaped: a two-part mold, each half carrying one face".into(),
            )
        }),
        MoldKind::Open if !(top_flat || bottom_flat) => Err(MoldError::design(
            "mold.kind",
            "an open mold needs one flat face (the pour surface), but both faces of this gel are \
             shaped; use kind \"two-part\" (mold.kind or --kind)",
        )),
        MoldKind::Open => Ok((MoldKind::Open, flip, "asked for an open mold".into())),
        MoldKind::Spacer if !uniform => Err(MoldError::design(
            "mold.kind",
            "a spacer frame casts flat plates of uniform thickness only, but this gel's faces are \
             shaped; use kind \"two-part\" (or \"open\", if one face is flat) (mold.kind or \
             --kind)",
        )),
        MoldKind::Spacer => Ok((MoldKind::Spacer, false, "asked for a spacer frame".into())),
        MoldKind::TwoPart => Ok((MoldKind::TwoPart, false, "asked for a two-part mold".into())),
    }
}

/// The kind as written in design files and on the command line.
pub fn mold_kind_name(k: MoldKind) -> &'static str {
    match k {
        MoldKind::Auto => "auto",
        MoldKind::Open => "open",
        MoldKind::TwoPart => "two-part",
        MoldKind::Spacer => "spacer",
    }
}

/// What [`build`] decides before it makes any solid, each decision a possible refusal.
struct Plan {
    shape: GelShape,
    kind: MoldKind,
    flip: bool,
    kind_reason: String,
    resolution: f64,
    cav: Cavity,
    /// A two-part mold's channels, region and parting plane.
    two_part: Option<parts::TwoPartLayout>,
}

/// Every refusal of [`build`] that depends on the design alone: the kind against the faces, the
/// cavity's sampling, the tool against the cavity, a two-part mold's channels and parting plane
/// — without building a solid. The design's pre-flight calls it, so that `gelcad run` refuses
/// a mold it cannot make before it simulates; the problem is reported at the key
/// [`MoldError::Design`] names (`mold` for the others).
pub fn preflight(design: &Design, c: &mut crate::design::Checker) {
    if let Err(e) = plan(
        design,
        design.material.resolve().swelling,
        &MoldBuildOptions::default(),
    ) {
        let key = match &e {
            MoldError::Design { key, .. } => key,
            _ => "mold",
        };
        c.fail(crate::design::validate::p(&[key]), e.to_string());
    }
}

fn plan(
    design: &Design,
    swelling: [f64; 3],
    options: &MoldBuildOptions,
) -> Result<Plan, MoldError> {
    let mo = &design.mold;
    let resolution = options.surface_resolution.unwrap_or(mo.surface_resolution);
    let positive = |what: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(MoldError::Input(format!(
                "{what} must be a positive length in mm, got {}",
                crate::num::num(v)
            )))
        }
    };
    positive("mold.wall", mo.wall)?;
    positive("mold.tool_radius", mo.tool_radius)?;
    positive("mold.surface_resolution", resolution)?;
    positive("the minimum wall", options.min_wall)?;
    if let Some(r) = mo.printer_resolution {
        positive("mold.printer_resolution", r)?;
    }
    let shape = GelShape::from_gel(&design.gel)?;
    let (kind, flip, kind_reason) = choose_kind(&shape, options.kind.unwrap_or(mo.kind))?;
    let cav = Cavity::new(&shape, swelling, flip, resolution)?;

    // A cutter wider than the widest spot of the outline cannot enter the pocket (or the
    // spacer's cut-out) anywhere: no check can pass, so that is an error, not a report.
    let (deep, inscribed) = cav.deepest();
    if mo.tool_radius >= inscribed {
        return Err(MoldError::design(
            "mold.tool_radius",
            format!(
                "mold.tool_radius = {} mm is larger than every feature of the cavity: its widest \
                 spot (at ({:.2}, {:.2}) mm, mold scale) fits a circle of radius only {:.3} mm, \
                 so the cutter cannot enter it; use a tool of radius below {:.3} mm",
                crate::num::num(mo.tool_radius),
                deep[0],
                deep[1],
                inscribed,
                inscribed
            ),
        ));
    }
    let two_part = match kind {
        MoldKind::TwoPart | MoldKind::Auto => Some(parts::two_part_layout(&cav)?),
        MoldKind::Open | MoldKind::Spacer => None,
    };
    Ok(Plan {
        shape,
        kind,
        flip,
        kind_reason,
        resolution,
        cav,
        two_part,
    })
}

/// Builds and checks the molds of `loaded`. Fails on bad input (a mold that cannot be made) and
/// on any part that is not a valid closed solid; manufacturability problems are reported in
/// [`MoldSet::checks`], not raised.
pub fn build(loaded: &LoadedDesign, options: &MoldBuildOptions) -> Result<MoldSet, MoldError> {
    let design = &loaded.design;
    let mo = &design.mold;
    let swelling = loaded.material.swelling;
    let Plan {
        shape,
        kind,
        flip,
        kind_reason,
        resolution,
        cav,
        two_part,
    } = plan(design, swelling, options)?;

    let features = parts::Features {
        wall: mo.wall,
        min_wall: options.min_wall,
        clearance: mo.printer_resolution.unwrap_or(0.05).max(0.05),
    };
    let built = match kind {
        MoldKind::Open => parts::open(&cav, &features)?,
        MoldKind::Spacer => parts::spacer(&cav, &features)?,
        MoldKind::TwoPart | MoldKind::Auto => match two_part {
            Some(layout) => parts::two_part(&cav, &features, layout)?,
            None => parts::two_part(&cav, &features, parts::two_part_layout(&cav)?)?,
        },
    };

    let checked = |name: &str, role: String, mesh: Mesh| -> Result<Part, MoldError> {
        let c = check::check(&mesh);
        if !c.ok() {
            return Err(MoldError::Mesh {
                part: name.to_string(),
                problems: c.problems.join("; "),
            });
        }
        Ok(Part {
            name: name.to_string(),
            file: format!("{name}.stl"),
            role,
            mesh,
            check: c,
        })
    };
    let mut out_parts = Vec::new();
    for s in built.parts {
        out_parts.push(checked(s.name, s.role, s.mesh)?);
    }
    let cavity = checked(
        "cavity",
        "the cast gel at mold scale (the cavity as a solid), for inspection or printing a master"
            .into(),
        built.cavity,
    )?;

    let gel_vol = gel_volume(&shape);
    let expected = gel_vol / (swelling[0] * swelling[1] * swelling[2]);
    let rel = (cavity.check.volume - expected) / expected;
    let mut checks = vec![Check {
        name: "volume.cavity".into(),
        status: if rel.abs() <= VOLUME_TOLERANCE {
            Status::Passed
        } else {
            Status::Failed
        },
        message: format!(
            "cavity {:.4} mm³ vs gel volume / (sx sy sz) = {:.4} mm³: {:+.3} % (tolerance {} %)",
            cavity.check.volume,
            expected,
            100.0 * rel,
            100.0 * VOLUME_TOLERANCE
        ),
        value: Some(cavity.check.volume),
        limit: Some(expected),
        locations: Vec::new(),
        largest_tool: None,
    }];
    let (top, bottom) = match &shape.faces {
        Faces::Wave { top, bottom, .. } => (top.as_ref(), bottom.as_ref()),
        Faces::Symmetric(_) => (None, None),
    };
    let machined = match kind {
        MoldKind::Open => manufacture::Machined {
            faces: vec![if flip {
                ("top", top)
            } else {
                ("bottom", bottom)
            }],
            pocket: true,
        },
        MoldKind::Spacer => manufacture::Machined {
            faces: vec![],
            pocket: false,
        },
        _ => manufacture::Machined {
            faces: vec![("bottom", bottom), ("top", top)],
            pocket: true,
        },
    };
    checks.extend(manufacture::tool_checks(&cav, &machined, mo.tool_radius));
    checks.push(manufacture::wall_check(&built.walls, options.min_wall));
    if let Some(res) = mo.printer_resolution {
        let mut f = built.features.clone();
        f.push(("thinnest cavity".into(), built.cavity_thickness.0));
        for (face, p) in [("top", top), ("bottom", bottom)] {
            if let Some(p) = p {
                f.push((format!("{face} ditch depth"), p.ditch_depth / swelling[2]));
                f.push((format!("{face} ridge height"), p.ridge_height / swelling[2]));
            }
        }
        checks.push(manufacture::printer_check(&f, res));
    }

    let orientation_mark = format!(
        "an L engraved{} in the frame band of each part's outer face: the long leg with the \
         arrowhead points along the gel's +x, the short leg along the gel's +y: seen from the \
         gel's top side (the gel's +z) the legs turn counter-clockwise from long to short, seen \
         from its bottom side clockwise.{}{}",
        if kind == MoldKind::Spacer {
            " (cut through)"
        } else {
            ""
        },
        [("top", top), ("bottom", bottom)]
            .iter()
            .filter_map(|(face, p)| p.map(|p| {
                let (along, across) = if p.axis == crate::design::Axis::Y {
                    ("y", "x")
                } else {
                    ("x", "y")
                };
                format!(
                    " The {face} face's wave varies along the gel's {along}: its ditches run \
                     parallel to {across}."
                )
            }))
            .collect::<String>(),
        if flip {
            " The gel lies turned over (180° about x): the mold's +y is the gel's −y."
        } else {
            ""
        }
    );

    Ok(MoldSet {
        design: design.name.clone(),
        source: loaded.source.clone(),
        kind,
        kind_reason,
        swelling,
        tool_radius: mo.tool_radius,
        wall: mo.wall,
        min_wall: options.min_wall,
        surface_resolution: resolution,
        printer_resolution: mo.printer_resolution,
        parts: out_parts,
        cavity,
        gel_volume: gel_vol,
        expected_cavity_volume: expected,
        cavity_thickness: built.cavity_thickness,
        block_min: built.block_min,
        block_max: built.block_max,
        checks,
        orientation_mark,
    })
}

/// The files of `set`: one binary STL per part and the cavity, and `mold.json`. With `strict`
/// and a failed check, only `mold.json`.
pub fn artifacts(set: &MoldSet, strict: bool) -> (Artifacts, MoldReport) {
    let mut files = Artifacts::new();
    let withhold = strict && !set.failed().is_empty();
    let mut sizes = Vec::new();
    for p in set.parts.iter().chain(std::iter::once(&set.cavity)) {
        let bytes = stl::to_bytes(&p.mesh);
        sizes.push(bytes.len());
        if !withhold {
            files.add(p.file.clone(), bytes);
        }
    }
    let report = MoldReport::new(set, &sizes, !withhold);
    files.add("mold.json", report.to_json());
    (files, report)
}

/// Writes the files of `set` into `dir` (created if missing), every file atomically and none
/// when the folder cannot be written. With `strict`, a failed manufacturability check writes
/// only `mold.json` and returns [`MoldError::Strict`].
pub fn write(set: &MoldSet, dir: &Path, strict: bool) -> Result<MoldReport, MoldError> {
    let (files, report) = artifacts(set, strict);
    files.write_to(dir)?;
    let failed = set.failed();
    if strict && !failed.is_empty() {
        return Err(MoldError::Strict {
            count: failed.len(),
            names: failed
                .iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            report: dir.join("mold.json").display().to_string(),
        });
    }
    Ok(report)
}
