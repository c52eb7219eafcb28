//! What the model a scene resolves to would refuse, checked when the design loads so that a
//! run fails before it simulates, not part-way: a kinematic run's links, its `until` on an
//! observable only the lattice computes and an unstable explicit adsorption step; a lattice
//! run's mesh.

use super::{ModelKind, choose_model};
use crate::body::kinematic;
use crate::design::validate::{MAX_LINKS, p};
use crate::design::{Checker, Design, Fixture};
use crate::geometry::GelShape;
use crate::geometry::mesh::{Mesh, MeshError};
use crate::num::num;

/// A clamped strip's links fit its free length, and not too many of them.
pub fn check_links(design: &Design, shape: &GelShape, c: &mut Checker) {
    let s = &design.simulate;
    let Fixture::Clamp(cl) = &design.gel.fixture else {
        return;
    };
    let free = shape.length_from(cl.end) - cl.length;
    if free > 0.0 && s.link_length > free {
        c.fail(
            p(&["simulate.link_length"]),
            format!(
                "a {} mm link is longer than the free length of the strip ({:.3} mm)",
                num(s.link_length),
                num(free)
            ),
        );
    }
    if free > 0.0 && s.link_length > 0.0 && free / s.link_length > MAX_LINKS {
        c.fail(
            p(&["simulate.link_length"]),
            format!(
                "{} mm links cut the {:.3} mm free length into {:.0e} links, more than \
                 {MAX_LINKS:.0e}: increase simulate.link_length",
                num(s.link_length),
                num(free),
                free / s.link_length
            ),
        );
    }
}

/// The chosen model's problems with `design`, whose gel resolved to `shape`, into `c` (run on a
/// design with no other problem: the model would not get that far).
pub fn preflight(design: &Design, shape: &GelShape, c: &mut Checker) {
    let (model, reason) = choose_model(design);
    match model {
        ModelKind::Kinematic => {
            for (k, step) in design.program.step.iter().enumerate() {
                let Some(u) = &step.until else { continue };
                if !kinematic::OBSERVABLES.contains(&u.observable.as_str()) {
                    c.fail(
                        p(&["program", "step", &k.to_string(), "until", "observable"]),
                        format!(
                            "`{}` is computed by the lattice model only, and this scene runs the \
                             kinematic model ({reason}); watch one of {} or set simulate.model = \
                             \"lattice\"",
                            u.observable,
                            kinematic::OBSERVABLES.join(", ")
                        ),
                    );
                }
            }
            let material = design.material.resolve();
            let dt = design
                .simulate
                .dt
                .unwrap_or(ModelKind::Kinematic.default_dt());
            if let Some(message) =
                kinematic::unstable_step(&material, dt, design.simulate.integrator)
            {
                c.fail(p(&["simulate.dt"]), message);
            }
        }
        ModelKind::Lattice => {
            let s = &design.simulate;
            if let Err(e) = Mesh::build(shape, s.resolution, s.layers) {
                let key = match e {
                    MeshError::Layers(_) => "simulate.layers",
                    // The layers are at fault when the plan alone is a quarter of the limit.
                    MeshError::TooLarge {
                        cells,
                        limit,
                        layers,
                        ..
                    } if cells / (layers - 1).max(1) as f64 <= limit as f64 / 4.0 => {
                        "simulate.layers"
                    }
                    MeshError::Inverted { .. } => "gel.thickness",
                    _ => "simulate.resolution",
                };
                c.fail(p(&[key]), e.to_string());
            }
        }
    }
}
