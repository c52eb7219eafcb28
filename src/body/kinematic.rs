//! The kinematic multi-link model (docs/physics.md §3.1, the book's [2.19]–[2.27]): a fixed-ended strip as
//! a chain of rigid links whose joint angles follow the adsorption on the links, with no forces,
//! gravity or contact — shape only, as the book uses it for clamped strips in electrode fields.
//!
//! Per time step, literally from docs/physics.md §3.1 with p_ele = a, p_ads = 1 − d·dt (or its exact
//! counterpart, see [`crate::chem`]) and p_dv = `material.curvature_normalisation` (= 1):
//!
//! ```text
//!   ads[j]      ← −a·dt·(ν[j] · i(r[j])) + (1 − d·dt)·ads[j]                       [2.23]
//!   dv[j−1, j]  = (ℓ / 1 mm) · 2·p_dv·(ads[j−1] + ads[j]) / (h[j−1] + h[j])        [2.26]
//!   θ[j]        = θ[j−1] + dv[j−1, j]                                              [2.25]
//!   r[j]        = r[j−1] + ℓ·(cos θ[j−1] e_t + sin θ[j−1] e_n)                     [2.27]
//! ```
//!
//! Choices where the book is silent (each checked against its figures, see docs/VALIDATION.md):
//! - *The fixed root link is the clamped part.* Link 0 sits inside the clamp: it never moves
//!   (θ[0] = 0) and, shielded from the solution, never adsorbs (ads[0] = 0). The free part is
//!   links 1..n; the joint at the clamp edge carries dv = 2·ads[1]/(h[0] + h[1]). With this the
//!   model gives the book's sensitivity (a 1.5e-2 → 2.5e-2 moves the 16 mm tip 4.66 mm in x and
//!   2.63 mm in y after 30 s at 0.1 mA/mm²; docs/physics.md §3.1: about 4.7 and 2.6); fixing the first
//!   *free* link instead gives 4.39 and 2.61.
//! - *ν[j]* is the unit normal of link j on the gel's top (+z) face, in the bending plane
//!   spanned by the strip's rest direction e_t and the top-face normal e_n: positive ads shrinks
//!   the top face and turns the strip toward e_n (positive angles).
//! - *i(r[j])* is evaluated at the link's midpoint (the book writes r[j], the link's start; in a
//!   uniform field the two agree).
//! - *The factor ℓ / 1 mm* makes the joint angle a curvature times the link length, so the
//!   bending converges as links get shorter; at the book's 1 mm links it is the literal [2.26].
//! - *h[j]* is the harmonic mean of the design's thickness over link j (curvature goes as 1/h,
//!   so the link's rotation averages 1/h); for a uniform strip it is the thickness.

use std::collections::BTreeMap;

use nalgebra::{Point3, Vector3};

use super::{BodyError, Closing, Excitation, Model, Snapshot};
use crate::chem::{AdsorptionLaw, AdsorptionStep, Integrator};
use crate::control::Drive;
use crate::design::{End, Fixture, LoadedDesign, Material};
use crate::geometry::{Frame, GelShape};

/// Time step used when the design gives none, s: the book's own (docs/physics.md §3.1).
pub const DEFAULT_DT: f64 = 1.0;

/// Observables the model computes, in the order they are recorded: the first six a step's
/// `until` may watch (the rest are the lattice's).
pub const OBSERVABLES: &[&str] = crate::design::validate::UNTIL_OBSERVABLES.split_at(6).0;

/// A fixed-ended strip at rest: where it is and how thick each link is.
#[derive(Debug, Clone, PartialEq)]
pub struct StripGeometry {
    /// The clamp edge (the root of the free part), world mm.
    pub root: [f64; 3],
    /// Unit vector along the strip at rest, root to tip (e_t), world.
    pub tangent: [f64; 3],
    /// Unit normal of the gel's top (+z) face at rest (e_n), world. Positive angles turn the
    /// strip toward it.
    pub normal: [f64; 3],
    /// Link length ℓ, mm.
    pub link_length: f64,
    /// Thickness h[j] of the free links 1..n, root first, mm.
    pub thickness: Vec<f64>,
    /// Thickness h[0] of the clamped root link at the clamp edge, mm.
    pub root_thickness: f64,
}

impl StripGeometry {
    /// A straight strip of `links` links along +x from the origin, top face toward +y, uniform
    /// thickness — the book's basic setup (docs/physics.md §6.1).
    pub fn straight(links: usize, link_length: f64, thickness: f64) -> StripGeometry {
        StripGeometry {
            root: [0.0; 3],
            tangent: [1.0, 0.0, 0.0],
            normal: [0.0, 1.0, 0.0],
            link_length,
            thickness: vec![thickness; links],
            root_thickness: thickness,
        }
    }

    /// The free length, mm.
    pub fn length(&self) -> f64 {
        self.link_length * self.thickness.len() as f64
    }
}

/// The material side of the model: the adsorption law, its integrator and p_dv.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicParams {
    pub law: AdsorptionLaw,
    pub integrator: Integrator,
    /// p_dv of [2.26] (`material.curvature_normalisation`), 1 for the identified parameters.
    pub curvature_normalisation: f64,
}

impl KinematicParams {
    pub fn from_material(m: &Material, integrator: Integrator) -> KinematicParams {
        KinematicParams {
            law: AdsorptionLaw::new(m.adsorption, m.dissociation)
                .saturating(m.saturation)
                .absorbing(m.absorption_capacity)
                .one_sided(m.desorption_ratio),
            integrator,
            // p_dv, scaled by E_ref / E under the stress term (`Material::active_gain`).
            curvature_normalisation: m.active_gain(),
        }
    }
}

/// The multi-link chain and its state. Build with [`KinematicModel::new`], advance with
/// [`KinematicModel::step_uniform`] or [`KinematicModel::step_field`].
#[derive(Debug, Clone)]
pub struct KinematicModel {
    geometry: StripGeometry,
    params: KinematicParams,
    /// ℓ·2·p_dv / (h[j−1] + h[j]) for the joint at the root of free link j (h[−1] = h_root).
    joint_gain: Vec<f64>,
    adsorption: Vec<f64>,
    /// Charge density passed through each free link's faces, mC/mm² (docs/physics.md §2.2,
    /// absorption); empty when the law does not absorb.
    charge: Vec<f64>,
    /// Under the one-sided law, each free link's two face occupancies (its top face, whose
    /// normal is the link's, and its bottom face); `adsorption` is their difference. Empty
    /// under the signed law.
    faces: Vec<[f64; 2]>,
    angle: Vec<f64>,
    sin: Vec<f64>,
    cos: Vec<f64>,
    /// Largest joint-angle change of any step so far, rad.
    max_turn_per_step: f64,
    step_cache: AdsorptionStep,
}

impl KinematicModel {
    /// A straight strip with zero adsorption. Fails on non-positive sizes or non-finite values.
    pub fn new(
        geometry: StripGeometry,
        params: KinematicParams,
    ) -> Result<KinematicModel, BodyError> {
        let bad = |m: String| Err(BodyError::Unsupported(m));
        let n = geometry.thickness.len();
        if n == 0 {
            return bad("the strip needs at least one free link".into());
        }
        if !(geometry.link_length.is_finite() && geometry.link_length > 0.0) {
            return bad(format!(
                "link length must be > 0 mm, got {}",
                geometry.link_length
            ));
        }
        for (j, h) in geometry
            .thickness
            .iter()
            .chain([&geometry.root_thickness])
            .enumerate()
        {
            if !(h.is_finite() && *h > 0.0) {
                return bad(format!("link {j}: thickness must be > 0 mm, got {h}"));
            }
        }
        let (a, d) = (params.law.adsorption, params.law.dissociation);
        if !(a.is_finite() && d.is_finite() && d >= 0.0) {
            return bad(format!(
                "material.adsorption = {a} and material.dissociation = {d} must be finite, d ≥ 0"
            ));
        }
        let p_dv = params.curvature_normalisation;
        if !(p_dv.is_finite() && p_dv > 0.0) {
            return bad(format!(
                "material.curvature_normalisation must be > 0, got {p_dv}"
            ));
        }
        // [2.26] at the book's 1 mm links, scaled by ℓ / 1 mm (see the module comment).
        let scale = geometry.link_length / 1.0;
        let mut joint_gain = Vec::with_capacity(n);
        let mut prev = geometry.root_thickness;
        for &h in &geometry.thickness {
            joint_gain.push(scale * 2.0 * p_dv / (prev + h));
            prev = h;
        }
        let step_cache = params.law.step(params.integrator, 1.0);
        Ok(KinematicModel {
            geometry,
            params,
            joint_gain,
            adsorption: vec![0.0; n],
            charge: if params.law.absorbs() {
                vec![0.0; n]
            } else {
                Vec::new()
            },
            faces: if params.law.is_one_sided() {
                vec![[0.0; 2]; n]
            } else {
                Vec::new()
            },
            angle: vec![0.0; n],
            sin: vec![0.0; n],
            cos: vec![1.0; n],
            max_turn_per_step: 0.0,
            step_cache,
        })
    }

    pub fn geometry(&self) -> &StripGeometry {
        &self.geometry
    }

    pub fn params(&self) -> &KinematicParams {
        &self.params
    }

    /// Number of free links n.
    pub fn links(&self) -> usize {
        self.adsorption.len()
    }

    /// ads[j] of the free links, root first.
    pub fn adsorption(&self) -> &[f64] {
        &self.adsorption
    }

    /// Charge density passed through each free link's faces so far, mC/mm², root first; empty
    /// when the law does not absorb (`material.absorption_capacity` absent).
    pub fn charge(&self) -> &[f64] {
        &self.charge
    }

    /// Tangent angle θ[j] of each free link in the bending plane, rad (0 = rest direction,
    /// positive toward the top-face normal).
    pub fn angles(&self) -> &[f64] {
        &self.angle
    }

    /// Sets the adsorption of every link (e.g. an initial condition) and updates the shape.
    pub fn set_adsorption(&mut self, ads: &[f64]) {
        let n = self.links().min(ads.len());
        self.adsorption[..n].copy_from_slice(&ads[..n]);
        // One-sided: a positive state is held by the top face, a negative one by the bottom.
        for (f, a) in self.faces.iter_mut().zip(&ads[..n]) {
            *f = [a.max(0.0), (-a).max(0.0)];
        }
        self.update_shape();
    }

    /// Largest change of any link's angle in one step so far, rad (a coarseness indicator).
    pub fn max_turn_per_step(&self) -> f64 {
        self.max_turn_per_step
    }

    fn law_step(&mut self, dt: f64) -> AdsorptionStep {
        if self.step_cache.dt != dt {
            self.step_cache = self.params.law.step(self.params.integrator, dt);
        }
        self.step_cache
    }

    /// One step of `dt` s in a uniform current density `current` (world vector, mA/mm²).
    pub fn step_uniform(&mut self, current: [f64; 3], dt: f64) {
        let g = &self.geometry;
        let i_t = dot(current, g.tangent);
        let i_n = dot(current, g.normal);
        let s = self.law_step(dt);
        // ν[j] = −sin θ e_t + cos θ e_n, so ν·i = −sin θ i_t + cos θ i_n.
        self.adsorb(&s, |_, sin, cos| -sin * i_t + cos * i_n);
        self.update_shape();
    }

    /// Advances every free link's adsorption over one step `s`, `flux(j, sin θ_j, cos θ_j)`
    /// being ν·i at link j (mA/mm²).
    fn adsorb(&mut self, s: &AdsorptionStep, flux: impl Fn(usize, f64, f64) -> f64) {
        let n = self.adsorption.len();
        if !self.faces.is_empty() {
            // The charge is the same through both faces; without absorption it is not kept.
            for j in 0..n {
                let f = flux(j, self.sin[j], self.cos[j]);
                let q = self.charge.get(j).copied().unwrap_or(0.0);
                let (faces, q) = s.apply_faces(self.faces[j], q, f);
                self.faces[j] = faces;
                self.adsorption[j] = faces[0] - faces[1];
                if let Some(c) = self.charge.get_mut(j) {
                    *c = q;
                }
            }
        } else if s.absorbs() {
            for j in 0..n {
                let f = flux(j, self.sin[j], self.cos[j]);
                (self.adsorption[j], self.charge[j]) =
                    s.apply_absorbing(self.adsorption[j], self.charge[j], f);
            }
        } else {
            for j in 0..n {
                let f = flux(j, self.sin[j], self.cos[j]);
                self.adsorption[j] = s.apply(self.adsorption[j], f);
            }
        }
    }

    /// One step of `dt` s in a general field: `normal_current` receives the link midpoints and
    /// link normals ν (world) and writes ν·i at each midpoint (mA/mm²) into its third argument.
    pub fn step_field(&mut self, dt: f64, normal_current: &mut NormalCurrent<'_>) {
        let n = self.links();
        let pts = self.points();
        let mid: Vec<[f64; 3]> = (0..n)
            .map(|j| std::array::from_fn(|k| 0.5 * (pts[j][k] + pts[j + 1][k])))
            .collect();
        let nu: Vec<[f64; 3]> = (0..n).map(|j| self.link_normal(j)).collect();
        let mut flux = vec![0.0; n];
        normal_current(&mid, &nu, &mut flux);
        let s = self.law_step(dt);
        self.adsorb(&s, |j, _, _| flux[j]);
        self.update_shape();
    }

    /// [2.25]–[2.26]: joint angles from the adsorption, accumulated from the fixed root.
    fn update_shape(&mut self) {
        let mut theta = 0.0;
        let mut prev = 0.0; // ads of the clamped root link
        let mut turn: f64 = 0.0;
        for j in 0..self.adsorption.len() {
            let a = self.adsorption[j];
            theta += self.joint_gain[j] * (prev + a);
            prev = a;
            turn = turn.max((theta - self.angle[j]).abs());
            self.angle[j] = theta;
            let (s, c) = theta.sin_cos();
            self.sin[j] = s;
            self.cos[j] = c;
        }
        self.max_turn_per_step = self.max_turn_per_step.max(turn);
    }

    /// Unit normal ν[j] of link j (world).
    pub fn link_normal(&self, j: usize) -> [f64; 3] {
        let g = &self.geometry;
        std::array::from_fn(|k| -self.sin[j] * g.tangent[k] + self.cos[j] * g.normal[k])
    }

    /// The centre line: n + 1 world points from the clamp edge to the tip, mm.
    pub fn points(&self) -> Vec<[f64; 3]> {
        let g = &self.geometry;
        let mut p = g.root;
        let mut out = Vec::with_capacity(self.links() + 1);
        out.push(p);
        for j in 0..self.links() {
            for (k, pk) in p.iter_mut().enumerate() {
                *pk += g.link_length * (self.cos[j] * g.tangent[k] + self.sin[j] * g.normal[k]);
            }
            out.push(p);
        }
        out
    }

    /// The free end, world mm.
    pub fn tip(&self) -> [f64; 3] {
        let g = &self.geometry;
        let (mut u, mut v) = (0.0, 0.0);
        for j in 0..self.links() {
            u += self.cos[j];
            v += self.sin[j];
        }
        std::array::from_fn(|k| g.root[k] + g.link_length * (u * g.tangent[k] + v * g.normal[k]))
    }

    /// Tangent angle at the free end, rad.
    pub fn tip_angle(&self) -> f64 {
        self.angle[self.links() - 1]
    }

    /// World z of the centre line's midpoint (half the free length from the clamp), mm.
    pub fn center_height(&self) -> f64 {
        let g = &self.geometry;
        let n = self.links();
        let half = 0.5 * n as f64;
        let j = (half.floor() as usize).min(n - 1);
        let f = half - j as f64;
        // Height of the point at the start of link j, plus the fraction f of link j.
        let rise =
            |k: usize| g.link_length * (self.cos[k] * g.tangent[2] + self.sin[k] * g.normal[2]);
        let start: f64 = (0..j).map(rise).sum();
        g.root[2] + start + f * rise(j)
    }

    /// Distance from the clamp edge to the tip, mm.
    pub fn end_to_end(&self) -> f64 {
        let t = self.tip();
        let r = self.geometry.root;
        ((t[0] - r[0]).powi(2) + (t[1] - r[1]).powi(2) + (t[2] - r[2]).powi(2)).sqrt()
    }

    /// Curvature each link's adsorption imposes, 2·p_dv·ads[j]/h[j], 1/mm (positive: bending
    /// toward the top face). The joint angle is ℓ times the mean of two neighbours' values.
    pub fn curvature(&self) -> Vec<f64> {
        let p = 2.0 * self.params.curvature_normalisation;
        self.adsorption
            .iter()
            .zip(&self.geometry.thickness)
            .map(|(a, h)| p * a / h)
            .collect()
    }

    /// An observable by name (see [`OBSERVABLES`]); `None` for names the model lacks.
    pub fn observable(&self, name: &str) -> Option<f64> {
        Some(match name {
            "tip_x" => self.tip()[0],
            "tip_y" => self.tip()[1],
            "tip_z" => self.tip()[2],
            "tip_angle" => self.tip_angle(),
            "center_height" => self.center_height(),
            "end_to_end" => self.end_to_end(),
            _ => return None,
        })
    }

    /// All of [`OBSERVABLES`], in order.
    pub fn observables(&self) -> [f64; 6] {
        let tip = self.tip();
        let r = self.geometry.root;
        let e2e =
            ((tip[0] - r[0]).powi(2) + (tip[1] - r[1]).powi(2) + (tip[2] - r[2]).powi(2)).sqrt();
        [
            tip[0],
            tip[1],
            tip[2],
            self.tip_angle(),
            self.center_height(),
            e2e,
        ]
    }

    /// Whether every state value is finite.
    pub fn is_finite(&self) -> bool {
        self.adsorption
            .iter()
            .chain(&self.angle)
            .all(|v| v.is_finite())
    }

    /// The shape now, for the result file.
    pub fn snapshot(&self, time: f64) -> Snapshot {
        let mut values = BTreeMap::new();
        values.insert("adsorption".to_string(), self.adsorption.clone());
        values.insert("curvature".to_string(), self.curvature());
        values.insert("tangent_angle".to_string(), self.angle.clone());
        if !self.charge.is_empty() {
            values.insert("charge".to_string(), self.charge.clone());
        }
        Snapshot {
            time,
            points: self.points(),
            values,
        }
    }
}

/// A field evaluated along the strip: given link midpoints and link normals ν (world), writes
/// ν·i (mA/mm²) at each midpoint into the third argument.
pub type NormalCurrent<'a> = dyn FnMut(&[[f64; 3]], &[[f64; 3]], &mut [f64]) + 'a;

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// A design made ready for the kinematic model: the strip and its settings.
#[derive(Debug, Clone)]
pub struct KinematicScene {
    pub geometry: StripGeometry,
    pub params: KinematicParams,
    /// Time step, s.
    pub dt: f64,
    /// Why the geometry differs from the settings, for the result's warnings.
    pub notes: Vec<String>,
}

/// Why the explicit adsorption map cannot run at `dt` (it diverges from 2/d on), if it cannot.
fn explicit_unstable(law: AdsorptionLaw, dt: f64) -> Option<String> {
    let limit = law.explicit_stability_limit();
    (dt >= limit).then(|| {
        format!(
            "the explicit adsorption map is unstable at simulate.dt = {} s with \
             material.dissociation = {} /s (its decay factor 1 − d·dt = {:.3}); reduce \
             simulate.dt below {:.4} s (2/d) or set simulate.integrator = \"exact\"",
            crate::num::num(dt),
            crate::num::num(law.dissociation),
            1.0 - law.dissociation * dt,
            limit
        )
    })
}

/// [`explicit_unstable`] for a design's material, step and integrator (design validation).
pub fn unstable_step(material: &Material, dt: f64, integrator: Integrator) -> Option<String> {
    let law = KinematicParams::from_material(material, integrator).law;
    (integrator == Integrator::Explicit)
        .then(|| explicit_unstable(law, dt))
        .flatten()
}

impl KinematicScene {
    /// Reads the strip out of a design. Fails with [`BodyError::Unsupported`] for scenes the
    /// model cannot run (free gels).
    pub fn from_design(loaded: &LoadedDesign) -> Result<KinematicScene, BodyError> {
        let design = &loaded.design;
        let Fixture::Clamp(clamp) = &design.gel.fixture else {
            return Err(BodyError::Unsupported(
                "the kinematic model needs a clamped gel (gel.fixture = { kind = \"clamp\", ... }); \
                 a free gel needs simulate.model = \"lattice\""
                    .into(),
            ));
        };
        let shape = GelShape::from_gel(&design.gel)?;
        let frame = Frame::of(&design.gel.placement, &shape)?;
        let (lo, hi) = shape.bounds();
        let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
        // Clamp edge and free direction in the gel frame.
        let (edge, dir) = match clamp.end {
            End::MinusX => ([lo[0] + clamp.length, centre[1]], [1.0, 0.0]),
            End::PlusX => ([hi[0] - clamp.length, centre[1]], [-1.0, 0.0]),
            End::MinusY => ([centre[0], lo[1] + clamp.length], [0.0, 1.0]),
            End::PlusY => ([centre[0], hi[1] - clamp.length], [0.0, -1.0]),
        };
        let free = shape.length_from(clamp.end) - clamp.length;
        let wanted = design.simulate.link_length;
        if !(free > 0.0 && wanted > 0.0 && wanted.is_finite()) {
            return Err(BodyError::Unsupported(format!(
                "the free length ({free:.3} mm) and simulate.link_length ({wanted} mm) must be > 0"
            )));
        }
        let links = ((free / wanted - 1e-9).ceil() as usize).max(1);
        let link_length = free / links as f64;
        let mut notes = Vec::new();
        if (link_length - wanted).abs() > 1e-9 * wanted {
            notes.push(format!(
                "the free length {free:.3} mm is not a multiple of simulate.link_length = {wanted} mm: \
                 using {links} links of {link_length:.4} mm"
            ));
        }
        let at = |s: f64| [edge[0] + dir[0] * s, edge[1] + dir[1] * s];
        // Harmonic mean of the thickness over [s0, s1] along the strip (8 midpoint samples).
        let link_thickness = |s0: f64, s1: f64| {
            const K: usize = 8;
            let inv: f64 = (0..K)
                .map(|k| {
                    let p = at(s0 + (s1 - s0) * (k as f64 + 0.5) / K as f64);
                    1.0 / shape.thickness(p[0], p[1])
                })
                .sum::<f64>()
                / K as f64;
            1.0 / inv
        };
        let thickness: Vec<f64> = (0..links)
            .map(|j| link_thickness(j as f64 * link_length, (j + 1) as f64 * link_length))
            .collect();
        let root_thickness = link_thickness(-link_length.min(clamp.length), 0.0);
        let to_world = |p: [f64; 2]| frame.to_world(Point3::new(p[0], p[1], 0.0));
        let root = to_world(edge);
        let tangent = frame
            .dir_to_world(Vector3::new(dir[0], dir[1], 0.0))
            .normalize();
        let normal = frame.dir_to_world(Vector3::new(0.0, 0.0, 1.0)).normalize();
        let geometry = StripGeometry {
            root: [root.x, root.y, root.z],
            tangent: [tangent.x, tangent.y, tangent.z],
            normal: [normal.x, normal.y, normal.z],
            link_length,
            thickness,
            root_thickness,
        };
        let dt = design.simulate.dt.unwrap_or(DEFAULT_DT);
        Ok(KinematicScene {
            geometry,
            params: KinematicParams::from_material(&loaded.material, design.simulate.integrator),
            dt,
            notes,
        })
    }

    /// Checks that the settings can run: the explicit map needs d·dt < 2.
    fn check_settings(&self) -> Result<Vec<String>, BodyError> {
        let mut warnings = Vec::new();
        let law = self.params.law;
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(BodyError::Unsupported(format!(
                "simulate.dt must be > 0 s, got {}",
                self.dt
            )));
        }
        if self.params.integrator == Integrator::Explicit {
            if let Some(message) = explicit_unstable(law, self.dt) {
                return Err(BodyError::Numerical(message));
            }
            if law.dissociation * self.dt > 1.0 {
                warnings.push(format!(
                    "explicit adsorption map with d·dt = {:.3} > 1: adsorption flips sign every \
                     step as it decays; reduce simulate.dt below {:.4} s or use integrator = \"exact\"",
                    law.dissociation * self.dt,
                    1.0 / law.dissociation
                ));
            }
        }
        Ok(warnings)
    }

    /// The chain at rest, ready to run with this scene's settings.
    pub fn model(&self) -> Result<Kinematic, BodyError> {
        let mut warnings = self.notes.clone();
        warnings.extend(self.check_settings()?);
        Ok(Kinematic {
            chain: KinematicModel::new(self.geometry.clone(), self.params)?,
            dt: self.dt,
            warnings,
            max_abs_angle: 0.0,
        })
    }
}

/// The kinematic model as `sim`'s time loop runs it: the chain, and what the run has seen.
#[derive(Debug, Clone)]
pub struct Kinematic {
    pub chain: KinematicModel,
    dt: f64,
    warnings: Vec<String>,
    /// Largest |θ| of any link so far, rad.
    max_abs_angle: f64,
}

impl Kinematic {
    /// The design's strip at rest (see [`KinematicScene::from_design`]).
    pub fn new(loaded: &LoadedDesign) -> Result<Kinematic, BodyError> {
        KinematicScene::from_design(loaded)?.model()
    }

    fn non_finite_advice(&self) -> String {
        let law = self.chain.params.law;
        match self.chain.params.integrator {
            Integrator::Explicit => format!(
                "the adsorption became non-finite; reduce simulate.dt (now {} s) below {:.4} s \
                 or set simulate.integrator = \"exact\"",
                self.dt,
                law.explicit_stability_limit().min(self.dt / 2.0)
            ),
            Integrator::Exact => format!(
                "the adsorption became non-finite with a = {}, d = {}; reduce simulate.dt \
                 (now {} s) or material.adsorption",
                law.adsorption, law.dissociation, self.dt
            ),
        }
    }
}

impl Model for Kinematic {
    fn name(&self) -> &'static str {
        "kinematic"
    }

    fn step(&mut self, _t: f64, h: f64, excitation: &Excitation<'_>) -> Result<(), BodyError> {
        match excitation {
            Excitation::Uniform(i) => self.chain.step_uniform([i.x, i.y, i.z], h),
            Excitation::Field { solver, .. } => {
                let mut failure = None;
                self.chain.step_field(h, &mut |mid, nu, out| {
                    for ((m, n), o) in mid.iter().zip(nu).zip(out.iter_mut()) {
                        match solver.try_current_density(&Point3::from(*m)) {
                            Ok(i) => *o = dot(*n, [i.x, i.y, i.z]),
                            Err(e) => {
                                failure.get_or_insert(e);
                            }
                        }
                    }
                });
                if let Some(e) = failure {
                    return Err(BodyError::ReachedElectrode(e));
                }
            }
        }
        if !self.chain.is_finite() {
            return Err(BodyError::Numerical(self.non_finite_advice()));
        }
        self.max_abs_angle = self
            .chain
            .angles()
            .iter()
            .fold(self.max_abs_angle, |m, a| m.max(a.abs()));
        Ok(())
    }

    fn observables(&self, drive: &Drive) -> Vec<(&'static str, f64)> {
        let o = self.chain.observables();
        let i = match drive {
            Drive::CurrentDensity(i) => *i,
            _ => 0.0,
        };
        let mut named = Vec::with_capacity(OBSERVABLES.len() + 1);
        named.extend(OBSERVABLES.iter().copied().zip(o));
        named.push(("current_density", i));
        named
    }

    fn snapshot(&self, time: f64) -> Snapshot {
        self.chain.snapshot(time)
    }

    fn advice(&self, _observable: &str, _value: f64) -> String {
        self.non_finite_advice()
    }

    fn fork(&self) -> Option<Box<dyn Model>> {
        Some(Box::new(self.clone()))
    }

    fn finish(&mut self) -> Closing {
        let mut warnings = std::mem::take(&mut self.warnings);
        let turn = self.chain.max_turn_per_step();
        if turn > 0.5 {
            warnings.push(format!(
                "a link turned by up to {turn:.2} rad in one step: the time step is coarse for \
                 this field and material (docs/physics.md §7: erratic responses from a·|i|·dt ~ 0.1); \
                 reduce simulate.dt"
            ));
        }
        if self.max_abs_angle > 2.0 * std::f64::consts::PI {
            warnings.push(format!(
                "the strip coiled beyond a full turn (|θ| up to {:.1} rad); the kinematic model \
                 has no self-contact, so such shapes pass through themselves",
                self.max_abs_angle
            ));
        }
        Closing {
            warnings,
            totals: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(a: f64, d: f64) -> KinematicParams {
        KinematicParams {
            law: AdsorptionLaw::new(a, d),
            integrator: Integrator::Explicit,
            curvature_normalisation: 1.0,
        }
    }

    #[test]
    fn first_step_matches_the_book_map_by_hand() {
        // By hand from [2.23]–[2.27]: straight strip, i = −0.1 ŷ mA/mm², a = 0.02, dt = 1:
        // ads = 0.002 on every link; clamp joint 2·0.002/2 = 0.002 rad, others 0.004 rad.
        let mut m =
            KinematicModel::new(StripGeometry::straight(3, 1.0, 1.0), params(0.02, 0.0)).unwrap();
        m.step_uniform([0.0, -0.1, 0.0], 1.0);
        for a in m.adsorption() {
            assert!((a - 0.002).abs() < 1e-15);
        }
        let th = m.angles();
        assert!((th[0] - 0.002).abs() < 1e-15);
        assert!((th[1] - 0.006).abs() < 1e-15);
        assert!((th[2] - 0.010).abs() < 1e-15);
        let tip = m.tip();
        let x: f64 = th.iter().map(|t| t.cos()).sum();
        let y: f64 = th.iter().map(|t| t.sin()).sum();
        assert!((tip[0] - x).abs() < 1e-14 && (tip[1] - y).abs() < 1e-14);
        // Bent toward +y, the anode side for a current flowing toward −y.
        assert!(tip[1] > 0.0);
    }

    #[test]
    fn points_end_at_the_tip() {
        let mut m =
            KinematicModel::new(StripGeometry::straight(5, 1.0, 1.0), params(0.05, 0.0)).unwrap();
        for _ in 0..20 {
            m.step_uniform([0.0, -0.1, 0.0], 1.0);
        }
        let pts = m.points();
        let tip = m.tip();
        for k in 0..3 {
            assert!((pts[5][k] - tip[k]).abs() < 1e-12);
        }
    }
}
