//! The gel body's geometry in its own frame: the planar region (outline, additions, cuts) and
//! the top and bottom faces over it (uniform, tapered, tabulated or wave-shaped thickness).
//!
//! One description serves both the simulation (meshing, link thickness) and the molds, as in the
//! book's pipeline (docs/physics.md §5.2). Lengths in mm; x along the body, y across, z through the thickness
//! with the mid plane at z = 0 for flat faces.

mod frame;
pub mod mesh;
mod outline;
mod preflight;
pub mod wave;

use geo::{Area, BooleanOps, BoundingRect, Contains, MultiPolygon};

use crate::design::{Axis, End, Gel, Thickness};
pub use frame::Frame;
pub use outline::shape_polygon;
pub use preflight::preflight;
pub use wave::WaveProfile;

/// Why a gel's geometry cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    #[error("the cuts remove the whole body")]
    Empty,
    #[error(
        "the cuts split the body into {0} pieces; set gel.allow_pieces = true if that is intended"
    )]
    Pieces(usize),
    #[error("{0}")]
    Shape(String),
    #[error("{0}")]
    Wave(String),
    /// The placement cannot be realised (e.g. axes that are not perpendicular).
    #[error("{0}")]
    Placement(String),
}

/// The body: where it is (region) and how thick it is there (faces).
#[derive(Debug, Clone)]
pub struct GelShape {
    /// The planar region, in the gel frame, after additions and cuts.
    pub region: MultiPolygon<f64>,
    /// The faces over the region.
    pub faces: Faces,
    min: [f64; 2],
    max: [f64; 2],
    max_radius: f64,
}

/// Heights of the top and bottom faces above and below the mid plane.
#[derive(Debug, Clone)]
pub enum Faces {
    /// Symmetric about z = 0: thickness as a function of position.
    Symmetric(ThicknessLaw),
    /// Flat mid plane of thickness `mean`, each face optionally wave-shaped.
    Wave {
        mean: f64,
        top: Option<WaveProfile>,
        bottom: Option<WaveProfile>,
    },
}

/// A thickness that varies along one coordinate.
#[derive(Debug, Clone)]
pub enum ThicknessLaw {
    Uniform(f64),
    /// Piecewise linear in `axis` coordinate through `(coordinate, thickness)` points.
    Table {
        axis: Axis,
        points: Vec<[f64; 2]>,
    },
}

impl GelShape {
    pub fn from_gel(gel: &Gel) -> Result<GelShape, GeometryError> {
        let mut region = MultiPolygon::new(vec![shape_polygon(&gel.outline)?]);
        for add in &gel.add {
            region = region.union(&shape_polygon(add)?);
        }
        for cut in &gel.cuts {
            region = region.difference(&shape_polygon(cut)?);
        }
        // Slivers from boolean operations are not pieces.
        region.0.retain(|p| p.unsigned_area() > 1e-9);
        if region.0.is_empty() {
            return Err(GeometryError::Empty);
        }
        if region.0.len() > 1 && !gel.allow_pieces {
            return Err(GeometryError::Pieces(region.0.len()));
        }
        let rect = region.bounding_rect().ok_or(GeometryError::Empty)?;
        let (min, max) = ([rect.min().x, rect.min().y], [rect.max().x, rect.max().y]);
        let max_radius = region
            .0
            .iter()
            .flat_map(|p| p.exterior().coords())
            .map(|c| c.x.hypot(c.y))
            .fold(0.0, f64::max);
        let extent = |axis: Axis| match axis {
            Axis::X => (min[0], max[0]),
            Axis::Y => (min[1], max[1]),
            Axis::Radial => (0.0, max_radius),
        };
        let faces = match &gel.thickness {
            Thickness::Uniform(u) => Faces::Symmetric(ThicknessLaw::Uniform(u.value)),
            Thickness::Taper(t) => {
                let (lo, hi) = extent(t.axis);
                Faces::Symmetric(ThicknessLaw::Table {
                    axis: t.axis,
                    points: vec![[lo, t.from], [hi, t.to]],
                })
            }
            Thickness::Table(t) => Faces::Symmetric(ThicknessLaw::Table {
                axis: t.axis,
                points: t.points.clone(),
            }),
            Thickness::Wave(w) => {
                let profile = |face: &Option<crate::design::WaveFace>| {
                    face.as_ref()
                        .map(|f| {
                            let (lo, hi) = extent(f.axis);
                            WaveProfile::new(f, lo, hi).map_err(GeometryError::Wave)
                        })
                        .transpose()
                };
                Faces::Wave {
                    mean: w.mean,
                    top: profile(&w.top)?,
                    bottom: profile(&w.bottom)?,
                }
            }
        };
        Ok(GelShape {
            region,
            faces,
            min,
            max,
            max_radius,
        })
    }

    /// Height of the top face at (x, y), mm.
    pub fn z_top(&self, x: f64, y: f64) -> f64 {
        match &self.faces {
            Faces::Symmetric(law) => 0.5 * law.at(x, y),
            Faces::Wave { mean, top, .. } => {
                0.5 * mean + top.as_ref().map_or(0.0, |p| p.offset_at(x, y))
            }
        }
    }

    /// Height of the bottom face at (x, y), mm (negative: below the mid plane).
    pub fn z_bottom(&self, x: f64, y: f64) -> f64 {
        match &self.faces {
            Faces::Symmetric(law) => -0.5 * law.at(x, y),
            Faces::Wave { mean, bottom, .. } => {
                -0.5 * mean - bottom.as_ref().map_or(0.0, |p| p.offset_at(x, y))
            }
        }
    }

    pub fn thickness(&self, x: f64, y: f64) -> f64 {
        self.z_top(x, y) - self.z_bottom(x, y)
    }

    /// Lowest and highest (x, y) of the region.
    pub fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        (self.min, self.max)
    }

    /// The region's extent along the axis of a clamped `end` (x for ±x, y for ±y), mm: the
    /// strip's length from that end to the other.
    pub fn length_from(&self, end: End) -> f64 {
        match end {
            End::MinusX | End::PlusX => self.max[0] - self.min[0],
            End::MinusY | End::PlusY => self.max[1] - self.min[1],
        }
    }

    /// Largest distance of the outline from the gel-frame origin.
    pub fn max_radius(&self) -> f64 {
        self.max_radius
    }

    pub fn contains(&self, x: f64, y: f64) -> bool {
        self.region.contains(&geo::Point::new(x, y))
    }

    pub fn area(&self) -> f64 {
        self.region.unsigned_area()
    }

    /// Lowest bottom and highest top over the region, sampled on a grid of spacing `step`.
    pub fn z_range(&self, step: f64) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        self.sample(step, |x, y, _| {
            lo = lo.min(self.z_bottom(x, y));
            hi = hi.max(self.z_top(x, y));
        });
        if lo > hi {
            // A region thinner than the grid: sample its first vertex.
            let c = self.region.0[0].exterior().0[0];
            (self.z_bottom(c.x, c.y), self.z_top(c.x, c.y))
        } else {
            (lo, hi)
        }
    }

    /// Volume by the midpoint rule on a grid of spacing `step` (cells whose centre is inside).
    pub fn volume(&self, step: f64) -> f64 {
        let mut v = 0.0;
        self.sample(step, |x, y, cell| v += self.thickness(x, y) * cell);
        v
    }

    /// Smallest thickness over the region (grid of spacing `step`).
    pub fn min_thickness(&self, step: f64) -> f64 {
        let mut h = f64::INFINITY;
        self.sample(step, |x, y, _| h = h.min(self.thickness(x, y)));
        h
    }

    /// Visits cell centres inside the region; at most 1000 cells a side whatever `step`, so a
    /// huge body costs bounded time.
    fn sample(&self, step: f64, mut f: impl FnMut(f64, f64, f64)) {
        let cells = |extent: f64| ((extent / step).ceil().clamp(1.0, 1000.0)) as usize;
        let nx = cells(self.max[0] - self.min[0]);
        let ny = cells(self.max[1] - self.min[1]);
        let (dx, dy) = (
            (self.max[0] - self.min[0]) / nx as f64,
            (self.max[1] - self.min[1]) / ny as f64,
        );
        for i in 0..nx {
            for j in 0..ny {
                let x = self.min[0] + (i as f64 + 0.5) * dx;
                let y = self.min[1] + (j as f64 + 0.5) * dy;
                if self.contains(x, y) {
                    f(x, y, dx * dy);
                }
            }
        }
    }
}

impl ThicknessLaw {
    pub fn at(&self, x: f64, y: f64) -> f64 {
        match self {
            ThicknessLaw::Uniform(h) => *h,
            ThicknessLaw::Table { axis, points } => {
                let s = axis_coordinate(*axis, x, y);
                interpolate(points, s)
            }
        }
    }
}

/// The coordinate a thickness law or wave varies along.
pub fn axis_coordinate(axis: Axis, x: f64, y: f64) -> f64 {
    match axis {
        Axis::X => x,
        Axis::Y => y,
        Axis::Radial => x.hypot(y),
    }
}

/// Piecewise-linear interpolation through sorted `(s, value)` points, constant outside.
pub fn interpolate(points: &[[f64; 2]], s: f64) -> f64 {
    match points {
        [] => 0.0,
        [only] => only[1],
        _ => {
            if s <= points[0][0] {
                return points[0][1];
            }
            for w in points.windows(2) {
                if s <= w[1][0] {
                    let span = w[1][0] - w[0][0];
                    let t = if span > 0.0 {
                        (s - w[0][0]) / span
                    } else {
                        1.0
                    };
                    return w[0][1] + t * (w[1][1] - w[0][1]);
                }
            }
            points[points.len() - 1][1]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_is_linear_and_clamped() {
        let pts = [[0.0, 2.0], [10.0, 1.0]];
        assert_eq!(interpolate(&pts, -1.0), 2.0);
        assert!((interpolate(&pts, 5.0) - 1.5).abs() < 1e-12);
        assert_eq!(interpolate(&pts, 11.0), 1.0);
    }
}
