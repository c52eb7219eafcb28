//! Electrode numbering and extents as the design states them, before any field is solved.
//!
//! The field solver builds its own layout from these plates; validation uses the same plates to
//! find overlaps, so both see one geometry.

use super::schema::{Electrodes, Vec3, WorldAxis};

/// One electrode plate as an axis-aligned box in the world, with its book-style label.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateBox {
    /// "1".."n" for arrays, pairs and custom plates; "E11".."Erc" for matrices.
    pub label: String,
    pub center: Vec3,
    /// Half extents along world x, y, z.
    pub half: Vec3,
    pub normal: WorldAxis,
    /// For an upright cylinder electrode, its radius (the box is then its bounding box).
    pub cylinder_radius: Option<f64>,
}

impl PlateBox {
    /// Whether the world point lies inside the electrode.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        let d = [0, 1, 2].map(|k| p[k] - self.center[k]);
        match self.cylinder_radius {
            Some(r) => d[0].hypot(d[1]) < r && d[2].abs() < self.half[2],
            None => (0..3).all(|k| d[k].abs() < self.half[k]),
        }
    }

    /// Whether two electrodes share volume (touching does not count): boxes by their extents,
    /// an upright cylinder against a box by its disc's distance to the box's floor footprint,
    /// two cylinders by their axes' distance, each within their common z range.
    pub fn overlaps(&self, other: &PlateBox) -> bool {
        let (a0, a1, b0, b1) = (self.min(), self.max(), other.min(), other.max());
        if !(0..3).all(|k| a0[k] < b1[k] && b0[k] < a1[k]) {
            return false;
        }
        match (self.cylinder_radius, other.cylinder_radius) {
            (None, None) => true,
            (Some(r), None) => disc_meets_rect(self.center, r, b0, b1),
            (None, Some(r)) => disc_meets_rect(other.center, r, a0, a1),
            (Some(r1), Some(r2)) => {
                let d = (self.center[0] - other.center[0]).hypot(self.center[1] - other.center[1]);
                d < r1 + r2
            }
        }
    }

    pub fn min(&self) -> Vec3 {
        [0, 1, 2].map(|k| self.center[k] - self.half[k])
    }
    pub fn max(&self) -> Vec3 {
        [0, 1, 2].map(|k| self.center[k] + self.half[k])
    }
}

/// Whether the open disc of radius `r` about (c.x, c.y) meets the open rectangle [lo, hi] in x, y.
fn disc_meets_rect(c: Vec3, r: f64, lo: Vec3, hi: Vec3) -> bool {
    let dx = (lo[0] - c[0]).max(0.0).max(c[0] - hi[0]);
    let dy = (lo[1] - c[1]).max(0.0).max(c[1] - hi[1]);
    dx.hypot(dy) < r
}

/// Half extents of a plate normal to `normal` with in-plane `size` (remaining axes in x, y, z order).
fn plate_half(normal: WorldAxis, size: [f64; 2], thickness: f64) -> Vec3 {
    let (a, b, t) = (0.5 * size[0], 0.5 * size[1], 0.5 * thickness);
    match normal {
        WorldAxis::X => [t, a, b],
        WorldAxis::Y => [a, t, b],
        WorldAxis::Z => [a, b, t],
    }
}

impl Electrodes {
    /// Whether any electrode is a cylinder (only custom layouts have them).
    pub fn has_cylinder(&self) -> bool {
        matches!(self, Electrodes::Custom(c) if !c.cylinder.is_empty())
    }

    /// Every physical plate (none for an ideal uniform field), numbered as the book does.
    pub fn plates(&self) -> Vec<PlateBox> {
        match self {
            Electrodes::Uniform(_) => Vec::new(),
            Electrodes::Parallel(p) => {
                let axis = p.axis.unit();
                [1.0, -1.0]
                    .iter()
                    .enumerate()
                    .map(|(k, side)| PlateBox {
                        label: (k + 1).to_string(),
                        center: [0, 1, 2].map(|i| p.center[i] + side * 0.5 * p.gap * axis[i]),
                        half: plate_half(p.axis, p.size, p.thickness),
                        normal: p.axis,
                        cylinder_radius: None,
                    })
                    .collect()
            }
            Electrodes::Array(a) => {
                let pitch = a.strip[0] + a.gap;
                let first = a.center[0] - 0.5 * pitch * (a.count.saturating_sub(1)) as f64;
                (0..a.count)
                    .map(|k| PlateBox {
                        label: (k + 1).to_string(),
                        center: [first + pitch * k as f64, a.center[1], a.height],
                        half: plate_half(WorldAxis::Z, a.strip, a.thickness),
                        normal: WorldAxis::Z,
                        cylinder_radius: None,
                    })
                    .collect()
            }
            Electrodes::Matrix(m) => {
                let pitch = m.size + m.gap;
                let x0 = m.center[0] - 0.5 * pitch * (m.cols.saturating_sub(1)) as f64;
                let y0 = m.center[1] + 0.5 * pitch * (m.rows.saturating_sub(1)) as f64;
                let mut out = Vec::new();
                for i in 0..m.rows {
                    for j in 0..m.cols {
                        out.push(PlateBox {
                            label: format!("E{}{}", i + 1, j + 1),
                            center: [x0 + pitch * j as f64, y0 - pitch * i as f64, m.height],
                            half: plate_half(WorldAxis::Z, [m.size, m.size], m.thickness),
                            normal: WorldAxis::Z,
                            cylinder_radius: None,
                        });
                    }
                }
                out
            }
            Electrodes::Custom(c) => {
                let plates = c.plate.iter().map(|p| PlateBox {
                    label: String::new(),
                    center: p.center,
                    half: plate_half(p.normal, p.size, c.thickness),
                    normal: p.normal,
                    cylinder_radius: None,
                });
                // A cylinder's box is its bounding box; the field solver meshes its surface.
                let cylinders = c.cylinder.iter().map(|cy| PlateBox {
                    label: String::new(),
                    center: [cy.base[0], cy.base[1], cy.base[2] + 0.5 * cy.height],
                    half: [cy.radius, cy.radius, 0.5 * cy.height],
                    normal: WorldAxis::Z,
                    cylinder_radius: Some(cy.radius),
                });
                plates
                    .chain(cylinders)
                    .enumerate()
                    .map(|(k, b)| PlateBox {
                        label: (k + 1).to_string(),
                        ..b
                    })
                    .collect()
            }
        }
    }

    /// The 0-based plate index a step's voltage key names: "7" or "E7" for numbered plates;
    /// "E23", "E2,3", "E2_3", "V23" or "2,3" for matrices (row, column, from 1).
    pub fn index_of(&self, key: &str) -> Result<usize, String> {
        let k = key.trim();
        let body = k
            .strip_prefix(['E', 'e', 'V', 'v'])
            .unwrap_or(k)
            .trim_start_matches('_');
        match self {
            Electrodes::Uniform(_) => Err(
                "a uniform field has no numbered electrodes; set the step's current_density or voltage"
                    .into(),
            ),
            Electrodes::Matrix(m) => {
                let (r, c) = if let Some((r, c)) = body.split_once([',', '_', ' ']) {
                    (r.trim().parse::<u32>(), c.trim().parse::<u32>())
                } else if body.len() == 2 && m.rows < 10 && m.cols < 10 {
                    (body[..1].parse::<u32>(), body[1..].parse::<u32>())
                } else {
                    return Err(format!(
                        "expected a matrix position such as E23 or \"E2,3\" (row, column), got `{key}`"
                    ));
                };
                match (r, c) {
                    (Ok(r), Ok(c)) if (1..=m.rows).contains(&r) && (1..=m.cols).contains(&c) => {
                        Ok(((r - 1) * m.cols + (c - 1)) as usize)
                    }
                    (Ok(r), Ok(c)) => Err(format!(
                        "electrode E{r},{c} does not exist: the matrix has rows 1..{} and columns 1..{}",
                        m.rows, m.cols
                    )),
                    _ => Err(format!(
                        "expected a matrix position such as E23 or \"E2,3\" (row, column), got `{key}`"
                    )),
                }
            }
            _ => {
                let n = self.plates().len();
                match body.parse::<usize>() {
                    Ok(i) if (1..=n).contains(&i) => Ok(i - 1),
                    Ok(i) => Err(format!(
                        "electrode {i} does not exist: electrodes are numbered 1..{n}"
                    )),
                    Err(_) => Err(format!(
                        "expected an electrode number 1..{n}, got `{key}`"
                    )),
                }
            }
        }
    }
}
