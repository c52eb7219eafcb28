//! Planar shapes of the design (rectangle, square, circle, cross, star, polygons) as polygons.

use std::f64::consts::PI;

use geo::{Area, BooleanOps, Coord, LineString, MultiPolygon, Polygon};

use super::GeometryError;
use crate::design::Shape;

/// The shape as one polygon in the gel frame, counter-clockwise.
pub fn shape_polygon(shape: &Shape) -> Result<Polygon<f64>, GeometryError> {
    let poly = match shape {
        Shape::Rectangle(r) => place(rect(r.length, r.width), r.center, r.angle),
        Shape::Square(s) => place(rect(s.side, s.side), s.center, s.angle),
        Shape::Circle(c) => {
            let n = c.segments.max(8);
            let pts = (0..n)
                .map(|k| {
                    let t = 2.0 * PI * k as f64 / n as f64;
                    [c.radius * t.cos(), c.radius * t.sin()]
                })
                .collect();
            place(pts, c.center, 0.0)
        }
        Shape::Cross(c) => {
            let span = 2.0 * c.tentacle_length + c.tentacle_width;
            let a = polygon(rect(span, c.tentacle_width));
            let b = polygon(rect(c.tentacle_width, span));
            let merged = single(a.union(&b))?;
            place(ring_points(&merged), c.center, c.angle)
        }
        Shape::Star(s) => {
            let (w, tw) = (0.5 * s.root_width, 0.5 * s.tip_width);
            let mut ray = vec![[0.0, -w], [s.inner_radius, -w], [s.outer_radius, -tw]];
            if tw > 0.0 {
                ray.push([s.outer_radius, tw]);
            }
            ray.extend([[s.inner_radius, w], [0.0, w]]);
            let mut body = MultiPolygon::new(vec![]);
            for k in 0..s.rays {
                let angle = 360.0 * k as f64 / s.rays as f64;
                body = body.union(&polygon(place(ray.clone(), [0.0, 0.0], angle)));
            }
            place(ring_points(&single(body)?), s.center, s.angle)
        }
        Shape::RegularPolygon(p) => {
            let pts = (0..p.sides)
                .map(|k| {
                    let t = 2.0 * PI * k as f64 / p.sides as f64;
                    [p.radius * t.cos(), p.radius * t.sin()]
                })
                .collect();
            place(pts, p.center, p.angle)
        }
        Shape::Polygon(p) => p.points.clone(),
    };
    let poly = polygon(poly);
    if poly.unsigned_area() <= 0.0 {
        return Err(GeometryError::Shape("the shape has zero area".into()));
    }
    Ok(poly)
}

fn rect(length: f64, width: f64) -> Vec<[f64; 2]> {
    let (a, b) = (0.5 * length, 0.5 * width);
    vec![[-a, -b], [a, -b], [a, b], [-a, b]]
}

fn place(points: Vec<[f64; 2]>, center: [f64; 2], angle_deg: f64) -> Vec<[f64; 2]> {
    let (s, c) = angle_deg.to_radians().sin_cos();
    points
        .into_iter()
        .map(|[x, y]| [center[0] + c * x - s * y, center[1] + s * x + c * y])
        .collect()
}

fn polygon(points: Vec<[f64; 2]>) -> Polygon<f64> {
    let ring: Vec<Coord<f64>> = points.into_iter().map(|[x, y]| Coord { x, y }).collect();
    let mut p = Polygon::new(LineString::new(ring), vec![]);
    if p.signed_area() < 0.0 {
        p.exterior_mut(|r| r.0.reverse());
    }
    p
}

fn ring_points(p: &Polygon<f64>) -> Vec<[f64; 2]> {
    let coords = &p.exterior().0;
    // geo closes rings; `polygon` closes them again.
    let n = coords.len().saturating_sub(1);
    coords[..n].iter().map(|c| [c.x, c.y]).collect()
}

fn single(mp: MultiPolygon<f64>) -> Result<Polygon<f64>, GeometryError> {
    let mut parts = mp.0;
    parts.retain(|p| p.unsigned_area() > 1e-9);
    if parts.len() == 1 {
        Ok(parts.remove(0))
    } else {
        Err(GeometryError::Shape(format!(
            "the shape falls into {} pieces",
            parts.len()
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::{Cross, Star};

    #[test]
    fn cross_area_is_two_bars_minus_overlap() {
        let shape = Shape::Cross(Cross {
            tentacle_length: 6.0,
            tentacle_width: 4.0,
            center: [0.0, 0.0],
            angle: 0.0,
        });
        // 16 x 4 twice, less the shared 4 x 4 centre.
        let area = shape_polygon(&shape).unwrap().unsigned_area();
        assert!((area - (2.0 * 64.0 - 16.0)).abs() < 1e-9, "{area}");
    }

    #[test]
    fn star_reaches_its_outer_radius() {
        let shape = Shape::Star(Star {
            rays: 5,
            outer_radius: 20.0,
            inner_radius: 5.0,
            root_width: 10.0,
            tip_width: 0.0,
            center: [0.0, 0.0],
            angle: 90.0,
        });
        let p = shape_polygon(&shape).unwrap();
        let r = p
            .exterior()
            .coords()
            .map(|c| c.x.hypot(c.y))
            .fold(0.0, f64::max);
        assert!((r - 20.0).abs() < 1e-6, "{r}");
    }
}
