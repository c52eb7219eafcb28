//! Active deformation: adsorption on every surface element, and the rest lengths it sets.
//!
//! Each surface face (top, bottom and side quads of the lattice) carries its own α, driven by
//! the current density at its centre and its *current* outward normal, so a face that turns
//! away from the field stops adsorbing (the book's cos θ, SPEC 3.1). Surface springs take the
//! α of the faces they lie in — the mean over faces of one tag (top, bottom, side), summed over
//! tags, so an edge between the top and a side face carries both membranes' strain — and their
//! rest lengths follow SPEC [2.32], `l0 = l0_init (1 − p_l α)`.
//!
//! Calibration of p_l (SPEC 3.2): in a two-layer lattice the in-plane springs lie on the faces,
//! so a strain −p_l α on the top and +p_l α on the bottom bends the strip to κ = 2 p_l α / h
//! exactly — the multi-link model's 2 p_dv α / h with p_l = p_dv. With more layers the inner
//! ones resist; [`rest_strain_factor`] compensates from the same lumped second moments as the
//! stiffness calibration. `tests/lattice_validation.rs` checks a clamped strip in a uniform field
//! against the multi-link model.
//!
//! The field enters through [`SurfaceDrive`]; [`UniformDrive`] is the ideal uniform field of
//! `electrodes.kind = "uniform"`. When `src/field` lands, an adapter from its `FieldSolver`
//! (current density at world points per voltage pattern) implements this trait.

use nalgebra::{Point3, Vector3};

use super::elastic::{Spring, bending_scale, c11_shares};
use crate::design::{Design, Electrodes, Program, WaveShape, Waveform};
use crate::geometry::mesh::{FaceTag, Mesh};

/// Current density in the solution, mA/mm², at world point `p` and time `t` (s).
pub trait SurfaceDrive {
    fn current_density(&self, p: &Point3<f64>, t: f64) -> Vector3<f64>;
}

/// One held step of a program, in absolute time.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    pub start: f64,
    pub end: f64,
    /// Current density vector while the step's waveform factor is 1, mA/mm².
    pub current: Vector3<f64>,
    pub waveform: Option<Waveform>,
}

/// An ideal uniform field following the program (SPEC 2.1: i = σ E; galvanostat steps give i).
#[derive(Debug, Clone, PartialEq)]
pub struct UniformDrive {
    pub segments: Vec<Segment>,
}

impl UniformDrive {
    /// The drive of a design with `electrodes.kind = "uniform"`; `None` for other layouts.
    pub fn from_design(design: &Design) -> Option<UniformDrive> {
        let Electrodes::Uniform(u) = &design.electrodes else {
            return None;
        };
        let axis = Vector3::from(u.axis.unit());
        let sigma = design.solution.conductivity;
        let mut segments = Vec::new();
        let mut t = 0.0;
        for _ in 0..design.program.repeat.max(1) {
            for step in &design.program.step {
                // Positive values make the +axis plate the anode: current flows toward −axis.
                let i = match (step.current_density, step.voltage, u.gap) {
                    (Some(i), _, _) => i,
                    // S/m × V/mm = 1e3 A/m² ... in mA/mm²: σ[S/m] · V / gap[mm].
                    (None, Some(v), Some(gap)) if gap > 0.0 => sigma * v / gap,
                    _ => 0.0,
                };
                segments.push(Segment {
                    start: t,
                    end: t + step.duration,
                    current: -i * axis,
                    waveform: step.waveform.clone(),
                });
                t += step.duration;
            }
        }
        Some(UniformDrive { segments })
    }
}

impl SurfaceDrive for UniformDrive {
    fn current_density(&self, _p: &Point3<f64>, t: f64) -> Vector3<f64> {
        for s in &self.segments {
            if t >= s.start && t < s.end {
                let f = s
                    .waveform
                    .as_ref()
                    .map_or(1.0, |w| waveform_factor(w, t - s.start));
                return f * s.current;
            }
        }
        Vector3::zeros()
    }
}

/// Total duration of a program, s.
pub fn program_duration(program: &Program) -> f64 {
    program.repeat.max(1) as f64 * program.step.iter().map(|s| s.duration).sum::<f64>()
}

/// The factor a waveform multiplies a step's drive by at time `t` into the step.
pub fn waveform_factor(w: &Waveform, t: f64) -> f64 {
    let phase = (t * w.frequency).rem_euclid(1.0);
    match w.shape {
        WaveShape::Square => {
            if phase < w.duty {
                1.0
            } else {
                -1.0
            }
        }
        WaveShape::Sine => (2.0 * std::f64::consts::PI * phase).sin(),
        WaveShape::Saw => {
            if phase < w.duty {
                phase / w.duty
            } else {
                (1.0 - phase) / (1.0 - w.duty).max(1e-12)
            }
        }
    }
}

/// The adsorption law [2.7] over one step with the flux held: exact for the linear decay, so
/// stable at any dt. SWAP FOR `crate::chem` when branch `kinematic` lands (same law, shared
/// integrator and the explicit variant of `simulate.integrator`).
pub fn adsorption_step(alpha: f64, i_dot_n: f64, a: f64, d: f64, dt: f64) -> f64 {
    let source = -a * i_dot_n;
    if d > 0.0 {
        let decay = (-d * dt).exp();
        alpha * decay + source / d * (1.0 - decay)
    } else {
        alpha + source * dt
    }
}

/// The surface state: α per face and how springs read it.
#[derive(Debug, Clone)]
pub struct Surface {
    /// α of each surface face (in `Mesh::faces` order).
    pub alpha: Vec<f64>,
    /// For each spring: its surface faces, grouped by tag (top, bottom, side).
    spring_faces: Vec<[Vec<usize>; 3]>,
    /// p_l of [2.32] for this lattice.
    pub p_l: f64,
}

impl Surface {
    /// Surface state for `mesh` with p_dv = `curvature_normalisation`.
    pub fn new(mesh: &Mesh, springs: &[Spring], curvature_normalisation: f64) -> Surface {
        let index: std::collections::HashMap<(usize, usize), usize> = springs
            .iter()
            .enumerate()
            .map(|(i, s)| ((s.a, s.b), i))
            .collect();
        let mut spring_faces = vec![[Vec::new(), Vec::new(), Vec::new()]; springs.len()];
        for (f, face) in mesh.faces.iter().enumerate() {
            let q = face.nodes;
            let group = match face.tag {
                FaceTag::Top => 0,
                FaceTag::Bottom => 1,
                FaceTag::Side => 2,
            };
            let pairs = [
                (q[0], q[1]),
                (q[1], q[2]),
                (q[2], q[3]),
                (q[3], q[0]),
                (q[0], q[2]),
                (q[1], q[3]),
            ];
            for (a, b) in pairs {
                if let Some(&s) = index.get(&(a.min(b), a.max(b))) {
                    spring_faces[s][group].push(f);
                }
            }
        }
        Surface {
            alpha: vec![0.0; mesh.faces.len()],
            spring_faces,
            p_l: curvature_normalisation * rest_strain_factor(mesh),
        }
    }

    /// Advances every face's α by `dt` with the drive at time `t` on the body at `x`.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        mesh: &Mesh,
        x: &[Vector3<f64>],
        drive: &dyn SurfaceDrive,
        t: f64,
        dt: f64,
        adsorption: f64,
        dissociation: f64,
    ) {
        let pts: Vec<Point3<f64>> = x.iter().map(|v| Point3::from(*v)).collect();
        for (f, face) in mesh.faces.iter().enumerate() {
            let (n, area) = Mesh::face_normal(&pts, face);
            if area <= 0.0 {
                continue;
            }
            let centre = Point3::from(face.nodes.iter().map(|&k| x[k]).sum::<Vector3<f64>>() / 4.0);
            let i = drive.current_density(&centre, t);
            self.alpha[f] = adsorption_step(self.alpha[f], i.dot(&n), adsorption, dissociation, dt);
        }
    }

    /// Sets each surface spring's rest length from the α of its faces.
    pub fn apply(&self, springs: &mut [Spring]) {
        for (s, groups) in springs.iter_mut().zip(&self.spring_faces) {
            let alpha: f64 = groups
                .iter()
                .filter(|g| !g.is_empty())
                .map(|g| g.iter().map(|&f| self.alpha[f]).sum::<f64>() / g.len() as f64)
                .sum();
            s.rest = s.rest_init * (1.0 - self.p_l * alpha);
        }
    }

    /// Mean α of the faces around each node (0 for inner nodes), for snapshots.
    pub fn node_alpha(&self, mesh: &Mesh) -> Vec<f64> {
        let mut sum = vec![0.0; mesh.nodes.len()];
        let mut count = vec![0u32; mesh.nodes.len()];
        for (face, a) in mesh.faces.iter().zip(&self.alpha) {
            for &n in &face.nodes {
                sum[n] += a;
                count[n] += 1;
            }
        }
        sum.iter()
            .zip(&count)
            .map(|(s, &c)| if c > 0 { s / c as f64 } else { 0.0 })
            .collect()
    }
}

/// p_l / p_dv for this lattice: 1 for two layers; with n = layers − 1 cells through the
/// thickness only the outer layers' springs are strained, so the curvature per unit strain is
/// 6 A / (n h C) (A the outer in-plane springs' scaled C₁₁ share, C the target C₁₁) instead of
/// 2 / h, and p_l grows by n C / (3 A). Averaged over the cells.
pub fn rest_strain_factor(mesh: &Mesh) -> f64 {
    let n = (mesh.layers - 1) as f64;
    if mesh.layers == 2 || mesh.cells.is_empty() {
        return 1.0;
    }
    let target = 12.0 * super::elastic::BETA_EDGE;
    let sum: f64 = mesh
        .cells
        .iter()
        .map(|c| {
            let (in_plane, _) = c11_shares(&mesh.nodes, c);
            let a = in_plane * bending_scale(&mesh.nodes, c, mesh.layers);
            n * target / (3.0 * a)
        })
        .sum();
    sum / mesh.cells.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_update_matches_the_closed_form() {
        // dα/dt = s − d α from 0: α(t) = s/d (1 − e^{−dt}); stepping in pieces is exact.
        let (a, d, i_n) = (2.19e-2, 2.01e-3, -0.1);
        let mut alpha = 0.0;
        for _ in 0..60 {
            alpha = adsorption_step(alpha, i_n, a, d, 1.0);
        }
        let exact = a * 0.1 / d * (1.0 - (-d * 60.0f64).exp());
        assert!((alpha - exact).abs() < 1e-12 * exact.abs().max(1.0));
        assert!((adsorption_step(0.5, 0.0, a, 0.0, 3.0) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn waveforms() {
        let w = Waveform {
            shape: WaveShape::Square,
            frequency: 0.5,
            duty: 0.5,
        };
        assert_eq!(waveform_factor(&w, 0.1), 1.0);
        assert_eq!(waveform_factor(&w, 1.1), -1.0);
        let saw = Waveform {
            shape: WaveShape::Saw,
            frequency: 1.0,
            duty: 0.8,
        };
        assert!((waveform_factor(&saw, 0.4) - 0.5).abs() < 1e-12);
        assert!((waveform_factor(&saw, 0.9) - 0.5).abs() < 1e-12);
    }
}
