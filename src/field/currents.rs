//! The current each electrode delivers to the solution: the flux of the current density
//! through a closed surface just outside it (a box around a plate, a can around an upright
//! cylinder), integrated with two-point Gauss–Legendre panels no longer than the surface's
//! distance from the electrode. Works on any solver through `FieldSolver`, so the 2-D strips,
//! the 3-D patches and the macro basis all give their currents the same way; over a layout the
//! currents sum to zero (the insulating floor and tank take none), which the tests check.
//!
//! Positive: the current leaves the electrode into the solution (an anode), mA.

use nalgebra::{Point3, Vector3};

use super::layout::{Layout, Shape};
use super::{FieldError, FieldSolver};

/// How far the surface stands off an electrode, mm: 1 mm, less where another electrode (or the
/// floor, z = 0) is closer than 2.5 mm.
fn standoff(layout: &Layout, k: usize) -> f64 {
    let bounds = |e: &super::Electrode| -> ([f64; 3], [f64; 3]) {
        match &e.shape {
            Shape::Plate(p) => {
                let n = p.half_u.cross(&p.half_v).normalize() * (0.5 * p.thickness);
                let corners = [1.0, -1.0].into_iter().flat_map(|a| {
                    [1.0, -1.0].into_iter().flat_map(move |b| {
                        [1.0, -1.0].map(|c| p.center + p.half_u * a + p.half_v * b + n * c)
                    })
                });
                let mut lo = [f64::INFINITY; 3];
                let mut hi = [f64::NEG_INFINITY; 3];
                for q in corners {
                    for i in 0..3 {
                        lo[i] = lo[i].min(q[i]);
                        hi[i] = hi[i].max(q[i]);
                    }
                }
                (lo, hi)
            }
            Shape::Cylinder(c) => (
                [c.base.x - c.radius, c.base.y - c.radius, c.base.z],
                [c.base.x + c.radius, c.base.y + c.radius, c.top()],
            ),
        }
    };
    let (lo, hi) = bounds(&layout.electrodes[k]);
    let mut nearest = lo[2].max(0.0);
    for (j, e) in layout.electrodes.iter().enumerate() {
        if j == k {
            continue;
        }
        let (a, b) = bounds(e);
        let gap = (0..3)
            .map(|i| (a[i] - hi[i]).max(lo[i] - b[i]).max(0.0))
            .fold(0.0f64, |m, g| m.hypot(g));
        nearest = nearest.min(gap);
    }
    (0.4 * nearest).clamp(1e-3, 1.0)
}

/// Two-point Gauss–Legendre nodes and weights on [0, len] in panels of at most `h`.
fn panels(len: f64, h: f64) -> Vec<(f64, f64)> {
    let n = (len / h).ceil().max(1.0) as usize;
    let w = len / n as f64;
    let g = 0.5 / 3f64.sqrt();
    (0..n)
        .flat_map(|k| {
            let c = (k as f64 + 0.5) * w;
            [(c - g * w, 0.5 * w), (c + g * w, 0.5 * w)]
        })
        .collect()
}

/// ∫ i·n over the rectangle `origin + s·u + t·v` (s, t ∈ [0, 1]), n = u × v / |u × v|.
fn face_flux(
    solver: &dyn FieldSolver,
    origin: Point3<f64>,
    u: Vector3<f64>,
    v: Vector3<f64>,
    h: f64,
) -> Result<f64, FieldError> {
    let n = u.cross(&v).normalize();
    let (lu, lv) = (u.norm(), v.norm());
    let (pu, pv) = (panels(lu, h), panels(lv, h));
    let mut flux = 0.0;
    for &(s, ws) in &pu {
        for &(t, wt) in &pv {
            let p = origin + u * (s / lu) + v * (t / lv);
            flux += solver.try_current_density(&p)?.dot(&n) * ws * wt;
        }
    }
    Ok(flux)
}

/// The current out of electrode `k` of `layout` under `solver`, mA.
pub fn electrode_current(
    solver: &dyn FieldSolver,
    layout: &Layout,
    k: usize,
) -> Result<f64, FieldError> {
    let d = standoff(layout, k);
    // Panels twice the standoff: the field varies on the scale of d there, and two Gauss
    // points per panel keep the plate pair within 2.3 % of Palmer's formula and the layouts'
    // currents summing to zero within 1 % (tests/field_currents.rs).
    let h = 2.0 * d;
    match &layout.electrodes[k].shape {
        Shape::Plate(p) => {
            let n = p.half_u.cross(&p.half_v).normalize();
            // The box's half extents along u, v and the normal.
            let (eu, ev) = (p.half_u.normalize(), p.half_v.normalize());
            let (a, b, c) = (
                p.half_u.norm() + d,
                p.half_v.norm() + d,
                0.5 * p.thickness + d,
            );
            let axes = [eu * a, ev * b, n * c];
            let mut flux = 0.0;
            // Each pair of opposite faces: the face at +axis with outward normal +axis.
            for i in 0..3 {
                let (j, k) = ((i + 1) % 3, (i + 2) % 3);
                for sign in [1.0, -1.0] {
                    let centre = p.center + axes[i] * sign;
                    // Edges spanning the face, ordered so u × v points outward.
                    let (u, v) = if sign > 0.0 {
                        (axes[j] * 2.0, axes[k] * 2.0)
                    } else {
                        (axes[k] * 2.0, axes[j] * 2.0)
                    };
                    let origin = centre - u * 0.5 - v * 0.5;
                    flux += face_flux(solver, origin, u, v, h)?;
                }
            }
            Ok(flux)
        }
        Shape::Cylinder(cy) => {
            // A can of radius r + d from the floor (which takes no current) to d above the top.
            let r = cy.radius + d;
            let top = cy.top() + d;
            let z0 = cy.base.z.max(0.0);
            let around = panels(2.0 * std::f64::consts::PI * r, h);
            let up = panels(top - z0, h);
            let mut flux = 0.0;
            for &(s, ws) in &around {
                let phi = s / r;
                let n = Vector3::new(phi.cos(), phi.sin(), 0.0);
                for &(z, wz) in &up {
                    let p = Point3::new(cy.base.x + r * n.x, cy.base.y + r * n.y, z0 + z);
                    flux += solver.try_current_density(&p)?.dot(&n) * ws * wz;
                }
            }
            // The top disc, by rings.
            for &(rho, wr) in &panels(r, h) {
                for &(s, ws) in &panels(2.0 * std::f64::consts::PI * rho, h) {
                    let phi = s / rho;
                    let p = Point3::new(
                        cy.base.x + rho * phi.cos(),
                        cy.base.y + rho * phi.sin(),
                        top,
                    );
                    flux += solver.try_current_density(&p)?.z * ws * wr;
                }
            }
            Ok(flux)
        }
    }
}

/// Every electrode's current, mA, in layout order.
pub fn electrode_currents(
    solver: &dyn FieldSolver,
    layout: &Layout,
) -> Result<Vec<f64>, FieldError> {
    use rayon::prelude::*;
    // Each electrode on its own: the same numbers whatever the thread count.
    (0..layout.electrodes.len())
        .into_par_iter()
        .map(|k| electrode_current(solver, layout, k))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panels_integrate_a_cubic_exactly() {
        let q: f64 = panels(3.0, 0.7).iter().map(|(x, w)| w * x.powi(3)).sum();
        assert!((q - 81.0 / 4.0).abs() < 1e-12, "{q}");
    }
}
