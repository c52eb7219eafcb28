//! Electrode layouts as the field solvers see them: thin rectangular plates and upright
//! cylinders with labels, the solution's conductivity, per-electrode voltage patterns and the
//! discretisation settings.

use nalgebra::{Point3, Vector3};

use super::FieldError;

/// Platinum plates in the book are 0.2 mm thick (docs/physics.md §4.1).
pub const DEFAULT_THICKNESS: f64 = 0.2;
/// 0.6 S/m, typical of 0.03 M sodium sulphate (docs/physics.md §2.1); a default to calibrate.
pub const DEFAULT_CONDUCTIVITY: f64 = 6e-4;

/// A thin rectangular plate: the box `center ± s·half_u ± t·half_v ± r·normal·thickness/2`.
#[derive(Debug, Clone, PartialEq)]
pub struct Plate {
    pub center: Point3<f64>,
    /// In-plane half extent, mm (a vector from the centre to the middle of one edge).
    pub half_u: Vector3<f64>,
    /// The other in-plane half extent, mm; must be perpendicular to `half_u`.
    pub half_v: Vector3<f64>,
    /// Plate thickness, mm.
    pub thickness: f64,
}

impl Plate {
    /// An axis-aligned plate of size `a × b` in the plane perpendicular to `normal_axis`
    /// (0 = x, 1 = y, 2 = z); `a` runs along the first remaining axis in x, y, z order.
    pub fn axis_aligned(center: Point3<f64>, size: [f64; 2], normal_axis: usize) -> Plate {
        let (iu, iv) = match normal_axis {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        };
        let mut half_u = Vector3::zeros();
        let mut half_v = Vector3::zeros();
        half_u[iu] = size[0] / 2.0;
        half_v[iv] = size[1] / 2.0;
        Plate {
            center,
            half_u,
            half_v,
            thickness: DEFAULT_THICKNESS,
        }
    }

    /// Unit normal `half_u × half_v`.
    pub fn normal(&self) -> Vector3<f64> {
        self.half_u.cross(&self.half_v).normalize()
    }

    /// The box's three half-extent vectors.
    pub fn half_axes(&self) -> [Vector3<f64>; 3] {
        [
            self.half_u,
            self.half_v,
            self.normal() * (self.thickness / 2.0),
        ]
    }

    /// The box's eight corners, sign pattern (±u, ±v, ±n) in binary order.
    pub fn corners(&self) -> Vec<Point3<f64>> {
        let h = self.half_axes();
        let mut corners = Vec::with_capacity(8);
        for a in [-1.0, 1.0] {
            for b in [-1.0, 1.0] {
                for c in [-1.0, 1.0] {
                    corners.push(self.center + h[0] * a + h[1] * b + h[2] * c);
                }
            }
        }
        corners
    }

    /// True strictly inside the plate's box. Points on the faces count as outside, so the
    /// boundary condition can be checked on the surface.
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        let d = p - self.center;
        self.half_axes().iter().all(|h| {
            let len2 = h.norm_squared();
            (d.dot(h)).abs() < len2 * (1.0 - 1e-9)
        })
    }

    fn validate(&self, label: &str) -> Result<(), FieldError> {
        let bad = |reason: &str| FieldError::BadElectrode {
            label: label.to_string(),
            reason: reason.to_string(),
        };
        let finite = self.center.coords.iter().all(|c| c.is_finite())
            && self.half_u.iter().all(|c| c.is_finite())
            && self.half_v.iter().all(|c| c.is_finite())
            && self.thickness.is_finite();
        if !finite {
            return Err(bad("non-finite centre, size or thickness"));
        }
        let (u, v) = (self.half_u.norm(), self.half_v.norm());
        if u <= 0.0 || v <= 0.0 {
            return Err(bad(&format!("zero size ({} × {} mm)", 2.0 * u, 2.0 * v)));
        }
        if self.thickness <= 0.0 {
            return Err(bad(&format!(
                "thickness must be positive, got {} mm",
                self.thickness
            )));
        }
        if self.half_u.dot(&self.half_v).abs() > 1e-9 * u * v {
            return Err(bad("the two in-plane extents are not perpendicular"));
        }
        Ok(())
    }

    /// Separating-axis test for two boxes; touching faces do not overlap.
    fn overlaps(&self, other: &Plate) -> bool {
        let a = self.half_axes();
        let b = other.half_axes();
        let d = other.center - self.center;
        let mut axes: Vec<Vector3<f64>> = Vec::with_capacity(15);
        axes.extend(a.iter().map(|h| h.normalize()));
        axes.extend(b.iter().map(|h| h.normalize()));
        for ha in &a {
            for hb in &b {
                let c = ha.cross(hb);
                if c.norm() > 1e-12 * ha.norm() * hb.norm() {
                    axes.push(c.normalize());
                }
            }
        }
        axes.iter().all(|ax| {
            let ra: f64 = a.iter().map(|h| h.dot(ax).abs()).sum();
            let rb: f64 = b.iter().map(|h| h.dot(ax).abs()).sum();
            d.dot(ax).abs() < (ra + rb) * (1.0 - 1e-9)
        })
    }
}

/// An upright (z-axis) solid cylinder: the sea anemone's carbon rod (docs/physics.md §5.1) standing on
/// `base`, the centre of its bottom face. Upright only, because the design format has no other.
#[derive(Debug, Clone, PartialEq)]
pub struct Cylinder {
    pub base: Point3<f64>,
    /// mm.
    pub radius: f64,
    /// mm, from `base` upward.
    pub height: f64,
}

impl Cylinder {
    pub fn top(&self) -> f64 {
        self.base.z + self.height
    }

    /// True strictly inside; the surface counts as outside, as for plates.
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        let tol = 1.0 - 1e-9;
        let r = (p.x - self.base.x).hypot(p.y - self.base.y);
        let mid = self.base.z + 0.5 * self.height;
        r < self.radius * tol && (p.z - mid).abs() < 0.5 * self.height * tol
    }

    fn validate(&self, label: &str) -> Result<(), FieldError> {
        let bad = |reason: String| FieldError::BadElectrode {
            label: label.to_string(),
            reason,
        };
        if !(self.base.coords.iter().all(|c| c.is_finite())
            && self.radius.is_finite()
            && self.height.is_finite())
        {
            return Err(bad("non-finite base, radius or height".into()));
        }
        if self.radius <= 0.0 || self.height <= 0.0 {
            return Err(bad(format!(
                "cylinder radius and height must be positive, got {} and {} mm",
                self.radius, self.height
            )));
        }
        Ok(())
    }

    /// Two upright cylinders overlap when their z ranges and their discs do (touching: no).
    fn overlaps_cylinder(&self, o: &Cylinder) -> bool {
        let tol = 1.0 - 1e-9;
        let z = self.base.z.max(o.base.z) < self.top().min(o.top()) - 1e-9 * self.height;
        let d = (self.base.x - o.base.x).hypot(self.base.y - o.base.y);
        z && d < (self.radius + o.radius) * tol
    }

    /// Whether the cylinder and a plate's box share volume: the part of the box within the
    /// cylinder's z range, projected on the floor, is a convex polygon; they overlap when it
    /// comes nearer the axis than the radius. Touching does not count.
    fn overlaps_plate(&self, plate: &Plate) -> bool {
        let (z0, z1) = (self.base.z, self.top());
        let h = plate.half_axes();
        let corners = plate.corners();
        // The slab cut of the box: corners inside it and box edges crossing its two planes.
        let eps = 1e-9 * self.height;
        let mut pts: Vec<(f64, f64)> = Vec::new();
        for (i, a) in corners.iter().enumerate() {
            if a.z > z0 - eps && a.z < z1 + eps {
                pts.push((a.x, a.y));
            }
            for b in &corners[i + 1..] {
                let diff = b - a;
                let is_edge = h.iter().filter(|hk| diff.dot(hk).abs() > 1e-12).count() == 1;
                if !is_edge {
                    continue;
                }
                for zc in [z0, z1] {
                    if (a.z - zc) * (b.z - zc) < 0.0 {
                        let t = (zc - a.z) / (b.z - a.z);
                        let q = a + diff * t;
                        pts.push((q.x, q.y));
                    }
                }
            }
        }
        // Does the box reach into the open slab at all (not just touch a cap)?
        let (blo, bhi) = corners
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |acc, c| {
                (acc.0.min(c.z), acc.1.max(c.z))
            });
        if pts.is_empty() || bhi <= z0 + eps || blo >= z1 - eps {
            return false;
        }
        let (cx, cy) = (self.base.x, self.base.y);
        convex_distance(&mut pts, (cx, cy)) < self.radius * (1.0 - 1e-9)
    }
}

/// Distance from `q` to the convex hull of `pts` (0 inside); `pts` is reordered.
fn convex_distance(pts: &mut [(f64, f64)], q: (f64, f64)) -> f64 {
    let n = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |acc, p| (acc.0 + p.0 / n, acc.1 + p.1 / n));
    pts.sort_by(|a, b| {
        (a.1 - my)
            .atan2(a.0 - mx)
            .total_cmp(&(b.1 - my).atan2(b.0 - mx))
    });
    let seg = |a: (f64, f64), b: (f64, f64)| {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let l2 = dx * dx + dy * dy;
        let t = if l2 > 0.0 {
            (((q.0 - a.0) * dx + (q.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (q.0 - a.0 - t * dx).hypot(q.1 - a.1 - t * dy)
    };
    let m = pts.len();
    let mut inside = m >= 3;
    let mut best = f64::INFINITY;
    for k in 0..m {
        let (a, b) = (pts[k], pts[(k + 1) % m]);
        let cross = (b.0 - a.0) * (q.1 - a.1) - (b.1 - a.1) * (q.0 - a.0);
        // Counter-clockwise order: q is inside when on the left of (or on) every edge.
        if cross < 0.0 {
            inside = false;
        }
        best = best.min(seg(a, b));
    }
    if inside { 0.0 } else { best }
}

/// One electrode's shape.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    Plate(Plate),
    Cylinder(Cylinder),
}

impl Shape {
    fn validate(&self, label: &str) -> Result<(), FieldError> {
        match self {
            Shape::Plate(p) => p.validate(label),
            Shape::Cylinder(c) => c.validate(label),
        }
    }

    fn overlaps(&self, other: &Shape) -> bool {
        match (self, other) {
            (Shape::Plate(a), Shape::Plate(b)) => a.overlaps(b),
            (Shape::Cylinder(c), Shape::Plate(p)) | (Shape::Plate(p), Shape::Cylinder(c)) => {
                c.overlaps_plate(p)
            }
            (Shape::Cylinder(a), Shape::Cylinder(b)) => a.overlaps_cylinder(b),
        }
    }

    /// Lowest and highest z of the shape, mm.
    pub fn z_range(&self) -> (f64, f64) {
        match self {
            Shape::Plate(p) => {
                let half_z: f64 = p.half_axes().iter().map(|h| h.z.abs()).sum();
                (p.center.z - half_z, p.center.z + half_z)
            }
            Shape::Cylinder(c) => (c.base.z, c.top()),
        }
    }
}

/// A labelled electrode.
#[derive(Debug, Clone, PartialEq)]
pub struct Electrode {
    /// The name users know it by: "1", "E23", "upper".
    pub label: String,
    pub shape: Shape,
}

impl Electrode {
    pub fn plate(label: impl Into<String>, plate: Plate) -> Electrode {
        Electrode {
            label: label.into(),
            shape: Shape::Plate(plate),
        }
    }

    pub fn cylinder(label: impl Into<String>, cylinder: Cylinder) -> Electrode {
        Electrode {
            label: label.into(),
            shape: Shape::Cylinder(cylinder),
        }
    }

    /// The plate, when the electrode is one.
    pub fn as_plate(&self) -> Option<&Plate> {
        match &self.shape {
            Shape::Plate(p) => Some(p),
            Shape::Cylinder(_) => None,
        }
    }

    pub fn contains(&self, p: &Point3<f64>) -> bool {
        match &self.shape {
            Shape::Plate(pl) => pl.contains(p),
            Shape::Cylinder(c) => c.contains(p),
        }
    }
}

/// The electrodes and the solution they sit in.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub electrodes: Vec<Electrode>,
    /// Solution conductivity, S/mm.
    pub conductivity: f64,
}

impl Layout {
    pub fn new(electrodes: Vec<Electrode>) -> Layout {
        Layout {
            electrodes,
            conductivity: DEFAULT_CONDUCTIVITY,
        }
    }

    /// Rejects empty layouts, degenerate plates and cylinders, overlaps and bad conductivity.
    pub fn validate(&self) -> Result<(), FieldError> {
        if self.electrodes.is_empty() {
            return Err(FieldError::EmptyLayout);
        }
        if !(self.conductivity.is_finite() && self.conductivity > 0.0) {
            return Err(FieldError::BadConductivity(self.conductivity));
        }
        for e in &self.electrodes {
            e.shape.validate(&e.label)?;
        }
        for (i, a) in self.electrodes.iter().enumerate() {
            for b in &self.electrodes[i + 1..] {
                if a.label == b.label {
                    return Err(FieldError::BadElectrode {
                        label: a.label.clone(),
                        reason: "label used twice".into(),
                    });
                }
                if a.shape.overlaps(&b.shape) {
                    return Err(FieldError::Overlap {
                        a: a.label.clone(),
                        b: b.label.clone(),
                    });
                }
            }
        }
        Ok(())
    }

    /// The electrode containing `p`, if any.
    pub fn electrode_containing(&self, p: &Point3<f64>) -> Option<usize> {
        self.electrodes.iter().position(|e| e.contains(p))
    }

    /// The index of the electrode with this label.
    pub fn index_of(&self, label: &str) -> Option<usize> {
        self.electrodes.iter().position(|e| e.label == label)
    }
}

/// What one electrode does in a voltage pattern.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Potential {
    /// Held at this voltage, V (relative: only differences matter).
    Fixed(f64),
    /// Disconnected: unknown potential, zero net charge.
    Floating,
}

/// The charge basis on the plates in 3-D: the design file's `[field] basis`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlateBasis {
    /// Each plate's charge is a combination of one finely meshed isolated plate's responses to
    /// polynomial excitations ([`super::Macro3d`], `field::macro_basis`): within 1 % of |V|
    /// everywhere on the plates (VALIDATION.md, "3-D macro basis"). Plates only; its mesh is
    /// its own ([`super::macro_basis::MacroMesh`]), none of the patch settings apply. A
    /// design's default for 3-D layouts of plates.
    Macro,
    /// Patches on both faces and the rims of every plate ([`super::Csm3d`]); those along a
    /// plate edge take their across-edge shape from a 2-D cross-section of the plate solved
    /// once per plate size (face density by distance from the edge, rim density across the
    /// thickness; one-layer rims, thicker ones the analytic profiles), plate-corner patches a
    /// corner factor (r/(r + r_c))^0.2966 (VALIDATION.md, "3-D edge wrap"). Cylinder
    /// electrodes take point charges beside them. A design's default with a cylinder electrode
    /// or a patch setting; [`Discretisation::default`]'s, the patches' own.
    EdgeWrap,
}

/// The range one discretisation setting must lie in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// Finite and > 0.
    Positive,
    /// Finite and at least this.
    AtLeast(f64),
    /// Finite and between the two, both included.
    Within(f64, f64),
    /// A count between the two, both included.
    Count(u32, u32),
}

/// The bound of one discretisation setting, defined once: [`Discretisation::validate`] checks
/// it, and a design's pre-flight (`field::preflight`) reports it at the `[field]` key of the
/// same name.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    /// The setting's `[field]` key (the 2-D `corner_levels` and the 3-D `far_ratio` have none).
    pub key: &'static str,
    pub range: Range,
    /// What the value is measured in, for messages ("mm", "cell widths"; "" unitless).
    pub unit: &'static str,
}

impl Bound {
    /// Why `v` is outside the range (a message naming the key), or `None`.
    pub fn violation(&self, v: f64) -> Option<String> {
        let key = self.key;
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        let got = crate::num::num(v);
        match self.range {
            Range::Positive => {
                (!(v.is_finite() && v > 0.0)).then(|| format!("{key} must be positive, got {got}"))
            }
            Range::AtLeast(lo) => (!(v.is_finite() && v >= lo)).then(|| {
                format!(
                    "{key} must be at least {}{unit}, got {got}",
                    crate::num::num(lo)
                )
            }),
            Range::Within(lo, hi) => (!(v.is_finite() && (lo..=hi).contains(&v))).then(|| {
                format!(
                    "{key} must be between {} and {}{unit}, got {got}",
                    crate::num::num(lo),
                    crate::num::num(hi)
                )
            }),
            Range::Count(min, max) => (!(f64::from(min)..=f64::from(max)).contains(&v))
                .then(|| format!("{key} must be between {min} and {max}, got {got}")),
        }
    }
}

/// Discretisation of the charge simulations.
///
/// 2-D defaults are the book's (docs/physics.md §4.2: spacing 0.1, set-back 0.12, read as mm) plus five
/// halvings of the spacing toward every corner; with them the potential between contour points
/// stays within 1 % of the largest applied voltage (VALIDATION.md).
///
/// 3-D defaults are chosen for the speed budget (the 4 × 4 matrix factorised in under 50 ms,
/// 1,000 points in under 2 ms): 5 mm patches on both faces and one layer of rim patches, 256
/// unknowns for the matrix, with the edge-wrap basis. The current density 14–15 mm below is
/// then within ~1 % of a converged run. On the plates the boundary error is 0.9 % of |V| on
/// the face interiors and up to 3.2 % on the edge lines, rims and plate corners: the issue's
/// 1 % is not met there (VALIDATION.md); the macro basis ([`PlateBasis::Macro`]) meets it.
///
/// Every numeric setting's bound is one of the associated [`Bound`]s below.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Discretisation {
    /// 3-D: the charge basis on the plates. [`super::Csm3d::plates`] builds the edge-wrap
    /// patches and refuses the macro basis, which is [`super::Macro3d::macro_plates`];
    /// `DesignField::three_d` takes the solver the basis names.
    pub basis: PlateBasis,
    /// 2-D: contour point spacing along every edge of a strip's cross-section, mm.
    pub spacing: f64,
    /// 2-D: set-back of each line charge behind its contour point, as a ratio of the local
    /// spacing (the design's `setback`).
    pub setback_ratio: f64,
    /// 2-D: the spacing halves this many times toward every corner of a cross-section.
    pub corner_levels: u32,
    /// 3-D patches: largest patch side, mm.
    pub patch_size: f64,
    /// 3-D patches: the patch size halves this many times toward every plate edge.
    pub edge_levels: u32,
    /// 3-D patches: layers of patches across each plate's side faces (its thickness); 0 = none.
    pub rim_layers: u32,
    /// 3-D patches: beyond this many patch diagonals a patch acts as a point charge at its
    /// centre.
    pub far_ratio: f64,
    /// 3-D: point charges around a cylinder electrode's circumference at the nominal contour
    /// spacing h = 2πr/n, kept along the side and on the end caps; a cylinder needing more
    /// than [`MAX_CYLINDER_UNKNOWNS`] charges is meshed coarser. With the defaults (24, set-back
    /// 0.6, two levels) the anemone's rod (r 2.5, 10 mm high, 1,273 charges in free space) meets
    /// its voltage within 0.66 % of |V| on the side and 0.42 % on the caps, 3.2 % on the rims
    /// (VALIDATION.md, "3-D cylinder electrodes").
    pub cylinder_points: u32,
    /// 3-D: a cylinder's charges sit this × their cell's width behind their contour points (at
    /// most 0.7 r on the side, 0.45 of the height on a cap). The plates' 2-D 1.2 does worse
    /// here (1.0: 2.2 % on the side, 2.0 % on the caps), and near 0.5 the side's and the cap's
    /// charges next to a rim coincide.
    pub cylinder_setback: f64,
    /// 3-D: a cylinder's rows and cap rings narrow this many times toward its rims, where the
    /// charge density is singular; each halving takes the rim error down by only ~0.63 (the
    /// 90° edge's d^(-1/3) density): 8.0, 5.1, 3.2, 2.0 % for 0–3 levels at 24 points round.
    pub cylinder_levels: u32,
}

/// Most point charges one cylinder electrode gets (its spacing grows to stay within).
pub const MAX_CYLINDER_UNKNOWNS: usize = 3000;

impl Default for Discretisation {
    fn default() -> Self {
        Discretisation {
            basis: PlateBasis::EdgeWrap,
            spacing: 0.1,
            setback_ratio: 1.2,
            corner_levels: 5,
            patch_size: 5.0,
            edge_levels: 0,
            rim_layers: 1,
            far_ratio: 4.0,
            cylinder_points: 24,
            cylinder_setback: 0.6,
            cylinder_levels: 2,
        }
    }
}

impl Discretisation {
    /// `spacing`, mm.
    pub const SPACING: Bound = Bound {
        key: "spacing",
        range: Range::Positive,
        unit: "mm",
    };
    /// `setback_ratio`, the design's `setback`.
    pub const SETBACK: Bound = Bound {
        key: "setback",
        range: Range::Positive,
        unit: "",
    };
    /// `corner_levels`: each level adds two contour points per cross-section edge.
    pub const CORNER_LEVELS: Bound = Bound {
        key: "corner_levels",
        range: Range::Count(0, 8),
        unit: "",
    };
    /// `patch_size`, mm (a design's pre-flight also keeps it within the largest plate side).
    pub const PATCH_SIZE: Bound = Bound {
        key: "patch_size",
        range: Range::Positive,
        unit: "mm",
    };
    /// `edge_levels`: each level adds a ring of patches along every plate edge, and beyond 4
    /// the unknowns outgrow any useful set-up time.
    pub const EDGE_LEVELS: Bound = Bound {
        key: "edge_levels",
        range: Range::Count(0, 4),
        unit: "",
    };
    /// `rim_layers`: as `edge_levels`, at most 4.
    pub const RIM_LAYERS: Bound = Bound {
        key: "rim_layers",
        range: Range::Count(0, 4),
        unit: "",
    };
    /// `far_ratio`, patch diagonals: closer than 2 the point charge is off by several per cent.
    pub const FAR_RATIO: Bound = Bound {
        key: "far_ratio",
        range: Range::AtLeast(2.0),
        unit: "patch diagonals",
    };
    /// `cylinder_points`, round the circumference.
    pub const CYLINDER_POINTS: Bound = Bound {
        key: "cylinder_points",
        range: Range::Count(8, 512),
        unit: "",
    };
    /// `cylinder_setback`, cell widths: at 0 the charges would sit on their contour points.
    pub const CYLINDER_SETBACK: Bound = Bound {
        key: "cylinder_setback",
        range: Range::Within(0.05, 3.0),
        unit: "cell widths",
    };
    /// `cylinder_levels`.
    pub const CYLINDER_LEVELS: Bound = Bound {
        key: "cylinder_levels",
        range: Range::Count(0, 5),
        unit: "",
    };

    /// Every numeric setting with its bound.
    pub fn settings(&self) -> [(Bound, f64); 10] {
        [
            (Self::SPACING, self.spacing),
            (Self::SETBACK, self.setback_ratio),
            (Self::CORNER_LEVELS, f64::from(self.corner_levels)),
            (Self::PATCH_SIZE, self.patch_size),
            (Self::EDGE_LEVELS, f64::from(self.edge_levels)),
            (Self::RIM_LAYERS, f64::from(self.rim_layers)),
            (Self::FAR_RATIO, self.far_ratio),
            (Self::CYLINDER_POINTS, f64::from(self.cylinder_points)),
            (Self::CYLINDER_SETBACK, self.cylinder_setback),
            (Self::CYLINDER_LEVELS, f64::from(self.cylinder_levels)),
        ]
    }

    /// The first setting outside its bound, if any.
    pub fn validate(&self) -> Result<(), FieldError> {
        match self.settings().iter().find_map(|(b, v)| b.violation(*v)) {
            Some(why) => Err(FieldError::BadDiscretisation(why)),
            None => Ok(()),
        }
    }
}

impl Plate {
    /// Like [`Plate::contains`] for an infinitely long strip along `axis` (2-D model).
    pub fn contains_ignoring(&self, p: &Point3<f64>, axis: &Vector3<f64>) -> bool {
        let mut d = p - self.center;
        d -= axis * d.dot(axis);
        self.half_axes().iter().all(|h| {
            let len2 = h.norm_squared();
            if h.cross(axis).norm() < 1e-9 * h.norm() {
                return true;
            }
            (d.dot(h)).abs() < len2 * (1.0 - 1e-9)
        })
    }
}
