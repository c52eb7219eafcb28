//! What the model a scene resolves to would refuse, checked when the design loads so that a
//! run fails before it simulates, not part-way: a kinematic run's links, its `until` on an
//! observable only the lattice computes and an unstable explicit adsorption step; a lattice
//! run's mesh.

use super::{ModelKind, choose_model};
use crate::body::kinematic;
use crate::design::validate::{MAX_LINKS, p};
use crate::design::{Checker, Design, Fixture};
use crate::geometry::GelShape;
use crate::geometry::mesh::{self, Mesh, MeshError};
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
            if design.simulate.scatter.is_some() {
                c.fail(
                    p(&["simulate.scatter"]),
                    "seeded imperfections act on the lattice model's columns and springs; this \
                     scene resolves to the kinematic model (set simulate.model = \"lattice\", or \
                     vary material values with `gelcad sweep`)",
                );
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
            for (k, step) in design.program.step.iter().enumerate() {
                if step.controller.is_some() {
                    c.fail(
                        p(&["program", "step", &k.to_string(), "controller"]),
                        format!(
                            "a controller predicts on copies of the running model, which only the \
                             kinematic model can make, and this scene runs the lattice ({reason}); \
                             run it on a scene the kinematic model takes (a strip clamped in free space, simulate.model = \"auto\" or \"kinematic\"), or write the program with `until` events"
                        ),
                    );
                }
            }
            let s = &design.simulate;
            if let Some(layers) = s.layers.filter(|&l| l >= 2) {
                let h = shape.min_thickness(s.resolution.max(1e-3));
                let bound = mesh::finest_resolution(h, layers);
                if s.resolution < bound * (1.0 - 1e-9) {
                    c.fail(
                        p(&["simulate.resolution"]),
                        format!(
                            "{} mm is finer than simulate.layers = {layers} supports where this gel \
                             is thinnest, {} mm: below h / (1.5 (layers - 1)) = {} mm the cells are over \
                             1.5 times taller than wide, shear-soft, and refining moves results the wrong way \
                             (docs/VALIDATION.md \"Stable ranges\"); remove simulate.layers \
                             to let the layers follow the resolution, or set it to at least {}",
                            num(s.resolution),
                            num(h),
                            format_args!("{bound:.3}"),
                            1 + (h / (mesh::MAX_CELL_ASPECT * s.resolution)).ceil() as u32
                        ),
                    );
                }
            }
            let layers = mesh::layers_for(shape, s.resolution, s.layers);
            if design.material.poisson_ratio.is_some() && (2..3).contains(&layers) {
                let h = shape.min_thickness(s.resolution.max(1e-3));
                // Half the thinnest thickness gives 1 + round(2) = 3 layers, clear of the
                // rounding edge at h / 1.5.
                let remedy = if s.layers.is_some() {
                    format!(
                        "set simulate.layers to at least 3 (with simulate.resolution at least {} mm, \
                         the cells' aspect bound)",
                        format_args!("{:.3}", mesh::finest_resolution(h, 3))
                    )
                } else {
                    format!(
                        "set simulate.resolution to {} mm or finer (3 layers where the gel is {} \
                         mm thin)",
                        format_args!("{:.3}", (h / 2.0 * 1e3).floor() / 1e3),
                        num(h)
                    )
                };
                c.fail(
                    p(&["material.poisson_ratio"]),
                    format!(
                        "the volume term needs at least 3 particle layers (two cells through the \
                         thickness), and this scene has {layers}: one cell's centre does not see \
                         the bending, so the term would only soften the springs (a clamped strip \
                         sags 16 % more at 0.45, docs/VALIDATION.md \"Poisson ratio\"); {remedy}, \
                         or remove material.poisson_ratio"
                    ),
                );
            }
            if let Err(e) = Mesh::for_design(shape, s) {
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
