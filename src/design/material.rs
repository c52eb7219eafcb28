//! Gel materials: the book's presets and the resolution of a design's overrides against them.
//!
//! PAMPS values are docs/physics.md §2.4 (table 3.1 averages) and 3.4 (E). Poisson's ratio is an
//! option: the lattice's springs have ν = 1/4 of their own, and a volume term on each cell raises
//! it (docs/physics.md §3.2). The copolymer
//! (AMPS:SA:AA = 20:5:75) is only described as stronger and less swollen; its values here are
//! assumptions, flagged as such in `docs/design-format.md`.

use serde::{Deserialize, Serialize};

/// The lattice's own Poisson ratio: the Cauchy value of a cubic lattice of central springs.
pub const LATTICE_POISSON: f64 = 0.25;
/// Largest Poisson ratio the lattice's volume term accepts: its bulk stiffness κ = λ − μ grows
/// as 1/(1 − 2ν), 33 E at 0.495; 1/2 itself would need a constraint, not an energy.
pub const MAX_POISSON: f64 = 0.495;

/// A named starting point for a material.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    #[default]
    Pamps,
    PampsCopolymer,
}

/// How adsorption drives the body (docs/physics.md §2.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ActiveTerm {
    /// A surface stress b·α, as [2.9] has it: the curvature it makes scales as 1/(E h), so a
    /// stiffer gel bends less. The identified parameters hold at `reference_modulus`.
    #[default]
    Stress,
    /// A surface strain p_dv·α whatever E (the multi-link model's own form, [2.26]).
    Strain,
}

/// Swelling of the gel from mold to solution: one factor, or one per gel axis [x, y, z].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Swelling {
    Isotropic(f64),
    PerAxis([f64; 3]),
}

impl Swelling {
    pub fn factors(self) -> [f64; 3] {
        match self {
            Swelling::Isotropic(s) => [s; 3],
            Swelling::PerAxis(v) => v,
        }
    }
}

impl<'de> Deserialize<'de> for Swelling {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let v = toml::Value::deserialize(d)?;
        let err = || D::Error::custom("invalid swelling, expected a number or [x, y, z]");
        match v {
            toml::Value::Float(f) => Ok(Swelling::Isotropic(f)),
            toml::Value::Integer(i) => Ok(Swelling::Isotropic(i as f64)),
            toml::Value::Array(_) => <[f64; 3]>::deserialize(v)
                .map(Swelling::PerAxis)
                .map_err(|_| err()),
            _ => Err(err()),
        }
    }
}

/// The `[material]` table as written: a preset and optional overrides of any of its values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    #[serde(default)]
    pub preset: Preset,
    /// Young's modulus E, Pa.
    pub youngs_modulus: Option<f64>,
    /// Density of the swollen gel, mg/mm³.
    pub density: Option<f64>,
    /// Adsorption coefficient a of [2.7], per s per mA/mm².
    pub adsorption: Option<f64>,
    /// Dissociation rate d of [2.7], 1/s.
    pub dissociation: Option<f64>,
    /// Curvature normalisation b (p_dv of [2.26]): curvature per unit adsorption × thickness.
    pub curvature_normalisation: Option<f64>,
    /// Swelling factor from mold to solution.
    pub swelling: Option<Swelling>,
    /// α_max of the saturating adsorption law (docs/physics.md §2.2); absent: the book's
    /// linear law [2.7].
    pub saturation: Option<f64>,
    /// q_cap of the absorption slow-down, mC/mm² (docs/physics.md §2.2): a falls linearly with
    /// the charge passed through a surface element and vanishes at q_cap; absent: no
    /// absorption.
    pub absorption_capacity: Option<f64>,
    /// r of the one-sided occupancy law (docs/physics.md §2.2): α ≥ 0 on every face, the
    /// current leaving a face desorbs r times as fast as the entering current adsorbs; absent:
    /// the book's signed law.
    pub desorption_ratio: Option<f64>,
    /// The active term: a surface stress (default) or a strain.
    pub active: Option<ActiveTerm>,
    /// E at which a and p_dv were identified, Pa (the stress term scales them by it over E).
    pub reference_modulus: Option<f64>,
    /// Poisson's ratio honoured by a per-cell volume term in the lattice (docs/physics.md
    /// §3.2); absent: the springs' own 1/4.
    pub poisson_ratio: Option<f64>,
}

/// A fully resolved material, every value known.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Material {
    pub preset: Preset,
    pub youngs_modulus: f64,
    pub density: f64,
    pub adsorption: f64,
    pub dissociation: f64,
    pub curvature_normalisation: f64,
    pub swelling: [f64; 3],
    /// α_max of the saturating adsorption law; None: linear.
    pub saturation: Option<f64>,
    /// q_cap of the absorption slow-down, mC/mm²; None: no absorption.
    pub absorption_capacity: Option<f64>,
    /// r of the one-sided occupancy law; None: signed.
    pub desorption_ratio: Option<f64>,
    pub active: ActiveTerm,
    pub reference_modulus: f64,
    /// ν of the lattice's volume term; None: the springs' own 1/4, no volume term.
    pub poisson_ratio: Option<f64>,
}

impl Material {
    /// The curvature per unit α·(1/h) the body takes: p_dv, times reference_modulus / E for
    /// the stress term ([2.9]: 1/R = 3 b α / (E h), with b normalised at the reference E so
    /// that the identified a keeps its meaning there).
    pub fn active_gain(&self) -> f64 {
        match self.active {
            ActiveTerm::Stress => {
                self.curvature_normalisation * self.reference_modulus / self.youngs_modulus
            }
            ActiveTerm::Strain => self.curvature_normalisation,
        }
    }
}

impl Preset {
    pub fn material(self) -> Material {
        match self {
            Preset::Pamps => Material {
                preset: self,
                youngs_modulus: 3.5e4,
                // The book's 2.2 fits its cantilever table but would leave 55 % of the weight
                // in solution; the gel is ~98.7 % water. 1.1 is a placeholder to calibrate on
                // the turning-over scenes (docs/physics.md §3.4).
                density: 1.1,
                adsorption: 2.19e-2,
                dissociation: 2.01e-3,
                curvature_normalisation: 1.0,
                swelling: [1.4; 3],
                saturation: None,
                absorption_capacity: None,
                desorption_ratio: None,
                active: ActiveTerm::Stress,
                // Table 3.1's strips are PAMPS at E = 3.5e4 Pa (docs/physics.md §2.4, §3.4).
                reference_modulus: 3.5e4,
                poisson_ratio: None,
            },
            Preset::PampsCopolymer => Material {
                preset: self,
                // Assumed: "stronger" with a swelling degree of 20 instead of 79 (docs/physics.md §3.4).
                youngs_modulus: 1.0e5,
                density: 1.1,
                adsorption: 2.19e-2,
                dissociation: 2.01e-3,
                curvature_normalisation: 1.0,
                swelling: [1.4; 3],
                saturation: None,
                absorption_capacity: None,
                desorption_ratio: None,
                active: ActiveTerm::Stress,
                // Table 3.1's strips are PAMPS at E = 3.5e4 Pa (docs/physics.md §2.4, §3.4).
                reference_modulus: 3.5e4,
                poisson_ratio: None,
            },
        }
    }
}

impl MaterialSpec {
    pub fn resolve(&self) -> Material {
        let base = self.preset.material();
        Material {
            preset: self.preset,
            youngs_modulus: self.youngs_modulus.unwrap_or(base.youngs_modulus),
            density: self.density.unwrap_or(base.density),
            adsorption: self.adsorption.unwrap_or(base.adsorption),
            dissociation: self.dissociation.unwrap_or(base.dissociation),
            curvature_normalisation: self
                .curvature_normalisation
                .unwrap_or(base.curvature_normalisation),
            swelling: self
                .swelling
                .map(Swelling::factors)
                .unwrap_or(base.swelling),
            saturation: self.saturation.or(base.saturation),
            absorption_capacity: self.absorption_capacity.or(base.absorption_capacity),
            desorption_ratio: self.desorption_ratio.or(base.desorption_ratio),
            active: self.active.unwrap_or(base.active),
            reference_modulus: self.reference_modulus.unwrap_or(base.reference_modulus),
            poisson_ratio: self.poisson_ratio.or(base.poisson_ratio),
        }
    }
}
