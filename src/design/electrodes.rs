//! Electrode numbering and extents as the design states them, before any field is solved.
//!
//! The field solver builds its own layout from these plates; validation uses the same plates to
//! find overlaps, so both see one geometry. The book's operators (docs/physics.md §6.3) are
//! voltage patterns over this numbering: [`Electrodes::operator_potentials`].

use super::schema::{
    Along, ElectrodeRef, Electrodes, Level, Operator, OperatorKind, Step, Vec3, WorldAxis,
};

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

impl Electrodes {
    /// Plate `k` moved by `offset` = [east, north] electrodes; an error when that leaves the
    /// layout.
    pub fn offset_plate(&self, k: usize, offset: [i32; 2]) -> Result<usize, String> {
        let [east, north] = offset.map(i64::from);
        if east == 0 && north == 0 {
            return Ok(k);
        }
        let outside = |what: &str| {
            format!(
                "offset [{east}, {north}] from electrode {} leaves the {what}",
                self.plates()
                    .get(k)
                    .map_or(String::new(), |p| p.label.clone())
            )
        };
        match self {
            Electrodes::Array(a) => {
                if north != 0 {
                    return Err("an array's strips lie along x: its offset is [east, 0]".into());
                }
                let i = k as i64 + east;
                if (0..i64::from(a.count)).contains(&i) {
                    Ok(i as usize)
                } else {
                    Err(outside("array"))
                }
            }
            Electrodes::Matrix(m) => {
                let cols = i64::from(m.cols);
                // Rows count from the north: north is −1 row.
                let (r, c) = (k as i64 / cols - north, k as i64 % cols + east);
                if (0..i64::from(m.rows)).contains(&r) && (0..cols).contains(&c) {
                    Ok((r * cols + c) as usize)
                } else {
                    Err(outside("matrix"))
                }
            }
            _ => Err("an offset needs electrodes of kind \"array\" or \"matrix\"".into()),
        }
    }

    /// The plate `op` is placed at (0-based) — the one its `at` names, or for `"gel"` the one
    /// nearest `gel_xy` (the gel's centre in plan), moved by its `offset` — and whether its
    /// region is cut at the layout's edge (an operator following the gel) rather than refused.
    /// An error names the key at fault (`at` or `offset`) with its message.
    pub fn place(
        &self,
        op: &Operator,
        gel_xy: [f64; 2],
    ) -> Result<(usize, bool), (&'static str, String)> {
        let (k, clip) = match self.anchor(&op.at).map_err(|e| ("at", e))? {
            Some(k) => (k, false),
            None => (
                self.nearest_plate(gel_xy[0], gel_xy[1])
                    .ok_or(("at", "an operator needs electrodes".to_string()))?,
                true,
            ),
        };
        let k = self.offset_plate(k, op.offset).map_err(|e| ("offset", e))?;
        Ok((k, clip))
    }

    /// The plate an operator's `at` names (0-based); `None` for `"gel"`.
    pub fn anchor(&self, at: &ElectrodeRef) -> Result<Option<usize>, String> {
        match at {
            ElectrodeRef::Key(k) if k == "gel" => Ok(None),
            ElectrodeRef::Key(k) => self.index_of(k).map(Some),
            ElectrodeRef::Number(n) => self.index_of(&n.to_string()).map(Some),
        }
    }

    /// The plate whose centre is nearest (x, y) in plan (the first of equals).
    pub fn nearest_plate(&self, x: f64, y: f64) -> Option<usize> {
        let d = |p: &PlateBox| (p.center[0] - x).hypot(p.center[1] - y);
        self.plates()
            .iter()
            .enumerate()
            .min_by(|(_, a), (_, b)| d(a).total_cmp(&d(b)))
            .map(|(k, _)| k)
    }

    /// The potentials, V, in plate order, of `op` placed at plate `anchor` (0-based). A central
    /// region that reaches past the layout's edge is an error, or with `clip` (an operator that
    /// follows the gel) is cut at the edge; a pattern with no cathode or no anode is an error.
    pub fn operator_potentials(
        &self,
        op: &Operator,
        anchor: usize,
        clip: bool,
    ) -> Result<Vec<f64>, String> {
        use OperatorKind as K;
        let name = op.kind.name();
        // The region that goes to −E (before `down` swaps the signs).
        let cathodic: Vec<bool> = match self {
            Electrodes::Array(a) => {
                let n = a.count as i64;
                let k = anchor as i64;
                if op.along.is_some() {
                    return Err(
                        "`along` is for matrix operators; an array's up/down region \
                                is `width` strips across"
                            .into(),
                    );
                }
                let (lo, hi) = match op.kind {
                    K::Left => (0, k),
                    K::Right => (k, n - 1),
                    K::Up | K::Down => {
                        centred(k, op.width.unwrap_or(3), (n, clip), name, "strips 1..")?
                    }
                    _ => {
                        return Err(format!(
                            "`{name}` is a matrix operator; an array takes left, right, up or down"
                        ));
                    }
                };
                if op.width.is_some() && !matches!(op.kind, K::Up | K::Down) {
                    return Err(format!("`width` applies to up and down, not to `{name}`"));
                }
                (0..n).map(|i| (lo..=hi).contains(&i)).collect()
            }
            Electrodes::Matrix(m) => {
                let (rows, cols) = (i64::from(m.rows), i64::from(m.cols));
                let (r0, c0) = (anchor as i64 / cols, anchor as i64 % cols);
                if op.width.is_some() && !matches!(op.kind, K::Up | K::Down) {
                    return Err(format!("`width` applies to up and down, not to `{name}`"));
                }
                if op.along.is_some() && !matches!(op.kind, K::Up | K::Down) {
                    return Err(format!("`along` applies to up and down, not to `{name}`"));
                }
                if op.along.is_some() && op.width.is_some() {
                    return Err("a band (`along`) is one electrode wide: give `along` or \
                                `width`, not both"
                        .into());
                }
                // Rows count from the north, columns from the west (docs/design-format.md).
                let square = match (op.kind, op.along) {
                    (K::Up | K::Down, None) => {
                        let w = op.width.unwrap_or(1);
                        let (r1, r2) = centred(r0, w, (rows, clip), name, "rows 1..")?;
                        let (c1, c2) = centred(c0, w, (cols, clip), name, "columns 1..")?;
                        Some((r1, r2, c1, c2))
                    }
                    _ => None,
                };
                let mut out = Vec::with_capacity((rows * cols) as usize);
                for r in 0..rows {
                    for c in 0..cols {
                        let (dr, dc) = (r - r0, c - c0);
                        out.push(match (op.kind, op.along) {
                            (K::North, _) => r <= r0,
                            (K::South, _) => r >= r0,
                            (K::West, _) => c <= c0,
                            (K::East, _) => c >= c0,
                            (K::Northeast, _) => dc - dr >= 0,
                            (K::Northwest, _) => -dc - dr >= 0,
                            (K::Southeast, _) => dc + dr >= 0,
                            (K::Southwest, _) => dr - dc >= 0,
                            (K::Up | K::Down, Some(Along::EastWest)) => dr == 0,
                            (K::Up | K::Down, Some(Along::NorthSouth)) => dc == 0,
                            (K::Up | K::Down, Some(Along::NorthwestSoutheast)) => dr == dc,
                            (K::Up | K::Down, Some(Along::NortheastSouthwest)) => dr == -dc,
                            (K::Up | K::Down, None) => {
                                let (r1, r2, c1, c2) = square.unwrap_or((0, -1, 0, -1));
                                (r1..=r2).contains(&r) && (c1..=c2).contains(&c)
                            }
                            (K::Left | K::Right, _) => {
                                return Err(format!(
                                    "`{name}` is an array operator; a matrix takes north, south, \
                                     east, west, northeast, northwest, southeast, southwest, up \
                                     or down"
                                ));
                            }
                        });
                    }
                }
                out
            }
            _ => {
                return Err(
                    "operators need electrodes of kind \"array\" or \"matrix\"; list this \
                     layout's voltages instead"
                        .into(),
                );
            }
        };
        let e = op.magnitude;
        let sign = if op.kind == K::Down { -1.0 } else { 1.0 };
        let n_cathodes = cathodic.iter().filter(|c| **c).count();
        if n_cathodes == 0 || n_cathodes == cathodic.len() {
            return Err(format!(
                "`{name}` at electrode {} puts every electrode at the same potential (no \
                 current): place it further inside the layout",
                self.plates()
                    .get(anchor)
                    .map_or(String::new(), |p| p.label.clone())
            ));
        }
        Ok(cathodic
            .into_iter()
            .map(|c| if c { -sign * e } else { sign * e })
            .collect())
    }
}

/// The `width` indices centred on `centre` (one more after it than before for an even width)
/// inside 0..n, `(n, clip)`: cut at the edges with `clip`, else an error naming the layout's
/// `what` (e.g. "strips 1..") and its count.
fn centred(
    centre: i64,
    width: u32,
    (n, clip): (i64, bool),
    name: &str,
    what: &str,
) -> Result<(i64, i64), String> {
    let lo = centre - (i64::from(width) - 1) / 2;
    let hi = lo + i64::from(width) - 1;
    if lo >= 0 && hi < n {
        return Ok((lo, hi));
    }
    if clip {
        return Ok((lo.max(0), hi.min(n - 1)));
    }
    Err(format!(
        "the `{name}` region spans {} to {}, past the layout's {what}{n}: place it further \
         inside or make `width` smaller",
        lo + 1,
        hi + 1
    ))
}

impl super::schema::Design {
    /// The gel's centre in plan as placed: the floor placement's `center`, or a held gel's
    /// frame origin.
    pub fn gel_plan_center(&self) -> [f64; 2] {
        match &self.gel.placement {
            super::schema::Placement::Floor(f) => f.center,
            super::schema::Placement::Held(h) => [h.origin[0], h.origin[1]],
        }
    }
}

impl Step {
    /// The step's electrode potentials, V, in plate order (`None`: floating), from its
    /// `voltages` and `default` or its operator; an operator at `"gel"` is placed at the
    /// electrode nearest `gel_xy` (the gel's centre in plan) and cut at the layout's edges.
    pub fn potentials(
        &self,
        electrodes: &Electrodes,
        gel_xy: [f64; 2],
    ) -> Result<Vec<Option<f64>>, String> {
        if let Some(op) = &self.operator {
            let (anchor, clip) = electrodes.place(op, gel_xy).map_err(|(_, e)| e)?;
            return Ok(electrodes
                .operator_potentials(op, anchor, clip)?
                .into_iter()
                .map(Some)
                .collect());
        }
        let base = match self.default {
            Level::Volts(v) => Some(v),
            Level::Float => None,
        };
        let mut v = vec![base; electrodes.plates().len()];
        for (key, volts) in &self.voltages {
            v[electrodes.index_of(key)?] = Some(*volts);
        }
        Ok(v)
    }
}
