//! The gel's geometry checked when a design loads: its outline, cuts and thickness resolve to a
//! body, the clamp leaves part of it free, the placement is possible, and no electrode cuts
//! through it. Runs after the design's value checks (`design::validate`), reporting at keys.

use nalgebra::Point3;

use super::{Frame, GelShape, GeometryError};
use crate::design::validate::p;
use crate::design::{Checker, Design, Fixture};
use crate::num::num;

/// The gel's shape, when its values passed and it resolves; its problems go into `c`.
pub fn preflight(design: &Design, c: &mut Checker) -> Option<GelShape> {
    let gel = &design.gel;
    if c.any_under("gel") {
        return None;
    }
    let shape = match GelShape::from_gel(gel) {
        Ok(s) => s,
        Err(e) => {
            let path = match e {
                GeometryError::Empty | GeometryError::Pieces(_) => p(&["gel.cuts"]),
                GeometryError::Wave(_) => p(&["gel.thickness"]),
                GeometryError::Shape(_) => p(&["gel.outline"]),
                GeometryError::Placement(_) => p(&["gel.placement"]),
            };
            c.fail(path, e.to_string());
            return None;
        }
    };
    if let Fixture::Clamp(cl) = &gel.fixture {
        let extent = shape.length_from(cl.end);
        if cl.length >= extent {
            c.fail(
                p(&["gel.fixture.length"]),
                format!(
                    "the clamp ({} mm) is as long as or longer than the gel ({:.3} mm along that axis): nothing would be free",
                    num(cl.length),
                    num(extent)
                ),
            );
        }
    }
    let frame = match Frame::of(&gel.placement, &shape) {
        Ok(f) => f,
        Err(e) => {
            c.fail(p(&["gel.placement"]), e.to_string());
            return None;
        }
    };
    check_clearance(c, design, &shape, &frame);
    Some(shape)
}

fn boxes_overlap(a: ([f64; 3], [f64; 3]), b: ([f64; 3], [f64; 3])) -> bool {
    (0..3).all(|k| a.0[k] < b.1[k] && b.0[k] < a.1[k])
}

/// Electrodes must not cut through the gel: its bounding box first, then points of the body
/// (a grid over the region at the bottom, middle and top faces) for boxes that touch it.
fn check_clearance(c: &mut Checker, design: &Design, shape: &GelShape, frame: &Frame) {
    let gel_box = frame.world_bounds(shape);
    let near: Vec<_> = design
        .electrodes
        .plates()
        .into_iter()
        .filter(|pl| boxes_overlap(gel_box, (pl.min(), pl.max())))
        .collect();
    if near.is_empty() {
        return;
    }
    let (lo, hi) = shape.bounds();
    // 0.25 mm, coarser for bodies over 100 mm so the check stays cheap.
    let step = 0.25f64.max((hi[0] - lo[0]).max(hi[1] - lo[1]) / 400.0);
    let nx = ((hi[0] - lo[0]) / step).ceil() as usize + 1;
    let ny = ((hi[1] - lo[1]) / step).ceil() as usize + 1;
    for i in 0..nx {
        for j in 0..ny {
            let (x, y) = (lo[0] + i as f64 * step, lo[1] + j as f64 * step);
            if !shape.contains(x, y) {
                continue;
            }
            let (zb, zt) = (shape.z_bottom(x, y), shape.z_top(x, y));
            for z in [zb, 0.5 * (zb + zt), zt] {
                let w = frame.to_world(Point3::new(x, y, z));
                if let Some(pl) = near.iter().find(|pl| pl.contains([w.x, w.y, w.z])) {
                    c.fail(
                        p(&["electrodes"]),
                        format!(
                            "electrode {} overlaps the gel at ({:.2}, {:.2}, {:.2}) mm: move the electrodes or the gel",
                            pl.label, w.x, w.y, w.z
                        ),
                    );
                    return;
                }
            }
        }
    }
}
