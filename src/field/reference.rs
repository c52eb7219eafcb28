//! A converged reference for box-shaped electrodes (plates, cubes, zero-thickness sheets): a
//! validation tool, never used by the solvers (docs/VALIDATION.md, "3-D converged reference").
//!
//! The default 3-D basis (a few shaped patches per face) is tuned, and every refinement of it
//! so far failed to converge at the plate corners; a measurement taken from a finer run of the
//! same basis inherits its error. This module is the plain method instead, whose convergence
//! is shown against published capacitances (the unit cube, the thin square plate):
//! - piecewise-constant surface charge on rectangles (each a closed-form potential and field,
//!   `PatchKernel::rect_potential`), collocated at the rectangle centres;
//! - on every face of the box, the cuts along each axis are graded by a power law toward both
//!   ends of the axis, x_k = h·(1 − (1 − k/n)^p): cells shrink toward every edge and, as a
//!   tensor product, toward every corner; a rim (the 0.2 mm side face) is graded across the
//!   thickness toward both box edges the same way. Power grading with p ≥ 2 keeps the
//!   density's relative change across a cell bounded next to an edge singularity
//!   (d^(−1/2) at a thin edge, r^(−1/3) at a 90° box edge); p = 4 is the measured best;
//! - the layout's mirror symmetries (planes x = x0, y = y0, z = z0, each with an even or odd
//!   parity) reduce the unknowns to one fundamental domain: the column of a panel sums its
//!   mirror images with their signs. An isolated box has 2³ parity classes ([`isolated`]
//!   solves the even one); the 4 × 4 checkerboard is odd in x and y and even in z, an eighth
//!   of the matrix.
//!
//! Beyond `NEAR_DIAGONALS` a rectangle is a point charge with its quadrupole, whose error falls
//! like (size/distance)⁴; the capacitances converge to the published values to 1e-5 with it. φ = q/r: 1/4πε is absorbed, so a
//! capacitance comes out in units of 4πε·mm.

use faer::Mat;
use faer::linalg::solvers::Solve;
use nalgebra::{Point3, Vector3};

use super::FieldError;
use super::csm3d::PatchKernel;
use super::layout::Layout;

/// Within this many panel diagonals the closed form; beyond, point charge + quadrupole.
const NEAR_DIAGONALS: f64 = 4.0;

/// An axis-aligned box electrode: centre and half extents (mm). A zero half extent makes a
/// sheet of zero thickness (one layer of panels carrying the total charge of both sides).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxElectrode {
    pub center: Point3<f64>,
    pub half: [f64; 3],
}

impl BoxElectrode {
    /// The boxes of a layout's plates, in electrode order. The reference's panels are
    /// axis-aligned, so a tilted plate or a cylinder is refused.
    pub fn of_layout(layout: &Layout) -> Result<Vec<BoxElectrode>, FieldError> {
        layout
            .electrodes
            .iter()
            .map(|e| {
                let plate = e.as_plate().ok_or_else(|| {
                    FieldError::BadDiscretisation(
                        "the reference takes plates only, not cylinders".into(),
                    )
                })?;
                let mut half = [0.0; 3];
                for h in plate.half_axes() {
                    let k = h.iamax();
                    if h.norm() - h[k].abs() > 1e-12 * (1.0 + h.norm()) || half[k] != 0.0 {
                        return Err(FieldError::BadDiscretisation(
                            "the reference takes axis-aligned plates only".into(),
                        ));
                    }
                    half[k] = h[k].abs();
                }
                Ok(BoxElectrode {
                    center: plate.center,
                    half,
                })
            })
            .collect()
    }
}

/// Graded cells per half extent along x, y, z, and the grading power p (1 = uniform).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grading {
    pub cells: [usize; 3],
    pub power: f64,
}

/// A uniformly charged rectangle on a box face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Panel {
    pub center: Point3<f64>,
    /// The axis of the normal; the panel spans the other two axes.
    pub normal: usize,
    /// Half sides along the two in-plane axes, in increasing axis order.
    pub half: [f64; 2],
    pub electrode: usize,
}

impl Panel {
    /// The in-plane axes, in increasing order.
    pub fn axes(&self) -> (usize, usize) {
        match self.normal {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        }
    }

    /// A point on the panel at fractions (s, t) ∈ [−1, 1]² of its half sides.
    pub fn at(&self, s: f64, t: f64) -> Point3<f64> {
        let (u, v) = self.axes();
        let mut p = self.center;
        p[u] += s * self.half[0];
        p[v] += t * self.half[1];
        p
    }

    /// Potential at `x` of this panel with unit charge, centred at `c` (a mirror image of its
    /// centre: an axis-aligned rectangle reflected in an axis plane is itself, moved).
    #[inline]
    pub fn unit_potential(&self, c: &Point3<f64>, x: &Point3<f64>) -> f64 {
        self.unit_potential_within(NEAR_DIAGONALS, c, x)
    }

    /// [`Panel::unit_potential`] with the closed form only within `diagonals` panel diagonals.
    #[inline]
    pub fn unit_potential_within(&self, diagonals: f64, c: &Point3<f64>, x: &Point3<f64>) -> f64 {
        let (u, v) = self.axes();
        let (a, b) = (self.half[0], self.half[1]);
        let d = x - c;
        let d2 = d.norm_squared();
        let diag2 = 4.0 * (a * a + b * b);
        if d2 < diagonals * diagonals * diag2 {
            return PatchKernel::rect_potential(a, b, d[u], d[v], d[self.normal]);
        }
        let q = self.quadrupole();
        let quad = q[0] * d.x * d.x + q[1] * d.y * d.y + q[2] * d.z * d.z;
        let inv = 1.0 / d2.sqrt();
        inv + 0.5 * quad * inv * inv * inv * inv * inv
    }

    /// E at `x` of this panel with unit charge, centred at `c`.
    #[inline]
    pub fn unit_field(&self, c: &Point3<f64>, x: &Point3<f64>) -> Vector3<f64> {
        let (u, v) = self.axes();
        let (a, b) = (self.half[0], self.half[1]);
        let d = x - c;
        let d2 = d.norm_squared();
        let diag2 = 4.0 * (a * a + b * b);
        if d2 < NEAR_DIAGONALS * NEAR_DIAGONALS * diag2 {
            let (eu, ev, en) = PatchKernel::rect_field(a, b, d[u], d[v], d[self.normal]);
            let mut e = Vector3::zeros();
            e[u] = eu;
            e[v] = ev;
            e[self.normal] = en;
            return e;
        }
        let q = self.quadrupole();
        let quad = q[0] * d.x * d.x + q[1] * d.y * d.y + q[2] * d.z * d.z;
        let inv = 1.0 / d2.sqrt();
        let (inv2, inv5) = (inv * inv, inv * inv * inv * inv * inv);
        let grad = Vector3::new(q[0] * d.x, q[1] * d.y, q[2] * d.z);
        d * (inv2 * inv + 2.5 * quad * inv5 * inv2) - grad * inv5
    }

    /// Traceless second moments of the unit charge along x, y, z (a uniform rectangle:
    /// (2a² − b²)/3, (2b² − a²)/3 in plane, −(a² + b²)/3 along the normal).
    #[inline]
    fn quadrupole(&self) -> [f64; 3] {
        let (u, v) = self.axes();
        let (a2, b2) = (self.half[0] * self.half[0], self.half[1] * self.half[1]);
        let mut q = [0.0; 3];
        q[u] = (2.0 * a2 - b2) / 3.0;
        q[v] = (2.0 * b2 - a2) / 3.0;
        q[self.normal] = -(a2 + b2) / 3.0;
        q
    }
}

/// Cuts of [−h, h], graded by the power `p` toward both ends: n cells per half, 0 included.
pub fn graded_axis(h: f64, n: usize, p: f64) -> Vec<f64> {
    let pos: Vec<f64> = (0..=n)
        .map(|k| h * (1.0 - (1.0 - k as f64 / n as f64).powf(p)))
        .collect();
    let mut cuts: Vec<f64> = pos.iter().rev().map(|x| -x).collect();
    cuts.extend_from_slice(&pos[1..]);
    cuts
}

/// The panels of one box: both faces normal to each axis with a non-zero extent in plane (one
/// layer for a sheet's zero extent), each a tensor product of the graded cuts of its two axes.
pub fn box_panels(b: &BoxElectrode, g: &Grading, electrode: usize) -> Vec<Panel> {
    let cuts: Vec<Vec<f64>> = (0..3)
        .map(|k| {
            if b.half[k] > 0.0 {
                graded_axis(b.half[k], g.cells[k].max(1), g.power)
            } else {
                vec![0.0]
            }
        })
        .collect();
    let mut out = Vec::new();
    for normal in 0..3 {
        let (u, v) = match normal {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        };
        if b.half[u] == 0.0 || b.half[v] == 0.0 {
            continue; // a sheet's rims have no area
        }
        let sides: &[f64] = if b.half[normal] > 0.0 {
            &[-1.0, 1.0]
        } else {
            &[0.0]
        };
        for &side in sides {
            for cu in cuts[u].windows(2) {
                for cv in cuts[v].windows(2) {
                    let mut c = b.center;
                    c[normal] += side * b.half[normal];
                    c[u] += 0.5 * (cu[0] + cu[1]);
                    c[v] += 0.5 * (cv[0] + cv[1]);
                    out.push(Panel {
                        center: c,
                        normal,
                        half: [0.5 * (cu[1] - cu[0]), 0.5 * (cv[1] - cv[0])],
                        electrode,
                    });
                }
            }
        }
    }
    out
}

/// The panels of every box, electrode e the index of its box.
pub fn mesh(boxes: &[BoxElectrode], g: &Grading) -> Vec<Panel> {
    boxes
        .iter()
        .enumerate()
        .flat_map(|(e, b)| box_panels(b, g, e))
        .collect()
}

/// A mirror plane `x[axis] = at` of the layout and the solution's parity under it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mirror {
    pub axis: usize,
    pub at: f64,
    pub odd: bool,
}

/// A solved reference: the fundamental domain's panels, their charges and the mirrors.
#[derive(Debug, Clone)]
pub struct Reference {
    pub panels: Vec<Panel>,
    pub charges: Vec<f64>,
    pub mirrors: Vec<Mirror>,
}

/// The images of a point under every element of the mirror group, with their signs.
fn images(mirrors: &[Mirror], c: &Point3<f64>) -> Vec<(Point3<f64>, f64)> {
    (0..1usize << mirrors.len())
        .map(|mask| {
            let mut p = *c;
            let mut sign = 1.0;
            for (k, m) in mirrors.iter().enumerate() {
                if mask & (1 << k) != 0 {
                    p[m.axis] = 2.0 * m.at - p[m.axis];
                    if m.odd {
                        sign = -sign;
                    }
                }
            }
            (p, sign)
        })
        .collect()
}

impl Reference {
    /// Solves φ = `volts[electrode]` at every panel centre of the fundamental domain. `all`
    /// is the whole mesh, which must be symmetric under the mirrors (no panel on a mirror
    /// plane); with an odd mirror the net charge and the common φ0 of the bordered system
    /// vanish by symmetry, so the square system P q = V is the whole problem.
    pub fn solve(all: &[Panel], mirrors: &[Mirror], volts: &[f64]) -> Result<Self, FieldError> {
        let bad = all.iter().find(|p| p.electrode >= volts.len());
        if let Some(bad) = bad {
            return Err(FieldError::BadDiscretisation(format!(
                "reference panel of electrode {} but {} voltages",
                bad.electrode,
                volts.len()
            )));
        }
        let mut r = Self::solve_excitations(all, mirrors, &[&|p: &Panel| volts[p.electrode]])?;
        Ok(r.remove(0))
    }

    /// Solves φ = `f(panel)` at every panel centre of the fundamental domain for each
    /// excitation `f`, sharing one factorisation (an excitation must have the mirrors'
    /// parities for the solve to be the whole problem's).
    pub fn solve_excitations(
        all: &[Panel],
        mirrors: &[Mirror],
        excitations: &[&dyn Fn(&Panel) -> f64],
    ) -> Result<Vec<Self>, FieldError> {
        let scale = all
            .iter()
            .map(|p| p.center.coords.amax())
            .fold(1.0, f64::max);
        let tol = 1e-9 * scale;
        if all.iter().any(|p| {
            mirrors
                .iter()
                .any(|m| (p.center[m.axis] - m.at).abs() <= tol)
        }) {
            return Err(FieldError::BadDiscretisation(
                "a reference panel is centred on a mirror plane".into(),
            ));
        }
        let panels: Vec<Panel> = all
            .iter()
            .filter(|p| mirrors.iter().all(|m| p.center[m.axis] > m.at))
            .copied()
            .collect();
        if panels.len() << mirrors.len() != all.len() {
            return Err(FieldError::BadDiscretisation(format!(
                "reference mesh is not symmetric under the mirrors ({} of {} panels in the \
                 fundamental domain)",
                panels.len(),
                all.len()
            )));
        }
        let n = panels.len();
        let mut a = Mat::<f64>::zeros(n, n);
        for (j, s) in panels.iter().enumerate() {
            for (c, sign) in images(mirrors, &s.center) {
                let col = a.col_mut(j);
                for (i, x) in col.iter_mut().enumerate() {
                    *x += sign * s.unit_potential(&c, &panels[i].center);
                }
            }
        }
        let rhs = Mat::<f64>::from_fn(n, excitations.len(), |i, k| excitations[k](&panels[i]));
        let q = a.partial_piv_lu().solve(&rhs);
        (0..excitations.len())
            .map(|k| {
                let charges: Vec<f64> = (0..n).map(|i| q[(i, k)]).collect();
                if charges.iter().any(|c| !c.is_finite()) {
                    return Err(FieldError::Singular(
                        "reference collocation matrix is singular".into(),
                    ));
                }
                Ok(Reference {
                    panels: panels.clone(),
                    charges,
                    mirrors: mirrors.to_vec(),
                })
            })
            .collect()
    }

    /// The net charge of the whole mesh, every mirror image included: for an isolated box at
    /// 1 V its capacitance, in units of 4πε·mm; zero under any odd mirror.
    pub fn total_charge(&self) -> f64 {
        let sign: f64 = images(&self.mirrors, &Point3::origin())
            .iter()
            .map(|(_, s)| s)
            .sum();
        sign * self.charges.iter().sum::<f64>()
    }

    /// Every panel of the whole mesh (the fundamental domain and its mirror images) with its
    /// charge. An image keeps the electrode index of its fundamental panel.
    pub fn expanded(&self) -> Vec<(Panel, f64)> {
        let mut out = Vec::with_capacity(self.panels.len() << self.mirrors.len());
        for (s, q) in self.panels.iter().zip(&self.charges) {
            for (c, sign) in images(&self.mirrors, &s.center) {
                out.push((Panel { center: c, ..*s }, sign * q));
            }
        }
        out
    }

    /// φ at `x` (V).
    pub fn potential(&self, x: &Point3<f64>) -> f64 {
        let mut phi = 0.0;
        for (s, q) in self.panels.iter().zip(&self.charges) {
            for (c, sign) in images(&self.mirrors, &s.center) {
                phi += sign * q * s.unit_potential(&c, x);
            }
        }
        phi
    }

    /// E at `x` (V/mm).
    pub fn field(&self, x: &Point3<f64>) -> Vector3<f64> {
        let mut e = Vector3::zeros();
        for (s, q) in self.panels.iter().zip(&self.charges) {
            for (c, sign) in images(&self.mirrors, &s.center) {
                e += s.unit_field(&c, x) * (sign * q);
            }
        }
        e
    }
}

/// Where a test point on a plate sits, for the boundary-error classes of docs/VALIDATION.md
/// (the same as `examples/field_probe3d.rs`): the plate's four corners (all through the
/// thickness), the rims, the face edge lines (a face point on a plate edge), the face interior.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    FaceInterior = 0,
    FaceEdge = 1,
    Rim = 2,
    Corner = 3,
}

/// The class of point `p` on panel `s` of box `b` (a plate normal to z).
pub fn classify(b: &BoxElectrode, s: &Panel, p: &Point3<f64>) -> Class {
    let tol = 1e-9 * (1.0 + b.half[0].max(b.half[1]));
    let ex = ((p.x - b.center.x).abs() - b.half[0]).abs() < tol;
    let ey = ((p.y - b.center.y).abs() - b.half[1]).abs() < tol;
    if ex && ey {
        Class::Corner
    } else if s.normal != 2 {
        Class::Rim
    } else if ex || ey {
        Class::FaceEdge
    } else {
        Class::FaceInterior
    }
}

/// Worst |φ − V| / `scale` by class over the points at `fractions` (per in-plane axis, each
/// in [−1, 1]; the centre, the collocation point, is skipped) of every fundamental panel whose
/// electrode `keep` accepts. By symmetry the rest of the mesh repeats these values.
pub fn boundary_error(
    r: &Reference,
    boxes: &[BoxElectrode],
    volts: &[f64],
    fractions: &[f64],
    scale: f64,
    keep: impl Fn(usize) -> bool,
) -> [f64; 4] {
    let mut worst = [0.0f64; 4];
    for s in r.panels.iter().filter(|s| keep(s.electrode)) {
        for &fu in fractions {
            for &fv in fractions {
                if fu == 0.0 && fv == 0.0 {
                    continue;
                }
                let p = s.at(fu, fv);
                let k = classify(&boxes[s.electrode], s, &p) as usize;
                let err = (r.potential(&p) - volts[s.electrode]).abs() / scale;
                worst[k] = worst[k].max(err);
            }
        }
    }
    worst
}

/// An isolated box at 1 V in free space, by its three mirror planes (the even class).
pub fn isolated(b: &BoxElectrode, g: &Grading) -> Result<Reference, FieldError> {
    let all = box_panels(b, g, 0);
    let mirrors: Vec<Mirror> = (0..3)
        .filter(|&k| b.half[k] > 0.0)
        .map(|k| Mirror {
            axis: k,
            at: b.center[k],
            odd: false,
        })
        .collect();
    Reference::solve(&all, &mirrors, &[1.0])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The graded cuts span [−h, h], increase, include 0 and shrink toward both ends.
    #[test]
    fn graded_axis_is_symmetric_and_graded() {
        let c = graded_axis(5.0, 8, 3.0);
        assert_eq!(c.len(), 17);
        assert!((c[0] + 5.0).abs() < 1e-12 && (c[16] - 5.0).abs() < 1e-12);
        assert_eq!(c[8], 0.0);
        assert!(c.windows(2).all(|w| w[1] > w[0]));
        assert!((c[1] - c[0]) < (c[8] - c[7]) / 50.0);
    }

    /// The symmetric solve equals the full solve (no mirrors) on the same small mesh, in
    /// charge and in potential off the box: the image sums are the whole matrix.
    #[test]
    fn mirrors_reproduce_the_full_solve() {
        let b = BoxElectrode {
            center: Point3::new(1.0, -2.0, 0.5),
            half: [1.0, 0.7, 0.1],
        };
        let g = Grading {
            cells: [3, 2, 1],
            power: 2.0,
        };
        let sym = isolated(&b, &g).unwrap();
        let full = Reference::solve(&box_panels(&b, &g, 0), &[], &[1.0]).unwrap();
        assert_eq!(sym.panels.len() * 8, full.panels.len());
        let (cs, cf) = (sym.total_charge(), full.total_charge());
        assert!((cs - cf).abs() < 1e-10 * cf, "{cs} {cf}");
        let x = Point3::new(2.3, 0.4, 1.7);
        assert!((sym.potential(&x) - full.potential(&x)).abs() < 1e-10);
        assert!((sym.field(&x) - full.field(&x)).norm() < 1e-10);
    }
}
