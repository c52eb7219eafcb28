//! The uniform field between wide parallel plates: a galvanostatic current density, or a voltage
//! over a gap times the conductivity (docs/physics.md §2.1). The potential is linear.

use nalgebra::{Point3, Vector3};

use super::{FieldError, FieldSolver, MILLIAMPS_PER_AMP, Sample, check_point};

/// i = const everywhere; φ falls linearly along i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UniformField {
    /// Current density, mA/mm².
    pub current_density: Vector3<f64>,
    /// Solution conductivity, S/mm (links φ to i).
    pub conductivity: f64,
    /// Where φ equals `reference_potential`.
    pub reference: Point3<f64>,
    /// V.
    pub reference_potential: f64,
}

impl UniformField {
    /// A galvanostat: the current density is prescribed, φ = 0 at `reference`.
    pub fn galvanostatic(
        current_density: Vector3<f64>,
        conductivity: f64,
        reference: Point3<f64>,
    ) -> Result<UniformField, FieldError> {
        if !current_density.iter().all(|c| c.is_finite()) {
            return Err(FieldError::BadUniform(
                "current density is not finite".into(),
            ));
        }
        if !(conductivity.is_finite() && conductivity > 0.0) {
            return Err(FieldError::BadConductivity(conductivity));
        }
        if !reference.coords.iter().all(|c| c.is_finite()) {
            return Err(FieldError::BadUniform("reference is not finite".into()));
        }
        Ok(UniformField {
            current_density,
            conductivity,
            reference,
            reference_potential: 0.0,
        })
    }

    /// Plates perpendicular to `axis`, the one at `center + gap/2·axis` at `v_plus`, the one at
    /// `center − gap/2·axis` at `v_minus`: E = (v_plus − v_minus)/gap along −axis.
    pub fn from_voltage(
        v_plus: f64,
        v_minus: f64,
        gap: f64,
        axis: Vector3<f64>,
        center: Point3<f64>,
        conductivity: f64,
    ) -> Result<UniformField, FieldError> {
        if !(gap.is_finite() && gap > 0.0) {
            return Err(FieldError::BadUniform(format!(
                "gap must be positive, got {gap} mm"
            )));
        }
        if !(v_plus.is_finite() && v_minus.is_finite()) {
            return Err(FieldError::BadUniform("voltages must be finite".into()));
        }
        let n = axis.norm();
        if !(n.is_finite() && n > 0.0) {
            return Err(FieldError::BadUniform("axis must be non-zero".into()));
        }
        let e = -axis / n * ((v_plus - v_minus) / gap);
        let mut f = UniformField::galvanostatic(
            e * (conductivity * MILLIAMPS_PER_AMP),
            conductivity,
            center,
        )?;
        f.reference_potential = 0.5 * (v_plus + v_minus);
        Ok(f)
    }

    /// E, V/mm.
    pub fn electric_field(&self) -> Vector3<f64> {
        self.current_density / (self.conductivity * MILLIAMPS_PER_AMP)
    }
}

impl FieldSolver for UniformField {
    fn try_sample(&self, p: &Point3<f64>) -> Result<Sample, FieldError> {
        check_point(p)?;
        Ok(Sample {
            phi: self.reference_potential - self.electric_field().dot(&(p - self.reference)),
            current_density: self.current_density,
        })
    }

    fn fallback(&self, _p: &Point3<f64>) -> Sample {
        Sample {
            phi: self.reference_potential,
            current_density: Vector3::zeros(),
        }
    }
}
