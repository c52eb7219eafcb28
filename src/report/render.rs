//! Pictures of a 3-D body as a surface: its quads projected orthographically from a view
//! (side, top or isometric), filled back to front (the painter's algorithm: no crate draws
//! shaded 3-D polygons into plotters' backends), shaded by how squarely each faces the viewer
//! and coloured by height, adsorption α or surface strain. Filmstrips put several snapshots
//! side by side on one scale; the animation is one frame per snapshot.
//!
//! Every label sits outside the drawing: captions above the panels, the colour bar and the
//! electrode key below. The frame holds the whole body at every time shown, and the
//! electrodes' polarity at each time (from the run's switch log) is drawn under the body in
//! the top view and as a bar along the top edge of the side view.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::plot::{ElectrodeMark, ObstacleMark, register_font};
use crate::geometry::mesh::SurfaceFace;
use crate::sim::{SimResult, Snapshot};

/// Where the body is seen from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// Along the horizontal axis the body spans least: its longer horizontal axis to the right,
    /// z up.
    Side,
    /// From above: x right, y up.
    Top,
    /// From (+x, −y, +z): the three axes at once.
    Iso,
}

impl View {
    pub fn name(self) -> &'static str {
        match self {
            View::Side => "side",
            View::Top => "top",
            View::Iso => "isometric",
        }
    }
}

impl From<crate::design::PictureView> for View {
    fn from(v: crate::design::PictureView) -> View {
        match v {
            crate::design::PictureView::Iso => View::Iso,
            crate::design::PictureView::Side => View::Side,
            crate::design::PictureView::Top => View::Top,
        }
    }
}

impl From<crate::design::PictureColour> for Colouring {
    fn from(c: crate::design::PictureColour) -> Colouring {
        match c {
            crate::design::PictureColour::Height => Colouring::Height,
            crate::design::PictureColour::Alpha => Colouring::Alpha,
            crate::design::PictureColour::Strain => Colouring::Strain,
        }
    }
}

/// What the surface's colour shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colouring {
    /// z, mm.
    Height,
    /// The node's mean adsorption α of the faces around it.
    Alpha,
    /// The active surface strain p_l·α.
    Strain,
}

impl Colouring {
    fn label(self) -> &'static str {
        match self {
            Colouring::Height => "height z [mm]",
            Colouring::Alpha => "adsorption α",
            Colouring::Strain => "surface strain p_l·α",
        }
    }

    fn value_key(self) -> Option<&'static str> {
        match self {
            Colouring::Height => None,
            Colouring::Alpha => Some("alpha"),
            Colouring::Strain => Some("surface_strain"),
        }
    }

    /// Signed quantities take a diverging ramp centred on zero.
    fn diverging(self) -> bool {
        !matches!(self, Colouring::Height)
    }
}

/// The body and what surrounds it, for every picture of one run.
pub struct Scene<'a> {
    pub result: &'a SimResult,
    pub faces: &'a [SurfaceFace],
    pub electrodes: &'a [ElectrodeMark],
    pub obstacles: &'a [ObstacleMark],
}

/// An orthographic camera: screen right, screen up, and the direction toward the viewer.
#[derive(Debug, Clone, Copy)]
struct Camera {
    right: [f64; 3],
    up: [f64; 3],
    toward: [f64; 3],
    /// For the side view: whether it looks along x (the body spans y most).
    along_x: bool,
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    if n > 0.0 { a.map(|c| c / n) } else { a }
}

impl Camera {
    fn new(view: View, snaps: &[&Snapshot]) -> Camera {
        let span = |k: usize| {
            let (lo, hi) = super::min_max(
                snaps
                    .iter()
                    .flat_map(|s| s.points.iter().map(move |p| p[k])),
            );
            hi - lo
        };
        match view {
            View::Side if span(1) > span(0) => Camera {
                right: [0.0, 1.0, 0.0],
                up: [0.0, 0.0, 1.0],
                toward: [1.0, 0.0, 0.0],
                along_x: true,
            },
            View::Side => Camera {
                right: [1.0, 0.0, 0.0],
                up: [0.0, 0.0, 1.0],
                toward: [0.0, -1.0, 0.0],
                along_x: false,
            },
            View::Top => Camera {
                right: [1.0, 0.0, 0.0],
                up: [0.0, 1.0, 0.0],
                toward: [0.0, 0.0, 1.0],
                along_x: false,
            },
            View::Iso => {
                let toward = unit([1.0, -1.0, 1.0]);
                let right = unit(cross([0.0, 0.0, 1.0], toward));
                Camera {
                    right,
                    up: cross(toward, right),
                    toward,
                    along_x: false,
                }
            }
        }
    }

    fn project(&self, p: [f64; 3]) -> (f64, f64) {
        (dot(p, self.right), dot(p, self.up))
    }
}

/// Screen extent of everything a panel shows, mm: the body at every time, the floor's edge
/// under it and the obstacles.
fn extent(cam: &Camera, view: View, snaps: &[&Snapshot], obstacles: &[ObstacleMark]) -> [f64; 4] {
    let mut b = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut grow = |(u, v): (f64, f64)| {
        if u.is_finite() && v.is_finite() {
            b = [b[0].min(u), b[1].max(u), b[2].min(v), b[3].max(v)];
        }
    };
    for s in snaps {
        for p in &s.points {
            grow(cam.project(*p));
        }
    }
    for o in obstacles {
        match view {
            View::Top => o.top.iter().for_each(|p| grow((p[0], p[1]))),
            View::Side => {
                let side = &o.side[usize::from(cam.along_x)];
                side.iter().for_each(|p| grow((p[0], p[1])));
            }
            View::Iso => o.solid.iter().flatten().for_each(|p| grow(cam.project(*p))),
        }
    }
    if b[0] > b[1] {
        return [0.0, 1.0, 0.0, 1.0];
    }
    let pad = 0.06 * (b[1] - b[0]).max(b[3] - b[2]).max(1.0);
    [b[0] - pad, b[1] + pad, b[2] - pad, b[3] + pad]
}

/// Colour of `f` in [0, 1] on a viridis-like ramp (readable in grey scale too).
fn ramp(f: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 5] = [
        (0.00, [68.0, 1.0, 84.0]),
        (0.25, [59.0, 82.0, 139.0]),
        (0.50, [33.0, 145.0, 140.0]),
        (0.75, [94.0, 201.0, 98.0]),
        (1.00, [253.0, 231.0, 37.0]),
    ];
    interpolate(&STOPS, f)
}

/// Colour of `f` in [0, 1] on a blue–white–red ramp (0.5 white: zero).
fn diverging(f: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 3] = [
        (0.0, [40.0, 80.0, 200.0]),
        (0.5, [245.0, 245.0, 245.0]),
        (1.0, [200.0, 40.0, 40.0]),
    ];
    interpolate(&STOPS, f)
}

fn interpolate(stops: &[(f64, [f64; 3])], f: f64) -> RGBColor {
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let k = stops
        .windows(2)
        .position(|w| f <= w[1].0)
        .unwrap_or(stops.len() - 2);
    let ((a, ca), (b, cb)) = (stops[k], stops[k + 1]);
    let u = (f - a) / (b - a);
    let c = |i: usize| (ca[i] + u * (cb[i] - ca[i])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

fn shade(c: RGBColor, light: f64) -> RGBColor {
    let s = |v: u8| (f64::from(v) * light).round().clamp(0.0, 255.0) as u8;
    RGBColor(s(c.0), s(c.1), s(c.2))
}

const ANODE: RGBColor = RGBColor(200, 40, 40);
const CATHODE: RGBColor = RGBColor(40, 70, 210);
const GROUNDED: RGBColor = RGBColor(165, 165, 165);
const FLOATING: RGBColor = RGBColor(235, 150, 40);
const OBSTACLE: RGBColor = RGBColor(110, 110, 110);

fn polarity_colour(v: Option<f64>) -> RGBColor {
    match v {
        Some(v) if v > 0.0 => ANODE,
        Some(v) if v < 0.0 => CATHODE,
        Some(_) => GROUNDED,
        None => FLOATING,
    }
}

/// The colour scale of a picture: the value range over every snapshot shown.
#[derive(Debug, Clone, Copy)]
struct Scale {
    colouring: Colouring,
    lo: f64,
    hi: f64,
}

impl Scale {
    fn new(colouring: Colouring, snaps: &[&Snapshot]) -> Scale {
        let (lo, hi) = super::min_max(snaps.iter().flat_map(|s| node_values(s, colouring)));
        let (lo, hi) = if lo > hi { (0.0, 1.0) } else { (lo, hi) };
        let (lo, hi) = if colouring.diverging() {
            let m = lo.abs().max(hi.abs()).max(1e-12);
            (-m, m)
        } else if hi - lo < 1e-9 {
            (lo - 0.5, hi + 0.5)
        } else {
            (lo, hi)
        };
        Scale { colouring, lo, hi }
    }

    fn colour(&self, v: f64) -> RGBColor {
        let f = (v - self.lo) / (self.hi - self.lo);
        if self.colouring.diverging() {
            diverging(f)
        } else {
            ramp(f)
        }
    }
}

/// The per-node values a colouring shows (heights, or a recorded value; zeros if absent).
fn node_values(s: &Snapshot, colouring: Colouring) -> Vec<f64> {
    match colouring.value_key() {
        None => s.points.iter().map(|p| p[2]).collect(),
        Some(key) => s
            .values
            .get(key)
            .filter(|v| v.len() == s.points.len())
            .cloned()
            .unwrap_or_else(|| vec![0.0; s.points.len()]),
    }
}

/// Pixels per panel side (the longer of its two) and of the spaces around it.
const CAPTION: i32 = 20;
const GAP: i32 = 12;

/// One panel: `snap` from `cam`, in the pixel box at (`x`, `y`) of `size` px, `mm_per_px` and
/// `origin` (the screen mm at the box's bottom-left) shared by every panel of its row.
#[allow(clippy::too_many_arguments)]
fn draw_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    scene: &Scene<'_>,
    snap_index: usize,
    view: View,
    cam: &Camera,
    scale: &Scale,
    (x, y, w, h): (i32, i32, i32, i32),
    (origin, mm_per_px): ([f64; 2], f64),
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Debug| format!("drawing failed: {e:?}");
    let snap = &scene.result.snapshots[snap_index];
    let px = |(u, v): (f64, f64)| -> (i32, i32) {
        (
            x + ((u - origin[0]) / mm_per_px).round() as i32,
            y + h - ((v - origin[1]) / mm_per_px).round() as i32,
        )
    };
    root.draw(&Rectangle::new(
        [(x, y), (x + w, y + h)],
        RGBColor(250, 250, 250).filled(),
    ))
    .map_err(|e| err(&e))?;
    let clip = |(a, b): (i32, i32)| (a.clamp(x, x + w), b.clamp(y, y + h));
    // Under the body: the floor, the electrodes (top view), the obstacles.
    match view {
        View::Top => {
            for e in scene.electrodes {
                let v = e
                    .volts
                    .get(snap_index)
                    .or(e.volts.last())
                    .copied()
                    .flatten();
                let c = polarity_colour(v);
                let (a, b) = (px((e.min[0], e.min[1])), px((e.max[0], e.max[1])));
                let (a, b) = (clip(a), clip(b));
                if a.0 == b.0 || a.1 == b.1 {
                    continue;
                }
                root.draw(&Rectangle::new([a, b], c.mix(0.12).filled()))
                    .map_err(|e| err(&e))?;
                root.draw(&Rectangle::new([a, b], c.stroke_width(2)))
                    .map_err(|e| err(&e))?;
            }
        }
        View::Side => {
            let (_, floor) = px((0.0, 0.0));
            if floor > y && floor < y + h {
                root.draw(&Rectangle::new(
                    [(x, floor), (x + w, y + h)],
                    RGBColor(225, 225, 225).filled(),
                ))
                .map_err(|e| err(&e))?;
            }
            // The electrodes above, edge-on, as a bar along the panel's top: the row of them
            // over the body's centre line (the others would hide it).
            let k = usize::from(cam.along_x);
            let across = 1 - k;
            let centre = snap.points.iter().map(|p| p[across]).sum::<f64>()
                / snap.points.len().max(1) as f64;
            for e in scene.electrodes {
                if !(e.min[across] <= centre && centre <= e.max[across]) {
                    continue;
                }
                let v = e
                    .volts
                    .get(snap_index)
                    .or(e.volts.last())
                    .copied()
                    .flatten();
                let (a, _) = px((e.min[k], 0.0));
                let (b, _) = px((e.max[k], 0.0));
                let (a, b) = (a.clamp(x, x + w), b.clamp(x, x + w));
                if a < b {
                    root.draw(&Rectangle::new(
                        [(a, y), (b, y + 5)],
                        polarity_colour(v).filled(),
                    ))
                    .map_err(|e| err(&e))?;
                }
            }
        }
        View::Iso => {}
    }
    for o in scene.obstacles {
        let outline: Vec<(i32, i32)> = match view {
            View::Top => o.top.iter().map(|p| clip(px((p[0], p[1])))).collect(),
            View::Side => o.side[usize::from(cam.along_x)]
                .iter()
                .map(|p| clip(px((p[0], p[1]))))
                .collect(),
            View::Iso => Vec::new(),
        };
        if outline.len() > 2 {
            root.draw(&Polygon::new(
                outline.clone(),
                RGBColor(200, 200, 200).filled(),
            ))
            .map_err(|e| err(&e))?;
            root.draw(&PathElement::new(outline, OBSTACLE.stroke_width(2)))
                .map_err(|e| err(&e))?;
        }
    }
    // The surface, back to front; in the isometric view the obstacles' surfaces too.
    let values = node_values(snap, scale.colouring);
    let pts = &snap.points;
    let mut quads: Vec<([[f64; 3]; 4], RGBColor)> = scene
        .faces
        .iter()
        .filter(|f| f.nodes.iter().all(|&n| n < pts.len()))
        .map(|f| {
            let mean = f.nodes.iter().map(|&n| values[n]).sum::<f64>() / 4.0;
            (f.nodes.map(|n| pts[n]), scale.colour(mean))
        })
        .collect();
    if view == View::Iso {
        for o in scene.obstacles {
            quads.extend(o.solid.iter().map(|q| (*q, RGBColor(200, 200, 200))));
        }
    }
    let mut order: Vec<(f64, usize)> = quads
        .iter()
        .enumerate()
        .map(|(k, (p, _))| (p.iter().map(|q| dot(*q, cam.toward)).sum(), k))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    for (_, k) in order {
        let (p, base) = quads[k];
        let d1 = [0, 1, 2].map(|c| p[2][c] - p[0][c]);
        let d2 = [0, 1, 2].map(|c| p[3][c] - p[1][c]);
        let normal = unit(cross(d1, d2));
        let light = 0.45 + 0.55 * dot(normal, cam.toward).abs();
        let colour = shade(base, light);
        let poly: Vec<(i32, i32)> = p.iter().map(|q| clip(px(cam.project(*q)))).collect();
        root.draw(&Polygon::new(poly.clone(), colour.filled()))
            .map_err(|e| err(&e))?;
        // The outline in the same colour closes the seams between neighbouring quads.
        let mut ring = poly;
        ring.push(ring[0]);
        root.draw(&PathElement::new(ring, shade(colour, 0.92)))
            .map_err(|e| err(&e))?;
    }
    root.draw(&Rectangle::new(
        [(x, y), (x + w, y + h)],
        RGBColor(180, 180, 180),
    ))
    .map_err(|e| err(&e))?;
    root.draw(&Text::new(
        format!("t = {} s, {}", short_time(snap.time), view.name()),
        (x, y - CAPTION + 3),
        ("sans-serif", 13).into_font(),
    ))
    .map_err(|e| err(&e))?;
    Ok(())
}

fn short_time(t: f64) -> String {
    let r = (t * 10.0).round() / 10.0;
    if (r - r.round()).abs() < 1e-9 {
        format!("{r:.0}")
    } else {
        format!("{r:.1}")
    }
}

/// One row of panels: the pixel size of each and the shared mm per pixel and origin.
struct RowLayout {
    cam: Camera,
    w: i32,
    h: i32,
    origin: [f64; 2],
    mm_per_px: f64,
}

fn row_layout(view: View, snaps: &[&Snapshot], obstacles: &[ObstacleMark], side: i32) -> RowLayout {
    let (cam, ext) = row_extent(view, snaps, obstacles);
    let mm_per_px = (ext[1] - ext[0]).max(ext[3] - ext[2]) / f64::from(side);
    layout_at(cam, ext, mm_per_px, side)
}

/// The camera of a row and the screen extent of what it shows, mm.
fn row_extent(view: View, snaps: &[&Snapshot], obstacles: &[ObstacleMark]) -> (Camera, [f64; 4]) {
    let cam = Camera::new(view, snaps);
    let ext = extent(&cam, view, snaps, obstacles);
    (cam, ext)
}

/// A row's panels at `mm_per_px`: the content's aspect, at least a third of `side` tall.
fn layout_at(cam: Camera, [u0, u1, v0, v1]: [f64; 4], mm_per_px: f64, side: i32) -> RowLayout {
    let (du, dv) = (u1 - u0, v1 - v0);
    let w = (du / mm_per_px).ceil() as i32;
    let h = ((dv / mm_per_px).ceil() as i32).max(side / 3);
    let origin = [u0, v0 - 0.5 * (f64::from(h) * mm_per_px - dv)];
    RowLayout {
        cam,
        w: w.max(1),
        h: h.max(1),
        origin,
        mm_per_px,
    }
}

/// The snapshot of `result` nearest time `t`.
pub fn nearest_snapshot(result: &SimResult, t: f64) -> Option<usize> {
    (0..result.snapshots.len()).min_by(|&a, &b| {
        let d = |k: usize| (result.snapshots[k].time - t).abs();
        d(a).total_cmp(&d(b)).then(a.cmp(&b))
    })
}

/// Designs side by side: one row per `(label, scene)`, its snapshots nearest each of `times`,
/// seen from `view`, with one colour scale and one mm-per-pixel scale for every panel, so
/// sizes and colours compare across designs. PNG.
pub fn comparison_png(
    scenes: &[(&str, Scene<'_>)],
    times: &[f64],
    view: View,
    colouring: Colouring,
    title: &str,
) -> Result<Vec<u8>, String> {
    register_font();
    let err = |e: &dyn std::fmt::Debug| format!("drawing failed: {e:?}");
    let side = 200;
    let frames: Vec<Vec<usize>> = scenes
        .iter()
        .map(|(_, s)| {
            times
                .iter()
                .filter_map(|&t| nearest_snapshot(s.result, t))
                .collect()
        })
        .collect();
    let snaps: Vec<Vec<&Snapshot>> = scenes
        .iter()
        .zip(&frames)
        .map(|((_, s), f)| f.iter().map(|&k| &s.result.snapshots[k]).collect())
        .collect();
    let all: Vec<&Snapshot> = snaps.iter().flatten().copied().collect();
    let scale = Scale::new(colouring, &all);
    let extents: Vec<(Camera, [f64; 4])> = scenes
        .iter()
        .zip(&snaps)
        .map(|((_, s), sn)| row_extent(view, sn, s.obstacles))
        .collect();
    let mm_per_px = extents
        .iter()
        .map(|(_, e)| (e[1] - e[0]).max(e[3] - e[2]))
        .fold(1e-9, f64::max)
        / f64::from(side);
    let rows: Vec<RowLayout> = extents
        .into_iter()
        .map(|(cam, ext)| layout_at(cam, ext, mm_per_px, side))
        .collect();
    const LABEL: i32 = 22;
    let columns = times.len() as i32;
    let w = rows
        .iter()
        .map(|r| GAP + columns * (r.w + GAP))
        .max()
        .unwrap_or(600)
        .max(900);
    let electrodes = scenes.iter().any(|(_, s)| !s.electrodes.is_empty());
    let key = if electrodes { 74 } else { 40 };
    let h = 36
        + rows
            .iter()
            .map(|r| LABEL + CAPTION + r.h + GAP)
            .sum::<i32>()
        + key;
    let (wu, hu) = (w as u32, h as u32);
    let mut buf = vec![255u8; (wu * hu * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (wu, hu)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        root.draw(&Text::new(
            title.to_string(),
            (GAP, 8),
            ("sans-serif", 18).into_font(),
        ))
        .map_err(|e| err(&e))?;
        let mut y = 36;
        for (((label, scene), row), fr) in scenes.iter().zip(&rows).zip(&frames) {
            root.draw(&Text::new(
                label.to_string(),
                (GAP, y + 2),
                ("sans-serif", 15).into_font(),
            ))
            .map_err(|e| err(&e))?;
            y += LABEL + CAPTION;
            draw_row(&root, scene, fr, view, row, &scale, y)?;
            y += row.h + GAP;
        }
        draw_key(&root, &scale, electrodes, (GAP, y))?;
        root.present().map_err(|e| err(&e))?;
    }
    super::encode_png(&buf, wu, hu)
}

/// The snapshots a filmstrip shows of a run with `n`: up to `count`, evenly spread over the
/// run, first and last included.
pub fn filmstrip_frames(n: usize, count: usize) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    let count = count.clamp(1, n);
    if count == 1 {
        return vec![n - 1];
    }
    let mut out: Vec<usize> = (0..count)
        .map(|k| ((k * (n - 1)) as f64 / (count - 1) as f64).round() as usize)
        .collect();
    out.dedup();
    out
}

/// One row of panels from (`GAP`, `y`): `frames` of `scene` as `row` lays them out.
fn draw_row<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    scene: &Scene<'_>,
    frames: &[usize],
    view: View,
    row: &RowLayout,
    scale: &Scale,
    y: i32,
) -> Result<(), String> {
    let mut x = GAP;
    for &k in frames {
        draw_panel(
            root,
            scene,
            k,
            view,
            &row.cam,
            scale,
            (x, y, row.w, row.h),
            (row.origin, row.mm_per_px),
        )?;
        x += row.w + GAP;
    }
    Ok(())
}

/// Rows of `views` × columns of `frames` (snapshot indices), one scale per row, a colour bar
/// and the electrode key below, drawn onto `root` of `size` px.
fn draw_filmstrip<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    scene: &Scene<'_>,
    frames: &[usize],
    views: &[View],
    colouring: Colouring,
    title: &str,
    side: i32,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Debug| format!("drawing failed: {e:?}");
    root.fill(&WHITE).map_err(|e| err(&e))?;
    root.draw(&Text::new(
        title.to_string(),
        (GAP, 8),
        ("sans-serif", 18).into_font(),
    ))
    .map_err(|e| err(&e))?;
    let snaps: Vec<&Snapshot> = frames.iter().map(|&k| &scene.result.snapshots[k]).collect();
    let scale = Scale::new(colouring, &snaps);
    let mut y = 36 + CAPTION;
    for &view in views {
        let row = row_layout(view, &snaps, scene.obstacles, side);
        draw_row(root, scene, frames, view, &row, &scale, y)?;
        y += row.h + GAP + CAPTION;
    }
    draw_key(root, &scale, !scene.electrodes.is_empty(), (GAP, y))
}

/// The colour bar and, when electrodes are drawn, the polarity key, at `(x, y)`.
fn draw_key<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    scale: &Scale,
    electrodes: bool,
    (x, y): (i32, i32),
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Debug| format!("drawing failed: {e:?}");
    let width = 300;
    for i in 0..width {
        let v = scale.lo + (scale.hi - scale.lo) * f64::from(i) / f64::from(width - 1);
        root.draw(&Rectangle::new(
            [(x + i, y), (x + i + 1, y + 12)],
            scale.colour(v).filled(),
        ))
        .map_err(|e| err(&e))?;
    }
    let font = ("sans-serif", 12).into_font();
    // Two decimals unless the whole range is smaller than they can show.
    let span = scale.hi - scale.lo;
    let number = |v: f64| {
        if span >= 0.05 {
            format!("{:.2}", if v.abs() < 0.005 { 0.0 } else { v })
        } else {
            format!("{v:.2e}")
        }
    };
    root.draw(&Text::new(number(scale.lo), (x, y + 15), font.clone()))
        .map_err(|e| err(&e))?;
    root.draw(&Text::new(
        number(scale.hi),
        (x + width - 40, y + 15),
        font.clone(),
    ))
    .map_err(|e| err(&e))?;
    root.draw(&Text::new(
        scale.colouring.label(),
        (x + width + 12, y),
        font.clone(),
    ))
    .map_err(|e| err(&e))?;
    if electrodes {
        let (kx, y) = (x, y + 34);
        let key = [
            (ANODE, "anode (+)"),
            (CATHODE, "cathode (−)"),
            (GROUNDED, "0 V"),
            (FLOATING, "floating"),
        ];
        for (k, (c, what)) in key.into_iter().enumerate() {
            let cx = kx + 100 * k as i32;
            root.draw(&Rectangle::new([(cx, y), (cx + 14, y + 12)], c.filled()))
                .map_err(|e| err(&e))?;
            root.draw(&Text::new(what, (cx + 18, y), font.clone()))
                .map_err(|e| err(&e))?;
        }
        root.draw(&Text::new(
            "electrodes: under the body (top view), a bar along the top (side view)",
            (kx, y + 16),
            font,
        ))
        .map_err(|e| err(&e))?;
    }
    Ok(())
}

/// Pixel size of a filmstrip.
fn filmstrip_size(scene: &Scene<'_>, frames: &[usize], views: &[View], side: i32) -> (u32, u32) {
    let snaps: Vec<&Snapshot> = frames.iter().map(|&k| &scene.result.snapshots[k]).collect();
    let mut w = 0;
    let mut h = 36 + CAPTION;
    for &view in views {
        let row = row_layout(view, &snaps, scene.obstacles, side);
        w = w.max(GAP + frames.len() as i32 * (row.w + GAP));
        h += row.h + GAP + CAPTION;
    }
    let key = if scene.electrodes.is_empty() { 40 } else { 74 };
    (w.max(900) as u32, (h + key) as u32)
}

/// The filmstrip as PNG bytes.
pub fn filmstrip_png(
    scene: &Scene<'_>,
    frames: &[usize],
    views: &[View],
    colouring: Colouring,
    title: &str,
) -> Result<Vec<u8>, String> {
    register_font();
    let side = 220;
    let (w, h) = filmstrip_size(scene, frames, views, side);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw_filmstrip(&root, scene, frames, views, colouring, title, side)?;
        root.present()
            .map_err(|e| format!("drawing failed: {e:?}"))?;
    }
    super::encode_png(&buf, w, h)
}

/// The filmstrip as an SVG document.
pub fn filmstrip_svg(
    scene: &Scene<'_>,
    frames: &[usize],
    views: &[View],
    colouring: Colouring,
    title: &str,
) -> Result<Vec<u8>, String> {
    register_font();
    let side = 220;
    let (w, h) = filmstrip_size(scene, frames, views, side);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        draw_filmstrip(&root, scene, frames, views, colouring, title, side)?;
        root.present()
            .map_err(|e| format!("drawing failed: {e:?}"))?;
    }
    Ok(svg.into_bytes())
}

/// The run as an animated GIF: one frame per snapshot (isometric and side views, heights on
/// the whole run's scale), `delay_ms` each, looping.
pub fn animation_gif(scene: &Scene<'_>, title: &str, delay_ms: u32) -> Result<Vec<u8>, String> {
    use image::codecs::gif::{GifEncoder, Repeat};
    register_font();
    let all: Vec<usize> = (0..scene.result.snapshots.len()).collect();
    if all.is_empty() {
        return Err("the run has no snapshots".into());
    }
    let snaps: Vec<&Snapshot> = scene.result.snapshots.iter().collect();
    let scale = Scale::new(Colouring::Height, &snaps);
    let side = 300;
    let views = [View::Iso, View::Side];
    let rows: Vec<RowLayout> = views
        .iter()
        .map(|&v| row_layout(v, &snaps, scene.obstacles, side))
        .collect();
    let w = rows.iter().map(|r| r.w).sum::<i32>() + GAP * 3;
    let w = w.max(560);
    let hmax = rows.iter().map(|r| r.h).max().unwrap_or(side);
    let key = if scene.electrodes.is_empty() { 40 } else { 74 };
    let h = 36 + CAPTION + hmax + GAP + key;
    let (wu, hu) = (w as u32, h as u32);
    let mut gif = Vec::new();
    {
        let mut enc = GifEncoder::new_with_speed(&mut gif, 10);
        enc.set_repeat(Repeat::Infinite)
            .map_err(|e| format!("GIF: {e}"))?;
        for k in all {
            let mut buf = vec![255u8; (wu * hu * 3) as usize];
            {
                let root = BitMapBackend::with_buffer(&mut buf, (wu, hu)).into_drawing_area();
                root.fill(&WHITE)
                    .map_err(|e| format!("drawing failed: {e:?}"))?;
                root.draw(&Text::new(
                    title.to_string(),
                    (GAP, 8),
                    ("sans-serif", 16).into_font(),
                ))
                .map_err(|e| format!("drawing failed: {e:?}"))?;
                let mut x = GAP;
                for (row, &view) in rows.iter().zip(&views) {
                    draw_panel(
                        &root,
                        scene,
                        k,
                        view,
                        &row.cam,
                        &scale,
                        (x, 36 + CAPTION, row.w, row.h),
                        (row.origin, row.mm_per_px),
                    )?;
                    x += row.w + GAP;
                }
                draw_key(
                    &root,
                    &scale,
                    !scene.electrodes.is_empty(),
                    (GAP, 36 + CAPTION + hmax + GAP),
                )?;
                root.present()
                    .map_err(|e| format!("drawing failed: {e:?}"))?;
            }
            let rgba: Vec<u8> = buf
                .chunks_exact(3)
                .flat_map(|p| [p[0], p[1], p[2], 255])
                .collect();
            let img = image::RgbaImage::from_raw(wu, hu, rgba)
                .ok_or("GIF: frame buffer of the wrong size")?;
            let frame =
                image::Frame::from_parts(img, 0, 0, image::Delay::from_numer_denom_ms(delay_ms, 1));
            enc.encode_frame(frame).map_err(|e| format!("GIF: {e}"))?;
        }
    }
    Ok(gif)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_iso_camera_is_right_handed_and_looks_down() {
        let c = Camera::new(View::Iso, &[]);
        let n = cross(c.right, c.up);
        for (a, b) in n.iter().zip(c.toward) {
            assert!((a - b).abs() < 1e-12);
        }
        assert!(c.up[2] > 0.0 && c.toward[2] > 0.0);
    }

    #[test]
    fn filmstrip_frames_spread_over_the_run_with_both_ends() {
        assert!(filmstrip_frames(0, 6).is_empty());
        assert_eq!(filmstrip_frames(13, 5), vec![0, 3, 6, 9, 12]);
        assert_eq!(filmstrip_frames(13, 1), vec![12]);
        assert_eq!(filmstrip_frames(13, 40).len(), 13);
    }
}
