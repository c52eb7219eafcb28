//! The cavity: the gel's swollen shape shrunk to mold scale, with the sampling that follows its
//! faces.
//!
//! The gel swells from mold to solution by `swelling = [sx, sy, sz]` (docs/physics.md §5.2: 1.4 by default,
//! per axis when thickness swells more), so the cavity is the gel with x, y and z divided by
//! those factors. Open molds need the gel's flat face on top; when that is the gel's bottom, the
//! gel is turned over by a rotation of 180° about x — a rotation, never a mirror, or a chiral
//! outline would come out mirrored.
//!
//! Sampling: flat and linear faces need no interior points (any triangulation interpolates them
//! exactly). Wave faces get lines across their axis at `surface_resolution` or finer, a whole
//! even number per period so ridge tops and ditch bottoms are sampled exactly; tables get lines
//! at their breakpoints; radial laws a square lattice. The region boundary is split where those
//! lines cross it, so the walls follow the faces too.

use geo::MultiPolygon;

use super::MoldError;
use crate::design::Axis;
use crate::geometry::{Faces, GelShape, ThicknessLaw, interpolate};

/// Coarse lattice spacing along an axis the faces do not vary along, mm (mold scale). Only
/// there to keep triangles near-regular when the other axis is refined.
const COARSE: f64 = 1.0;
/// Most cells of the sampling grid (lines across x times lines across y): ~2 kB each while the
/// mold is built, so 1e6 is ~2 GB (wave-plate-c at 0.01 mm is 8.6e5).
const MAX_CELLS: f64 = 1e6;

/// The cavity at mold scale. Coordinates are mold coordinates: x and y in plan, z up.
#[derive(Debug, Clone)]
pub struct Cavity {
    pub shape: GelShape,
    pub swelling: [f64; 3],
    /// Turned over (180° about x) so that the gel's bottom face is on top.
    pub flipped: bool,
    /// Outline rings at mold scale (exterior and holes of every piece), cleaned, not closed.
    pub rings: Vec<Vec<[f64; 2]>>,
    /// Sampling lines (interior to the bounds), sorted, mold coordinates.
    pub lines_x: Vec<f64>,
    pub lines_y: Vec<f64>,
    /// Sampling lines at slope breaks of a thickness table, [x lines, y lines]: the
    /// triangulation keeps edges along them so no triangle straddles a kink.
    pub breaks: [Vec<f64>; 2],
    pub min: [f64; 2],
    pub max: [f64; 2],
}

/// Which gel faces are flat (top, bottom).
pub fn flat_faces(shape: &GelShape) -> (bool, bool) {
    match &shape.faces {
        Faces::Symmetric(ThicknessLaw::Uniform(_)) => (true, true),
        Faces::Symmetric(ThicknessLaw::Table { points, .. }) => {
            let flat = points.windows(2).all(|w| w[0][1] == w[1][1]);
            (flat, flat)
        }
        Faces::Wave { top, bottom, .. } => (top.is_none(), bottom.is_none()),
    }
}

impl Cavity {
    pub fn new(
        shape: &GelShape,
        swelling: [f64; 3],
        flipped: bool,
        resolution: f64,
    ) -> Result<Cavity, MoldError> {
        for (k, s) in swelling.iter().enumerate() {
            if !(s.is_finite() && *s > 0.0) {
                return Err(MoldError::Input(format!(
                    "swelling factor {k} must be a positive number, got {}",
                    crate::num::num(*s)
                )));
            }
        }
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(MoldError::Input(format!(
                "surface_resolution must be positive, got {}",
                crate::num::num(resolution)
            )));
        }
        let ysign = if flipped { -1.0 } else { 1.0 };
        let to_mold = |x: f64, y: f64| [x / swelling[0], ysign * y / swelling[1]];
        let rings = rings_of(&shape.region, to_mold);
        let (glo, ghi) = shape.bounds();
        let (gel_lines, gel_breaks) = sampling_lines(shape, resolution, swelling)?;
        let breaks_x: Vec<f64> = gel_breaks[0].iter().map(|x| x / swelling[0]).collect();
        let breaks_y: Vec<f64> = gel_breaks[1]
            .iter()
            .map(|y| ysign * y / swelling[1])
            .collect();
        // Breakpoints must be the very same numbers as their sampling lines.
        let mut lines_x: Vec<f64> = gel_lines[0].iter().map(|x| x / swelling[0]).collect();
        let mut lines_y: Vec<f64> = gel_lines[1]
            .iter()
            .map(|y| ysign * y / swelling[1])
            .collect();
        lines_x.sort_by(f64::total_cmp);
        lines_y.sort_by(f64::total_cmp);
        let a = to_mold(glo[0], glo[1]);
        let b = to_mold(ghi[0], ghi[1]);
        Ok(Cavity {
            shape: shape.clone(),
            swelling,
            flipped,
            rings,
            lines_x,
            lines_y,
            breaks: [breaks_x, breaks_y],
            min: [a[0].min(b[0]), a[1].min(b[1])],
            max: [a[0].max(b[0]), a[1].max(b[1])],
        })
    }

    /// Gel-frame (swollen) coordinates of mold point (x, y).
    pub fn gel_xy(&self, x: f64, y: f64) -> (f64, f64) {
        let ysign = if self.flipped { -1.0 } else { 1.0 };
        (x * self.swelling[0], ysign * y * self.swelling[1])
    }

    /// The cavity's floor (the gel's bottom face, or its top face when flipped), mold scale.
    pub fn bottom(&self, x: f64, y: f64) -> f64 {
        let (gx, gy) = self.gel_xy(x, y);
        if self.flipped {
            -self.shape.z_top(gx, gy) / self.swelling[2]
        } else {
            self.shape.z_bottom(gx, gy) / self.swelling[2]
        }
    }

    /// The cavity's ceiling, mold scale.
    pub fn top(&self, x: f64, y: f64) -> f64 {
        let (gx, gy) = self.gel_xy(x, y);
        if self.flipped {
            -self.shape.z_bottom(gx, gy) / self.swelling[2]
        } else {
            self.shape.z_top(gx, gy) / self.swelling[2]
        }
    }

    /// The outline rings split where sampling lines cross them.
    pub fn loops(&self) -> Vec<Vec<[f64; 2]>> {
        self.rings
            .iter()
            .map(|r| {
                let mut out = Vec::with_capacity(r.len() * 2);
                for k in 0..r.len() {
                    let (a, b) = (r[k], r[(k + 1) % r.len()]);
                    out.push(a);
                    let mut cuts: Vec<(f64, [f64; 2])> = Vec::new();
                    for (axis, lines) in [(0usize, &self.lines_x), (1, &self.lines_y)] {
                        let (lo, hi) = (a[axis].min(b[axis]), a[axis].max(b[axis]));
                        let start = lines.partition_point(|&l| l <= lo);
                        for &l in lines[start..].iter().take_while(|&&l| l < hi) {
                            let t = (l - a[axis]) / (b[axis] - a[axis]);
                            let mut p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
                            // On the line exactly, so lattice and boundary agree.
                            p[axis] = l;
                            cuts.push((t, p));
                        }
                    }
                    cuts.sort_by(|p, q| p.0.total_cmp(&q.0));
                    let mut last = 0.0;
                    for (t, p) in cuts {
                        if t > 1e-9 && t < 1.0 - 1e-9 && t - last > 1e-9 {
                            out.push(p);
                            last = t;
                        }
                    }
                }
                out
            })
            .collect()
    }

    /// Segments along the breakpoint lines inside the outline, between consecutive points of
    /// `points` (split outline and lattice) that lie exactly on them, skipping any that would
    /// cross a loop of `avoid_loops`.
    pub fn break_segments(
        &self,
        points: &[[f64; 2]],
        avoid_loops: &[Vec<[f64; 2]>],
    ) -> Vec<[[f64; 2]; 2]> {
        let mut out = Vec::new();
        for (k, lines) in self.breaks.iter().enumerate() {
            let other = 1 - k;
            for &l in lines {
                let mut on: Vec<[f64; 2]> = points.iter().copied().filter(|p| p[k] == l).collect();
                on.sort_by(|a, b| a[other].total_cmp(&b[other]));
                on.dedup();
                for w in on.windows(2) {
                    let mid = [0.5 * (w[0][0] + w[1][0]), 0.5 * (w[0][1] + w[1][1])];
                    let crosses = avoid_loops.iter().any(|lp| {
                        (0..lp.len())
                            .any(|i| segments_cross(w[0], w[1], lp[i], lp[(i + 1) % lp.len()]))
                    });
                    if self.contains(mid) && self.distance_to_outline(mid) > 1e-9 && !crosses {
                        out.push([w[0], w[1]]);
                    }
                }
            }
        }
        out
    }

    /// Interior sampling points: the lattice of sampling lines, inside the outline and at least
    /// 0.3 lattice steps from `avoid` segments (the split outline and any feature loops).
    pub fn lattice(&self, avoid: &[Vec<[f64; 2]>]) -> Vec<[f64; 2]> {
        if self.lines_x.is_empty() || self.lines_y.is_empty() {
            return Vec::new();
        }
        let step = |l: &[f64], span: f64| {
            l.windows(2)
                .map(|w| w[1] - w[0])
                .fold(span, f64::min)
                .max(1e-6)
        };
        let sx = step(&self.lines_x, self.max[0] - self.min[0]);
        let sy = step(&self.lines_y, self.max[1] - self.min[1]);
        let delta = 0.3 * sx.min(sy);
        let grid = SegmentGrid::new(avoid, self.min, sx.max(sy));
        let mut out = Vec::new();
        for &x in &self.lines_x {
            let mut ys = crossings(&self.rings, 0, x);
            ys.sort_by(f64::total_cmp);
            for &y in &self.lines_y {
                let below = ys.partition_point(|&c| c < y);
                if below % 2 == 1 && grid.clear([x, y], delta) {
                    out.push([x, y]);
                }
            }
        }
        out
    }

    /// The point of the outline farthest from its boundary, and that distance (the radius of
    /// the largest circle that fits), searched on a lattice of about 0.1 mm.
    pub fn deepest(&self) -> ([f64; 2], f64) {
        let span = (self.max[0] - self.min[0]).max(self.max[1] - self.min[1]);
        // At most 1000 steps across: a 10 m plate is searched on a 10 mm lattice, not 0.1 mm.
        let h = (span / 400.0).clamp(0.02, 0.1).max(span / 1000.0);
        if self.rings.is_empty() || !(h.is_finite() && h > 0.0) {
            return ([0.0, 0.0], 0.0);
        }
        let segs: Vec<Vec<[f64; 2]>> = self.rings.clone();
        let grid = SegmentGrid::new(&segs, self.min, 4.0 * h);
        let mut best = (self.rings[0][0], 0.0);
        let nx = ((self.max[0] - self.min[0]) / h).ceil() as usize;
        let ny = ((self.max[1] - self.min[1]) / h).ceil() as usize;
        for i in 0..=nx {
            let x = self.min[0] + i as f64 * h;
            let mut ys = crossings(&self.rings, 0, x);
            ys.sort_by(f64::total_cmp);
            for j in 0..=ny {
                let y = self.min[1] + j as f64 * h;
                if ys.partition_point(|&c| c < y) % 2 == 1 {
                    let d = grid.distance([x, y], &segs);
                    if d > best.1 {
                        best = ([x, y], d);
                    }
                }
            }
        }
        best
    }

    /// Distance from `p` to the outline.
    pub fn distance_to_outline(&self, p: [f64; 2]) -> f64 {
        self.rings
            .iter()
            .flat_map(|r| (0..r.len()).map(move |k| (r[k], r[(k + 1) % r.len()])))
            .map(|(a, b)| segment_distance(p, a, b))
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether mold point `p` is inside the outline.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        crossings(&self.rings, 0, p[0])
            .iter()
            .filter(|&&c| c < p[1])
            .count()
            % 2
            == 1
    }
}

/// Rings of a multipolygon mapped by `f`, without closing points or near-duplicate vertices.
fn rings_of(mp: &MultiPolygon<f64>, f: impl Fn(f64, f64) -> [f64; 2]) -> Vec<Vec<[f64; 2]>> {
    let mut rings = Vec::new();
    for poly in &mp.0 {
        for ring in std::iter::once(poly.exterior()).chain(poly.interiors()) {
            let mut pts: Vec<[f64; 2]> = Vec::new();
            for c in ring.coords() {
                let p = f(c.x, c.y);
                if pts
                    .last()
                    .is_none_or(|q| (q[0] - p[0]).hypot(q[1] - p[1]) > 1e-7)
                {
                    pts.push(p);
                }
            }
            while pts.len() > 1 {
                let (a, b) = (pts[0], pts[pts.len() - 1]);
                if (a[0] - b[0]).hypot(a[1] - b[1]) > 1e-7 {
                    break;
                }
                pts.pop();
            }
            if pts.len() >= 3 {
                rings.push(pts);
            }
        }
    }
    rings
}

/// Where the line `coordinate[axis] = s` crosses the rings: the other coordinate of each
/// crossing (half-open rule, so a vertex on the line counts once).
fn crossings(rings: &[Vec<[f64; 2]>], axis: usize, s: f64) -> Vec<f64> {
    let other = 1 - axis;
    let mut out = Vec::new();
    for r in rings {
        for k in 0..r.len() {
            let (a, b) = (r[k], r[(k + 1) % r.len()]);
            if (a[axis] < s) != (b[axis] < s) {
                let t = (s - a[axis]) / (b[axis] - a[axis]);
                out.push(a[other] + t * (b[other] - a[other]));
            }
        }
    }
    out
}

/// Whether segments ab and cd intersect (touching counts).
fn segments_cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let orient = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
        (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    };
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    d1 * d2 <= 0.0 && d3 * d4 <= 0.0
}

pub fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - t * d[0]).hypot(p[1] - a[1] - t * d[1])
}

type Segment = ([f64; 2], [f64; 2]);

/// Segments of closed loops bucketed on a square grid, for nearness queries.
struct SegmentGrid {
    origin: [f64; 2],
    cell: f64,
    buckets: std::collections::HashMap<(i64, i64), Vec<Segment>>,
}

impl SegmentGrid {
    fn new(loops: &[Vec<[f64; 2]>], origin: [f64; 2], cell: f64) -> SegmentGrid {
        let mut g = SegmentGrid {
            origin,
            cell,
            buckets: Default::default(),
        };
        for l in loops {
            for k in 0..l.len() {
                let (a, b) = (l[k], l[(k + 1) % l.len()]);
                let (i0, j0) = g.cell_of([a[0].min(b[0]), a[1].min(b[1])]);
                let (i1, j1) = g.cell_of([a[0].max(b[0]), a[1].max(b[1])]);
                for i in i0..=i1 {
                    for j in j0..=j1 {
                        g.buckets.entry((i, j)).or_default().push((a, b));
                    }
                }
            }
        }
        g
    }

    fn cell_of(&self, p: [f64; 2]) -> (i64, i64) {
        (
            ((p[0] - self.origin[0]) / self.cell).floor() as i64,
            ((p[1] - self.origin[1]) / self.cell).floor() as i64,
        )
    }

    /// No segment within `delta` (< cell) of `p`.
    fn clear(&self, p: [f64; 2], delta: f64) -> bool {
        let (i, j) = self.cell_of(p);
        for di in -1..=1 {
            for dj in -1..=1 {
                if let Some(segs) = self.buckets.get(&(i + di, j + dj)) {
                    if segs
                        .iter()
                        .any(|(a, b)| segment_distance(p, *a, *b) < delta)
                    {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// Distance to the nearest segment: from the buckets when one is near, else by brute force.
    fn distance(&self, p: [f64; 2], loops: &[Vec<[f64; 2]>]) -> f64 {
        let (i, j) = self.cell_of(p);
        let mut d = f64::INFINITY;
        for di in -1..=1 {
            for dj in -1..=1 {
                if let Some(segs) = self.buckets.get(&(i + di, j + dj)) {
                    for (a, b) in segs {
                        d = d.min(segment_distance(p, *a, *b));
                    }
                }
            }
        }
        if d <= self.cell {
            return d;
        }
        loops
            .iter()
            .flat_map(|r| (0..r.len()).map(move |k| (r[k], r[(k + 1) % r.len()])))
            .map(|(a, b)| segment_distance(p, a, b))
            .fold(f64::INFINITY, f64::min)
    }
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// Sampling lines per axis (x, y) and the breakpoints among them.
type SamplingLines = ([Vec<f64>; 2], [Vec<f64>; 2]);

/// Sampling lines in gel coordinates, [along x, along y], and the breakpoint lines among them.
fn sampling_lines(
    shape: &GelShape,
    resolution: f64,
    swelling: [f64; 3],
) -> Result<SamplingLines, MoldError> {
    let (lo, hi) = shape.bounds();
    let index = |a: Axis| if a == Axis::X { 0 } else { 1 };
    // Per axis: the period multiple lines must respect (wave faces), explicit lines, refined?
    let mut base: [u64; 2] = [0, 0];
    let mut breaks: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    let mut refine = [false, false];
    // Spacing factor over `resolution`: radial laws are linear (or piecewise linear) in r, and
    // their faceting error on a lattice of spacing h is only |dh/dr| h² / (8 r), below 1 µm for
    // the sea anemone's taper at 4× the resolution; waves need the resolution itself.
    let mut coarsen = 1.0;
    match &shape.faces {
        Faces::Symmetric(ThicknessLaw::Uniform(_)) => {}
        Faces::Symmetric(ThicknessLaw::Table { axis, points }) => {
            if *axis == Axis::Radial {
                refine = [true, true];
                coarsen = 4.0;
            } else {
                breaks[index(*axis)] = points.iter().map(|p| p[0]).collect();
            }
        }
        Faces::Wave { top, bottom, .. } => {
            for p in [top, bottom].into_iter().flatten() {
                let k = index(p.axis);
                let n = 2 * u64::from(((hi[k] - lo[k]) / p.period).round().max(1.0) as u32);
                base[k] = if base[k] == 0 {
                    n
                } else {
                    base[k] / gcd(base[k], n) * n
                };
                refine[k] = true;
            }
        }
    }
    let any = refine[0] || refine[1] || !breaks[0].is_empty() || !breaks[1].is_empty();
    // Lines per axis, counted in f64 first so that a tiny resolution is refused before
    // anything is allocated (1e-9 mm asked for 74 GB and aborted).
    let mut count = [1.0f64; 2];
    for k in 0..2 {
        let span = hi[k] - lo[k];
        // Spacing in gel coordinates for `resolution` at mold scale.
        let res = coarsen * resolution * swelling[k];
        count[k] = if refine[k] {
            let b = base[k].max(1) as f64;
            b * (span / (res * b)).ceil().max(1.0)
        } else if any {
            (span / (COARSE * swelling[k])).ceil().max(1.0)
        } else {
            1.0
        };
    }
    let cells = count[0] * count[1];
    if cells.is_nan() || cells > MAX_CELLS {
        return Err(MoldError::design(
            "mold.surface_resolution",
            format!(
                "mold.surface_resolution = {} mm samples the cavity on {:.0} × {:.0} lines, \
                 {cells:.1e} cells (at most {MAX_CELLS:.0e}): increase mold.surface_resolution",
                crate::num::num(resolution),
                crate::num::num(count[0]),
                crate::num::num(count[1])
            ),
        ));
    }
    let mut out: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    for k in 0..2 {
        let span = hi[k] - lo[k];
        let n = count[k] as u64;
        let mut lines: Vec<f64> = (1..n).map(|i| lo[k] + span * i as f64 / n as f64).collect();
        lines.extend(breaks[k].iter().copied());
        lines.retain(|&l| l > lo[k] + 1e-9 && l < hi[k] - 1e-9);
        lines.sort_by(f64::total_cmp);
        lines.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
        out[k] = lines;
        breaks[k].retain(|&l| l > lo[k] + 1e-9 && l < hi[k] - 1e-9);
    }
    Ok((out, breaks))
}

/// The gel's volume (swollen, gel frame), mm³, integrated independently of any mesh: the
/// constant part times the outline's area, and each varying part as ∫ f(s) w(s) ds with w the
/// outline's chord length across the axis (piecewise linear between vertices), by Gauss–Legendre
/// on fine sub-intervals. Radial laws fall back to a fine midpoint rule.
pub fn gel_volume(shape: &GelShape) -> f64 {
    let rings = rings_of(&shape.region, |x, y| [x, y]);
    let area = shape.area();
    match &shape.faces {
        Faces::Symmetric(ThicknessLaw::Uniform(h)) => h * area,
        Faces::Symmetric(ThicknessLaw::Table { axis, points }) => {
            if *axis == Axis::Radial {
                let (lo, hi) = shape.bounds();
                let span = (hi[0] - lo[0]).max(hi[1] - lo[1]);
                shape.volume(span / 1500.0)
            } else {
                let breaks: Vec<f64> = points.iter().map(|p| p[0]).collect();
                integrate_along(&rings, *axis, &breaks, |s| interpolate(points, s))
            }
        }
        Faces::Wave { mean, top, bottom } => {
            let mut v = mean * area;
            for p in [top, bottom].into_iter().flatten() {
                v += integrate_along(&rings, p.axis, &[], |s| p.offset(s - p.start));
            }
            v
        }
    }
}

fn integrate_along(
    rings: &[Vec<[f64; 2]>],
    axis: Axis,
    extra_breaks: &[f64],
    f: impl Fn(f64) -> f64,
) -> f64 {
    let k = if axis == Axis::X { 0 } else { 1 };
    let mut breaks: Vec<f64> = rings.iter().flatten().map(|p| p[k]).collect();
    breaks.extend_from_slice(extra_breaks);
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    let (lo, hi) = (breaks[0], breaks[breaks.len() - 1]);
    let h = (hi - lo) / 8000.0;
    // 4-point Gauss–Legendre nodes and weights on [-1, 1].
    const G: [(f64, f64); 4] = [
        (-0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
        (-0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
        (0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
        (0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
    ];
    let mut total = 0.0;
    for w in breaks.windows(2) {
        let len = w[1] - w[0];
        if len <= 0.0 {
            continue;
        }
        let n = (len / h).ceil().max(1.0) as usize;
        let d = len / n as f64;
        for i in 0..n {
            let mid = w[0] + (i as f64 + 0.5) * d;
            for (x, wt) in G {
                let s = mid + 0.5 * d * x;
                let mut cs = crossings(rings, k, s);
                cs.sort_by(f64::total_cmp);
                let width: f64 = cs
                    .chunks(2)
                    .map(|c| c.get(1).map_or(0.0, |b| b - c[0]))
                    .sum();
                total += 0.5 * d * wt * f(s) * width;
            }
        }
    }
    total
}
