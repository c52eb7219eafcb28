//! Where the gel frame sits in the world: the design's placement as an origin and three axes.

use nalgebra::{Matrix3, Point3, Vector3};

use super::{GelShape, GeometryError};
use crate::design::Placement;

/// Gel frame → world: `p_world = origin + axes · p_gel` (axes as columns: gel x, y, z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub origin: Point3<f64>,
    pub axes: Matrix3<f64>,
}

impl Frame {
    /// The frame of a placement. On the floor the gel's lowest point touches z = 0.
    /// Fails when a held placement's axes are zero or not perpendicular.
    pub fn of(placement: &Placement, shape: &GelShape) -> Result<Frame, GeometryError> {
        match placement {
            Placement::Floor(f) => {
                let (s, c) = f.angle.to_radians().sin_cos();
                let (zlo, _) = shape.z_range(0.25);
                Ok(Frame {
                    origin: Point3::new(f.center[0], f.center[1], -zlo),
                    axes: Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
                })
            }
            Placement::Held(h) => {
                let ex = Vector3::from(h.x_axis.0);
                let ez = Vector3::from(h.normal.0);
                if ex.norm() < 1e-12 || ez.norm() < 1e-12 {
                    return Err(GeometryError::Placement(
                        "x_axis and normal must be non-zero vectors".into(),
                    ));
                }
                let (ex, ez) = (ex.normalize(), ez.normalize());
                if ex.dot(&ez).abs() > 1e-6 {
                    return Err(GeometryError::Placement(format!(
                        "x_axis {:?} and normal {:?} must be perpendicular",
                        h.x_axis.0, h.normal.0
                    )));
                }
                let ey = ez.cross(&ex);
                Ok(Frame {
                    origin: Point3::from(h.origin),
                    axes: Matrix3::from_columns(&[ex, ey, ez]),
                })
            }
        }
    }

    pub fn to_world(&self, p: Point3<f64>) -> Point3<f64> {
        self.origin + self.axes * p.coords
    }

    pub fn dir_to_world(&self, v: Vector3<f64>) -> Vector3<f64> {
        self.axes * v
    }

    /// World axis-aligned bounds of the gel's bounding box.
    pub fn world_bounds(&self, shape: &GelShape) -> ([f64; 3], [f64; 3]) {
        let (lo, hi) = shape.bounds();
        let (zlo, zhi) = shape.z_range(0.25);
        let mut min = [f64::INFINITY; 3];
        let mut max = [f64::NEG_INFINITY; 3];
        for x in [lo[0], hi[0]] {
            for y in [lo[1], hi[1]] {
                for z in [zlo, zhi] {
                    let w = self.to_world(Point3::new(x, y, z));
                    for k in 0..3 {
                        min[k] = min[k].min(w[k]);
                        max[k] = max[k].max(w[k]);
                    }
                }
            }
        }
        (min, max)
    }
}
