//! The `[field]` section checked when a design loads: every discretisation setting within the
//! bound the solver itself checks (`Discretisation`'s [`Bound`]s, reported at the key), the
//! solver fits the electrodes, and the discretisation asks for no more unknowns than the dense
//! solvers factorise. Runs after the design's value checks (`design::validate`).

use super::csm3d::plate_unknowns;
use super::layout::{Bound, Discretisation, Range};
use crate::design::validate::p;
use crate::design::{Checker, Design, Electrodes, FieldBasis, FieldSolverChoice, WorldAxis};
use crate::num::num;

/// The `[field]` section's problems with `design`, into `c`.
pub fn preflight(design: &Design, c: &mut Checker) {
    let f = &design.field;
    let count = |n: Option<u32>| n.map(f64::from);
    for (bound, v) in [
        (Discretisation::SPACING, f.spacing),
        (Discretisation::SETBACK, f.setback),
        (Discretisation::PATCH_SIZE, f.patch_size),
        (Discretisation::EDGE_LEVELS, count(f.edge_levels)),
        (Discretisation::RIM_LAYERS, count(f.rim_layers)),
        (Discretisation::CYLINDER_POINTS, count(f.cylinder_points)),
        (Discretisation::CYLINDER_SETBACK, f.cylinder_setback),
        (Discretisation::CYLINDER_LEVELS, count(f.cylinder_levels)),
    ] {
        if let Some(v) = v {
            check_bound(c, &bound, v);
        }
    }
    if let Some(s) = f.spacing {
        let two_d = match f.solver {
            FieldSolverChoice::Csm2d => true,
            FieldSolverChoice::Auto => matches!(design.electrodes, Electrodes::Array(_)),
            _ => false,
        };
        // Each strip's cross-section has at least (its two shorter extents) × 2 / spacing
        // contour points; at spacing = 1e-9 mm the solver aborted allocating them.
        if two_d && s.is_finite() && s > 0.0 {
            let lower: f64 = design
                .electrodes
                .plates()
                .iter()
                .map(|b| {
                    let e = [2.0 * b.half[0], 2.0 * b.half[1], 2.0 * b.half[2]];
                    let longest = e.iter().copied().fold(0.0, f64::max);
                    2.0 * (e.iter().sum::<f64>() - longest) / s
                })
                .sum();
            if lower > MAX_UNKNOWNS_2D as f64 {
                c.fail(
                    p(&["field.spacing"]),
                    format!(
                        "a {} mm spacing gives at least {lower:.1e} contour points on the \
                         strips, more than the 2-D solver accepts ({MAX_UNKNOWNS_2D}); use a \
                         larger spacing",
                        num(s)
                    ),
                );
            }
        }
    }
    check_field_3d(c, design);
    if let Some(h) = f.surface_height {
        c.positive(&["field.surface_height"], h, "mm");
    }
    let uniform = matches!(design.electrodes, Electrodes::Uniform(_));
    match f.solver {
        FieldSolverChoice::Uniform if !uniform => c.fail(
            p(&["field.solver"]),
            "solver = \"uniform\" needs electrodes.kind = \"uniform\"; use \"auto\", \"csm2d\" or \"csm3d\"",
        ),
        FieldSolverChoice::Csm2d | FieldSolverChoice::Csm3d if uniform => c.fail(
            p(&["field.solver"]),
            "an ideal uniform field has no electrodes to simulate charges on; use \"auto\" or \"uniform\"",
        ),
        _ => {}
    }
}

/// `v`, the design's value of `bound`'s setting, against the solver's own bound, reported at
/// `field.KEY` in the design's words.
fn check_bound(c: &mut Checker, bound: &Bound, v: f64) {
    let path = ["field", bound.key];
    match bound.range {
        Range::Positive => c.positive(&path, v, bound.unit),
        Range::Within(lo, hi) => c.within(&path, v, lo, hi, bound.unit),
        // Counts are u32 in the design, so `v` is a whole number.
        Range::Count(min, max) => c.count(&path, v as u32, min, max, bound.key),
        Range::AtLeast(_) => {
            if let Some(why) = bound.violation(v) {
                c.fail(p(&path), why);
            }
        }
    }
}

/// Most 3-D unknowns a design may ask for (a dense LU of 6,000 takes seconds; the default
/// 4 × 4 matrix has 256).
pub const MAX_UNKNOWNS_3D: usize = 6000;
/// Most 2-D contour points (the dense matrix of 20,000 is 3.2 GB; the default 16-strip array
/// has ~1,600).
pub const MAX_UNKNOWNS_2D: usize = 20000;

/// `[field]` 3-D discretisation: a patch no larger than the plates, a basis that fits the
/// electrodes and the other keys, and a total number of unknowns the dense solver can
/// factorise.
fn check_field_3d(c: &mut Checker, design: &Design) {
    let f = &design.field;
    let plates = design.electrodes.plates();
    let sides: Vec<[f64; 2]> = plates
        .iter()
        .map(|b| {
            let n = match b.normal {
                WorldAxis::X => 0,
                WorldAxis::Y => 1,
                WorldAxis::Z => 2,
            };
            let o: Vec<usize> = (0..3).filter(|&k| k != n).collect();
            [2.0 * b.half[o[0]], 2.0 * b.half[o[1]]]
        })
        .collect();
    if let Some(s) = f.patch_size {
        let largest = sides.iter().flatten().copied().fold(0.0, f64::max);
        if s.is_finite() && s > 0.0 && largest > 0.0 && s > largest {
            c.fail(
                p(&["field.patch_size"]),
                format!(
                    "a {} mm patch is larger than every electrode plate (largest side \
                     {largest} mm); give at most {largest} mm",
                    num(s)
                ),
            );
            return;
        }
    }
    if f.basis == Some(FieldBasis::Macro) {
        if design.electrodes.has_cylinder() {
            c.fail(
                p(&["field.basis"]),
                "the macro basis is built from isolated plates and takes plates only; this \
                 design has a cylinder electrode (use `basis = \"edge-wrap\"`, the patches)",
            );
            return;
        }
        if let Some(key) = f.patch_option() {
            c.fail(
                p(&["field", key]),
                format!(
                    "{key} shapes the 3-D patches, and `basis = \"macro\"` has none (its \
                     plates are meshed once, isolated); remove {key} or choose a patch basis"
                ),
            );
            return;
        }
    }
    let three_d = match f.solver {
        FieldSolverChoice::Csm3d => true,
        FieldSolverChoice::Auto => !matches!(
            design.electrodes,
            Electrodes::Uniform(_) | Electrodes::Array(_)
        ),
        _ => false,
    };
    if !three_d || f.patch_option().is_none() {
        return;
    }
    let mut disc = Discretisation::default();
    disc.patch_size = f.patch_size.unwrap_or(disc.patch_size);
    disc.edge_levels = f.edge_levels.unwrap_or(disc.edge_levels);
    disc.rim_layers = f.rim_layers.unwrap_or(disc.rim_layers);
    // A setting outside its bound has been reported above; there is nothing to count.
    if disc.validate().is_err() {
        return;
    }
    let max = MAX_UNKNOWNS_3D;
    // Counting the unknowns lists every patch cut: at patch_size = 1e-9 mm that list alone
    // exhausted the memory of `gelcad check`. Each side has at least side / patch_size
    // patches (and two), so refuse far beyond the limit on that bound before counting (near
    // the limit the exact count below says more).
    let at_least = |side: f64| (side / disc.patch_size).ceil().max(2.0);
    let lower: f64 = sides.iter().map(|&[a, b]| at_least(a) * at_least(b)).sum();
    if lower > 100.0 * max as f64 {
        c.fail(
            p(&["field.patch_size"]),
            format!(
                "{} mm patches give at least {lower:.1e} unknowns on these plates, more than \
                 the 3-D solver accepts ({max}); use larger patches",
                num(disc.patch_size)
            ),
        );
        return;
    }
    let unknowns: usize = sides
        .iter()
        .map(|&[a, b]| plate_unknowns(a, b, &disc))
        .sum();
    if unknowns > max {
        // The first patch option set (one is: `patch_option` above).
        let key = f.patch_option().unwrap_or("patch_size");
        c.fail(
            p(&["field", key]),
            format!(
                "patch_size {} mm, edge_levels {}, rim_layers {} give {unknowns} unknowns on \
                 these plates, more than the 3-D solver accepts ({max}); use larger patches or \
                 fewer levels",
                num(disc.patch_size),
                disc.edge_levels,
                disc.rim_layers,
            ),
        );
    }
}
