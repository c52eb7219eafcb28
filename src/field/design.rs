//! From a design file to the field solver: the `[electrodes]` section becomes a [`Layout`], a
//! program step a voltage pattern, `[field]` the solver choice, discretisation and image planes.
//! [`FieldCache`] shares one factorisation among the runs of a study.

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use nalgebra::{Point3, Vector3};

use super::csm2d::Csm2d;
use super::csm3d::Csm3d;
use super::images::ImagePlanes;
use super::layout::{Cylinder, Discretisation, Electrode, Layout, Plate, PlateBasis, Potential};
use super::macro_basis::Macro3d;
use super::uniform::UniformField;
use super::{FieldError, FieldSolver};
use crate::design::{Design, Electrodes, FieldBasis, FieldSolverChoice, WorldAxis};

fn unit(a: WorldAxis) -> Vector3<f64> {
    Vector3::from(a.unit())
}

fn design_err(msg: String) -> FieldError {
    FieldError::Design(msg)
}

/// The design's physical electrodes as a field layout (`None` for an ideal uniform field).
/// Labels are the book's: "1".."n", or "E11".."Erc" for matrices.
pub fn layout_from_design(design: &Design) -> Result<Option<Layout>, FieldError> {
    if let Electrodes::Uniform(_) = design.electrodes {
        return Ok(None);
    }
    let mut electrodes = Vec::new();
    for b in design.electrodes.plates() {
        if let Some(radius) = b.cylinder_radius {
            // The box is the cylinder's bounding box: its centre is mid-height.
            let [x, y, z] = b.center;
            electrodes.push(Electrode::cylinder(
                b.label.clone(),
                Cylinder {
                    base: Point3::new(x, y, z - b.half[2]),
                    radius,
                    height: 2.0 * b.half[2],
                },
            ));
            continue;
        }
        // The box's two largest half extents are the plate; its normal axis the thickness.
        let n = match b.normal {
            WorldAxis::X => 0,
            WorldAxis::Y => 1,
            WorldAxis::Z => 2,
        };
        let mut half_u = Vector3::zeros();
        let mut half_v = Vector3::zeros();
        let others: Vec<usize> = (0..3).filter(|&k| k != n).collect();
        half_u[others[0]] = b.half[others[0]];
        half_v[others[1]] = b.half[others[1]];
        electrodes.push(Electrode::plate(
            b.label.clone(),
            Plate {
                center: Point3::from(b.center),
                half_u,
                half_v,
                thickness: 2.0 * b.half[n],
            },
        ));
    }
    let mut layout = Layout::new(electrodes);
    // Design files state S/m; the solver works in S/mm.
    layout.conductivity = design.solution.conductivity / 1000.0;
    layout.validate()?;
    Ok(Some(layout))
}

/// The voltage pattern of program step `index` (0-based), one entry per layout electrode.
pub fn pattern_from_step(design: &Design, index: usize) -> Result<Vec<Potential>, FieldError> {
    let step = step(design, index)?;
    let at = format!("program.step[{}]", index + 1);
    let volts = step
        .potentials(&design.electrodes, design.gel_plan_center())
        .map_err(|m| design_err(format!("{at}: {m}")))?;
    volts
        .into_iter()
        .map(|v| match v {
            None => Ok(Potential::Floating),
            Some(v) if v.is_finite() => Ok(Potential::Fixed(v)),
            Some(v) => Err(design_err(format!(
                "{at}: voltage must be finite, got {}",
                crate::num::num(v)
            ))),
        })
        .collect()
}

fn step(design: &Design, index: usize) -> Result<&crate::design::Step, FieldError> {
    design.program.step.get(index).ok_or_else(|| {
        design_err(format!(
            "step {} does not exist: the program has {} step(s), counted from 1",
            index + 1,
            design.program.step.len()
        ))
    })
}

/// `[field]` discretisation over the solver defaults: `spacing` and `setback` for the 2-D
/// contour, `patch_size`, `edge_levels` and `rim_layers` for the 3-D patches,
/// `cylinder_points`, `cylinder_setback` and `cylinder_levels` for cylinder electrodes, and
/// `basis` for the plates in 3-D. Without `basis`, a layout of plates takes the macro basis
/// unless the design sets a patch option; a cylinder electrode takes the edge-wrap patches
/// (the macro basis has none). The macro basis meets the boundary condition to 1 % of |V|
/// everywhere on the plates where the patches leave 2–20 % (VALIDATION.md, "3-D macro basis":
/// the 4 × 4 matrix, the sea butterfly's facing pair, the 16-strip array in 3-D).
pub fn discretisation_from_design(design: &Design) -> Discretisation {
    let f = &design.field;
    let mut d = Discretisation::default();
    if let Some(s) = f.spacing {
        d.spacing = s;
    }
    if let Some(r) = f.setback {
        d.setback_ratio = r;
    }
    if let Some(s) = f.patch_size {
        d.patch_size = s;
    }
    if let Some(n) = f.edge_levels {
        d.edge_levels = n;
    }
    if let Some(n) = f.rim_layers {
        d.rim_layers = n;
    }
    if let Some(n) = f.cylinder_points {
        d.cylinder_points = n;
    }
    if let Some(r) = f.cylinder_setback {
        d.cylinder_setback = r;
    }
    if let Some(n) = f.cylinder_levels {
        d.cylinder_levels = n;
    }
    d.basis = match f.basis {
        Some(FieldBasis::Macro) => PlateBasis::Macro,
        Some(FieldBasis::EdgeWrap) => PlateBasis::EdgeWrap,
        None if design.electrodes.has_cylinder() || f.patch_option().is_some() => {
            PlateBasis::EdgeWrap
        }
        None => PlateBasis::Macro,
    };
    d
}

/// `[field]` insulating floor (z = 0) and water surface.
pub fn planes_from_design(design: &Design) -> ImagePlanes {
    ImagePlanes {
        floor: design.field.insulating_floor.then_some(0.0),
        surface: design.field.surface_height,
        ..ImagePlanes::default()
    }
}

/// Factorised fields shared by the runs of one study (seeds, calibration, joint fit,
/// scorecard): runs whose electrodes, `[field]` settings and conductivity agree — whatever their
/// gel, material or program — use one factorisation and its unit solutions. Thread-safe: runs
/// asking for the same field at once wait for one build. Dropped with the study, so a field
/// lives as long as the study that made it.
#[derive(Debug, Default)]
pub struct FieldCache {
    fields: Mutex<HashMap<String, Arc<OnceLock<FieldBuild>>>>,
    builds: AtomicUsize,
}

type FieldBuild = Result<Arc<DesignField>, FieldError>;

impl FieldCache {
    pub fn new() -> FieldCache {
        FieldCache::default()
    }

    /// `design`'s field, built on the first request for its layout.
    pub fn get(&self, design: &Design) -> FieldBuild {
        // Everything `DesignField::from_design` reads.
        let key = serde_json::to_string(&(
            &design.electrodes,
            &design.field,
            design.solution.conductivity,
        ))
        .expect("a design's sections serialise");
        let slot = {
            let mut fields = self.fields.lock().unwrap_or_else(|e| e.into_inner());
            fields.entry(key).or_default().clone()
        };
        slot.get_or_init(|| {
            self.builds.fetch_add(1, Ordering::Relaxed);
            DesignField::from_design(design).map(Arc::new)
        })
        .clone()
    }

    /// How many fields were built (not taken from the cache).
    pub fn builds(&self) -> usize {
        self.builds.load(Ordering::Relaxed)
    }
}

/// A design's field, factorised once; [`DesignField::step`] gives each step's solver.
#[derive(Debug, Clone)]
pub enum DesignField {
    /// Infinite plates normal to `axis`, `gap` apart (needed for voltage steps).
    Uniform {
        axis: Vector3<f64>,
        gap: Option<f64>,
        conductivity: f64,
    },
    Csm2d(Box<Csm2d>),
    Csm3d(Box<Csm3d>),
    /// 3-D on macro basis functions (plates only).
    Macro3d(Box<Macro3d>),
}

impl DesignField {
    /// Chooses and factorises the solver `[field] solver` asks for; "auto" takes the uniform
    /// field for `kind = "uniform"`, the book's 2-D model for strip arrays, and 3-D otherwise
    /// (finite plates, matrices).
    pub fn from_design(design: &Design) -> Result<DesignField, FieldError> {
        let sigma = design.solution.conductivity / 1000.0;
        let choice = design.field.solver;
        let disc = discretisation_from_design(design);
        let planes = planes_from_design(design);
        match (&design.electrodes, choice) {
            (Electrodes::Uniform(u), FieldSolverChoice::Auto | FieldSolverChoice::Uniform) => {
                Ok(DesignField::Uniform {
                    axis: unit(u.axis),
                    gap: u.gap,
                    conductivity: sigma,
                })
            }
            (Electrodes::Uniform(_), _) => Err(design_err(
                "field.solver: electrodes.kind = \"uniform\" has no electrodes to simulate; \
                 use solver = \"auto\" or \"uniform\""
                    .into(),
            )),
            (Electrodes::Parallel(p), FieldSolverChoice::Uniform) => Ok(DesignField::Uniform {
                axis: unit(p.axis),
                gap: Some(p.gap),
                conductivity: sigma,
            }),
            (_, FieldSolverChoice::Uniform) => Err(design_err(
                "field.solver = \"uniform\" needs electrodes.kind = \"uniform\" or \"parallel\""
                    .into(),
            )),
            (e, choice) => {
                let layout = layout_from_design(design)?.ok_or(FieldError::EmptyLayout)?;
                let two_d = match choice {
                    FieldSolverChoice::Csm2d => true,
                    FieldSolverChoice::Csm3d => false,
                    _ => matches!(e, Electrodes::Array(_)),
                };
                if two_d {
                    let axis = long_axis(e);
                    Ok(DesignField::Csm2d(Box::new(Csm2d::strips(
                        layout, axis, &disc, planes,
                    )?)))
                } else {
                    DesignField::three_d(layout, &disc, planes)
                }
            }
        }
    }

    /// Factorises `layout` in 3-D on the basis `disc` names: the macro basis
    /// ([`Macro3d::macro_plates`], plates only) or the edge-wrap patches ([`Csm3d::plates`]).
    pub fn three_d(
        layout: Layout,
        disc: &Discretisation,
        planes: ImagePlanes,
    ) -> Result<DesignField, FieldError> {
        Ok(match disc.basis {
            PlateBasis::Macro => {
                DesignField::Macro3d(Box::new(Macro3d::macro_plates(layout, planes)?))
            }
            PlateBasis::EdgeWrap => {
                DesignField::Csm3d(Box::new(Csm3d::plates(layout, disc, planes)?))
            }
        })
    }

    pub fn name(&self) -> &'static str {
        match self {
            DesignField::Uniform { .. } => "uniform",
            DesignField::Csm2d(_) => "csm2d",
            DesignField::Csm3d(_) => "csm3d",
            DesignField::Macro3d(_) => "csm3d-macro",
        }
    }

    /// The layout (none for a uniform field).
    pub fn layout(&self) -> Option<&Layout> {
        match self {
            DesignField::Uniform { .. } => None,
            DesignField::Csm2d(s) => Some(s.layout()),
            DesignField::Csm3d(s) => Some(s.layout()),
            DesignField::Macro3d(s) => Some(s.layout()),
        }
    }

    /// The field of an explicit electrode pattern (one potential per layout electrode), for
    /// steppers whose drive is modulated in time. Superposition only: no refactorisation.
    pub fn with_pattern<'a>(
        &'a self,
        pattern: &[Potential],
    ) -> Result<Box<dyn FieldSolver + 'a>, FieldError> {
        match self {
            DesignField::Uniform { .. } => Err(design_err(
                "an ideal uniform field is set by a current density, not electrode potentials"
                    .into(),
            )),
            DesignField::Csm2d(s) => Ok(Box::new(s.with_pattern(pattern)?)),
            DesignField::Csm3d(s) => Ok(Box::new(s.with_pattern(pattern)?)),
            DesignField::Macro3d(s) => Ok(Box::new(s.with_pattern(pattern)?)),
        }
    }

    /// The field of a program drive's electrode potentials (`None`: floating), as
    /// [`with_pattern`](Self::with_pattern).
    pub fn with_potentials<'a>(
        &'a self,
        potentials: &[Option<f64>],
    ) -> Result<Box<dyn FieldSolver + 'a>, FieldError> {
        let pattern: Vec<Potential> = potentials
            .iter()
            .map(|p| p.map_or(Potential::Floating, Potential::Fixed))
            .collect();
        self.with_pattern(&pattern)
    }

    /// The field of program step `index` (0-based).
    pub fn step<'a>(
        &'a self,
        design: &Design,
        index: usize,
    ) -> Result<Box<dyn FieldSolver + 'a>, FieldError> {
        match self {
            DesignField::Uniform {
                axis,
                gap,
                conductivity,
            } => {
                let s = step(design, index)?;
                let at = |k: &str| format!("program.step[{}].{k}", index + 1);
                let field = match (s.current_density, s.voltage) {
                    (Some(_), Some(_)) => {
                        return Err(design_err(format!(
                            "{}: give current_density or voltage, not both",
                            at("current_density")
                        )));
                    }
                    // Positive: the +axis plate is the anode, so the current flows toward −axis.
                    (Some(c), None) => {
                        UniformField::galvanostatic(-axis * c, *conductivity, Point3::origin())?
                    }
                    (None, Some(v)) => {
                        let g = gap.ok_or_else(|| {
                            design_err(format!(
                                "{}: a voltage step needs electrodes.gap",
                                at("voltage")
                            ))
                        })?;
                        UniformField::from_voltage(
                            v,
                            0.0,
                            g,
                            *axis,
                            Point3::origin(),
                            *conductivity,
                        )?
                    }
                    (None, None) => UniformField::galvanostatic(
                        Vector3::zeros(),
                        *conductivity,
                        Point3::origin(),
                    )?,
                };
                Ok(Box::new(field))
            }
            DesignField::Csm2d(s) => Ok(Box::new(
                s.with_pattern(&pattern_from_step(design, index)?)?,
            )),
            DesignField::Csm3d(s) => Ok(Box::new(
                s.with_pattern(&pattern_from_step(design, index)?)?,
            )),
            DesignField::Macro3d(s) => Ok(Box::new(
                s.with_pattern(&pattern_from_step(design, index)?)?,
            )),
        }
    }
}

/// The strips' long axis for the 2-D model: y for arrays (strips run along y), the plates'
/// longer in-plane extent for a parallel pair, y otherwise.
fn long_axis(e: &Electrodes) -> Vector3<f64> {
    match e {
        Electrodes::Parallel(p) => {
            let others: Vec<usize> = (0..3).filter(|&k| unit(p.axis)[k] == 0.0).collect();
            let k = if p.size[1] >= p.size[0] {
                others[1]
            } else {
                others[0]
            };
            let mut v = Vector3::zeros();
            v[k] = 1.0;
            v
        }
        _ => Vector3::y(),
    }
}
