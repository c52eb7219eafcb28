//! Figures of a field on a plane, like the book's: a potential colour map with labelled
//! contours, current-density arrows, electrodes in their polarity colours and the gel outline;
//! and the sampled grid as CSV, both byte-for-byte deterministic. [`step_figure`] draws a
//! design's program step as `gelcad run` and `gelcad field` write it.

use std::fmt::Write as _;

use nalgebra::{Point3, Vector3};
use plotters::prelude::*;

use super::ReportError;
use super::plot::{encode_png, register_font};
use crate::design::{Design, Electrodes};
use crate::field::layout::{Cylinder, Layout, Plate, Potential, Shape};
use crate::field::{DesignField, FieldError, FieldSolver, pattern_from_step};

/// A rectangle of a plane, sampled on a grid: `origin + s·u + t·v`.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotPlane {
    pub origin: Point3<f64>,
    /// Unit vector drawn to the right.
    pub u: Vector3<f64>,
    /// Unit vector drawn upward; perpendicular to `u`.
    pub v: Vector3<f64>,
    /// Extent along u and v, mm, relative to `origin`.
    pub u_range: (f64, f64),
    pub v_range: (f64, f64),
    /// Grid points along u and v (at least 2 each).
    pub nu: usize,
    pub nv: usize,
    /// Axis captions, e.g. "x (mm)".
    pub u_label: String,
    pub v_label: String,
}

impl PlotPlane {
    pub fn point(&self, s: f64, t: f64) -> Point3<f64> {
        self.origin + self.u * s + self.v * t
    }

    fn validate(&self) -> Result<(), ReportError> {
        let bad = |m: &str| {
            Err(ReportError::Plot {
                what: "the field figure",
                message: m.to_string(),
            })
        };
        let fin = |x: f64| x.is_finite();
        if self.nu < 2 || self.nv < 2 || self.nu * self.nv > 4_000_000 {
            return bad("grid must have 2..2000 points per side");
        }
        if !(fin(self.u_range.0)
            && fin(self.u_range.1)
            && fin(self.v_range.0)
            && fin(self.v_range.1))
            || self.u_range.1 <= self.u_range.0
            || self.v_range.1 <= self.v_range.0
        {
            return bad("plane extents must be finite and increasing");
        }
        if (self.u.norm() - 1.0).abs() > 1e-9
            || (self.v.norm() - 1.0).abs() > 1e-9
            || self.u.dot(&self.v).abs() > 1e-9
        {
            return bad("plane axes must be orthonormal");
        }
        Ok(())
    }
}

/// One grid sample. Inside an electrode φ is its potential and i is zero (never NaN).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridPoint {
    pub s: f64,
    pub t: f64,
    pub p: Point3<f64>,
    pub phi: f64,
    pub i: Vector3<f64>,
    pub inside: bool,
}

/// The sampled plane, row-major with `t` outer.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub plane: PlotPlane,
    pub points: Vec<GridPoint>,
}

impl Grid {
    fn at(&self, i: usize, j: usize) -> &GridPoint {
        &self.points[j * self.plane.nu + i]
    }
}

/// Samples `solver` on the plane.
pub fn sample_grid(solver: &dyn FieldSolver, plane: &PlotPlane) -> Result<Grid, ReportError> {
    plane.validate()?;
    let mut points = Vec::with_capacity(plane.nu * plane.nv);
    for j in 0..plane.nv {
        let t = plane.v_range.0
            + (plane.v_range.1 - plane.v_range.0) * j as f64 / (plane.nv - 1) as f64;
        for i in 0..plane.nu {
            let s = plane.u_range.0
                + (plane.u_range.1 - plane.u_range.0) * i as f64 / (plane.nu - 1) as f64;
            let p = plane.point(s, t);
            let (sample, inside) = match solver.try_sample(&p) {
                Ok(x) => (x, false),
                Err(FieldError::PointInsideElectrode { .. }) => (solver.fallback(&p), true),
                Err(e) => return Err(e.into()),
            };
            points.push(GridPoint {
                s,
                t,
                p,
                phi: sample.phi,
                i: sample.current_density,
                inside,
            });
        }
    }
    Ok(Grid {
        plane: plane.clone(),
        points,
    })
}

/// The grid as CSV: `u,v,x,y,z,phi,ix,iy,iz` (mm, V, mA/mm²).
pub fn grid_csv(grid: &Grid) -> String {
    let mut out = String::from("u,v,x,y,z,phi,ix,iy,iz\n");
    for g in &grid.points {
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{}",
            g.s, g.t, g.p.x, g.p.y, g.p.z, g.phi, g.i.x, g.i.y, g.i.z
        );
    }
    out
}

/// How an electrode is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Polarity {
    Anode,
    Cathode,
    /// At 0 V or floating.
    Neutral,
}

/// An electrode to draw: its shape, label and polarity.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotElectrode {
    pub shape: Shape,
    pub label: String,
    pub polarity: Polarity,
}

/// Electrodes of `layout` coloured by `pattern` (positive = anode, negative = cathode).
pub fn plot_electrodes(layout: &Layout, pattern: &[Potential]) -> Vec<PlotElectrode> {
    layout
        .electrodes
        .iter()
        .enumerate()
        .map(|(k, e)| PlotElectrode {
            shape: e.shape.clone(),
            label: e.label.clone(),
            polarity: match pattern.get(k) {
                Some(Potential::Fixed(v)) if *v > 0.0 => Polarity::Anode,
                Some(Potential::Fixed(v)) if *v < 0.0 => Polarity::Cathode,
                _ => Polarity::Neutral,
            },
        })
        .collect()
}

/// What to draw besides the field.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Figure {
    pub title: String,
    pub electrodes: Vec<PlotElectrode>,
    /// The gel's outline in plane coordinates (s, t), mm.
    pub gel_outline: Option<Vec<(f64, f64)>>,
}

/// Diverging blue–white–red for x in [−1, 1].
fn diverging(x: f64) -> RGBColor {
    let x = x.clamp(-1.0, 1.0);
    let lerp = |a: f64, b: f64, t: f64| (a + (b - a) * t).round() as u8;
    if x >= 0.0 {
        RGBColor(
            lerp(255.0, 200.0, x),
            lerp(255.0, 30.0, x),
            lerp(255.0, 30.0, x),
        )
    } else {
        RGBColor(
            lerp(255.0, 30.0, -x),
            lerp(255.0, 80.0, -x),
            lerp(255.0, 210.0, -x),
        )
    }
}

/// A 1-2-5 step giving about `n` intervals over `span`.
fn nice_step(span: f64, n: f64) -> f64 {
    if span.is_nan() || span <= 0.0 {
        return 1.0;
    }
    let raw = span / n;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    mag * if f < 1.5 {
        1.0
    } else if f < 3.5 {
        2.0
    } else if f < 7.5 {
        5.0
    } else {
        10.0
    }
}

/// Marching-squares segments of the level `c` (plane coordinates).
fn contour_segments(grid: &Grid, c: f64, out: &mut Vec<[(f64, f64); 2]>) {
    let (nu, nv) = (grid.plane.nu, grid.plane.nv);
    for j in 0..nv - 1 {
        for i in 0..nu - 1 {
            let corners = [
                grid.at(i, j),
                grid.at(i + 1, j),
                grid.at(i + 1, j + 1),
                grid.at(i, j + 1),
            ];
            if corners.iter().any(|g| g.inside) {
                continue;
            }
            let mut pts: Vec<(f64, f64)> = Vec::with_capacity(4);
            for k in 0..4 {
                let (a, b) = (corners[k], corners[(k + 1) % 4]);
                let (fa, fb) = (a.phi - c, b.phi - c);
                if (fa < 0.0) != (fb < 0.0) {
                    let t = fa / (fa - fb);
                    pts.push((a.s + (b.s - a.s) * t, a.t + (b.t - a.t) * t));
                }
            }
            if pts.len() == 2 {
                out.push([pts[0], pts[1]]);
            } else if pts.len() == 4 {
                out.push([pts[0], pts[1]]);
                out.push([pts[2], pts[3]]);
            }
        }
    }
}

/// Where an upright cylinder cuts the plane, in plane coordinates: a rectangle for a vertical
/// plane within a radius of the axis, a 64-gon for a horizontal plane between base and top,
/// nothing for an oblique plane (its ellipse is not drawn) or a plane that misses it.
fn cylinder_section(c: &Cylinder, plane: &PlotPlane) -> Vec<(f64, f64)> {
    let n = plane.u.cross(&plane.v);
    let to_plane = |p: &Point3<f64>| {
        let d = p - plane.origin;
        (d.dot(&plane.u), d.dot(&plane.v))
    };
    if n.z.abs() < 1e-9 {
        // Vertical plane: the chord at distance d from the axis, from base to top.
        let d = (c.base - plane.origin).dot(&n);
        if d.abs() >= c.radius {
            return Vec::new();
        }
        let w = (c.radius * c.radius - d * d).sqrt();
        let along = n.cross(&Vector3::z()).normalize();
        let foot = c.base - n * d;
        let up = Vector3::z() * c.height;
        [
            foot - along * w,
            foot + along * w,
            foot + along * w + up,
            foot - along * w + up,
        ]
        .iter()
        .map(to_plane)
        .collect()
    } else if (n.z.abs() - 1.0).abs() < 1e-9 {
        let z = plane.origin.z;
        if z <= c.base.z || z >= c.top() {
            return Vec::new();
        }
        (0..64)
            .map(|k| {
                let th = std::f64::consts::TAU * k as f64 / 64.0;
                let p = Point3::new(
                    c.base.x + c.radius * th.cos(),
                    c.base.y + c.radius * th.sin(),
                    z,
                );
                to_plane(&p)
            })
            .collect()
    } else {
        Vec::new()
    }
}

/// Where a plate's box cuts the plane, as a convex polygon in plane coordinates.
fn plate_section(plate: &Plate, plane: &PlotPlane) -> Vec<(f64, f64)> {
    let n = plane.u.cross(&plane.v);
    let h = plate.half_axes();
    let corners = plate.corners();
    let dist = |p: &Point3<f64>| (p - plane.origin).dot(&n);
    let mut pts: Vec<(f64, f64)> = Vec::new();
    let to_plane = |p: &Point3<f64>| {
        let d = p - plane.origin;
        (d.dot(&plane.u), d.dot(&plane.v))
    };
    for (i, a) in corners.iter().enumerate() {
        let da = dist(a);
        if da.abs() < 1e-9 {
            pts.push(to_plane(a));
        }
        for b in &corners[i + 1..] {
            // Box edges join corners differing in exactly one sign.
            let diff = b - a;
            let is_edge = h.iter().filter(|hk| diff.dot(hk).abs() > 1e-12).count() == 1;
            let db = dist(b);
            if is_edge && (da < 0.0) != (db < 0.0) && da.abs() > 1e-9 && db.abs() > 1e-9 {
                let t = da / (da - db);
                pts.push(to_plane(&(a + diff * t)));
            }
        }
    }
    if pts.len() < 3 {
        return pts;
    }
    let (cs, ct) = pts
        .iter()
        .fold((0.0, 0.0), |acc, p| (acc.0 + p.0, acc.1 + p.1));
    let (cs, ct) = (cs / pts.len() as f64, ct / pts.len() as f64);
    pts.sort_by(|a, b| {
        let aa = (a.1 - ct).atan2(a.0 - cs);
        let ab = (b.1 - ct).atan2(b.0 - cs);
        aa.total_cmp(&ab)
    });
    pts
}

/// Program step `index` (0-based) of `design` in its solved `field`, drawn on the design's
/// plane: the PNG figure and the grid's CSV.
pub fn step_figure(
    design: &Design,
    field: &DesignField,
    index: usize,
) -> Result<(Vec<u8>, String), ReportError> {
    let solver = field.step(design, index)?;
    let plane = default_plane(design);
    let grid = sample_grid(solver.as_ref(), &plane)?;
    let figure = figure_for_step(design, field, index, &plane)?;
    Ok((render_png_bytes(&grid, &figure)?, grid_csv(&grid)))
}

/// The figure's plane for a design, as the book draws it: a vertical x–z section through the
/// electrodes and the gel for arrays and matrices (at the gel's y, snapped to the nearest
/// electrode row), the plane spanned by the field axis and the plates' first in-plane axis for
/// pairs and uniform fields.
pub fn default_plane(design: &Design) -> PlotPlane {
    let gel = gel_bounds(design);
    let plates = design.electrodes.plates();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for b in &plates {
        for k in 0..3 {
            lo[k] = lo[k].min(b.min()[k]);
            hi[k] = hi[k].max(b.max()[k]);
        }
    }
    if let Some((gl, gh)) = gel {
        for k in 0..3 {
            lo[k] = lo[k].min(gl[k]);
            hi[k] = hi[k].max(gh[k]);
        }
    }
    // A field along `a`: the plane spanned by `a` and the first world axis across it, through
    // the gel's middle along the third axis (`fallback(third)` without a gel).
    let across = |a: Vector3<f64>, fallback: &dyn Fn(usize) -> f64| {
        let ia = a.iamax();
        let iu = (0..3).find(|&k| k != ia).unwrap_or(0);
        let mut u = Vector3::zeros();
        u[iu] = 1.0;
        let third = 3 - ia - iu;
        let origin = gel
            .map(|(l, h)| 0.5 * (l[third] + h[third]))
            .unwrap_or_else(|| fallback(third));
        (u, a, iu, ia, third, origin)
    };
    let (u, v, iu, iv, origin_k, origin) = match &design.electrodes {
        Electrodes::Uniform(un) => {
            let plane = across(Vector3::from(un.axis.unit()), &|_| 0.0);
            let (iu, ia) = (plane.2, plane.3);
            let half = un.gap.unwrap_or(30.0) / 2.0;
            for k in [ia, iu] {
                lo[k] = lo[k].min(-half);
                hi[k] = hi[k].max(half);
            }
            plane
        }
        Electrodes::Parallel(p) => across(Vector3::from(p.axis.unit()), &|k| p.center[k]),
        _ => {
            let want = gel.map(|(l, h)| 0.5 * (l[1] + h[1])).unwrap_or(0.0);
            let y = plates
                .iter()
                .map(|b| b.center[1])
                .min_by(|a, b| (a - want).abs().total_cmp(&(b - want).abs()))
                .unwrap_or(want);
            (Vector3::x(), Vector3::z(), 0, 2, 1, y)
        }
    };
    // The floor (z = 0) belongs in a vertical section: the gel lies on it.
    if iv == 2 {
        lo[2] = lo[2].min(0.0);
    }
    let pad_u = 0.15 * (hi[iu] - lo[iu]).max(10.0);
    let pad_v = 0.12 * (hi[iv] - lo[iv]).max(10.0);
    let (mut u0, mut u1) = (lo[iu] - pad_u, hi[iu] + pad_u);
    // A long array would dwarf a 16 mm gel: frame the gel with what acts on it, about the
    // electrodes' height to either side.
    if let Some((gl, gh)) = gel
        && iv == 2
    {
        let reach = (1.5 * (hi[2] - lo[2].max(0.0))).max(15.0);
        u0 = u0.max(gl[iu] - reach);
        u1 = u1.min(gh[iu] + reach);
    }
    let (v0, v1) = (
        if iv == 2 {
            lo[2].max(0.0) - 0.5
        } else {
            lo[iv] - pad_v
        },
        hi[iv] + pad_v,
    );
    let mut o = Point3::origin();
    o[origin_k] = origin;
    let names = ["x (mm)", "y (mm)", "z (mm)"];
    let nu = 241;
    let nv = (((v1 - v0) / (u1 - u0) * 240.0).round() as usize).clamp(60, 400) + 1;
    PlotPlane {
        origin: o,
        u,
        v,
        u_range: (u0, u1),
        v_range: (v0, v1),
        nu,
        nv,
        u_label: names[iu].into(),
        v_label: names[iv].into(),
    }
}

/// The gel's world bounding box, when its geometry resolves.
fn gel_bounds(design: &Design) -> Option<([f64; 3], [f64; 3])> {
    let shape = crate::geometry::GelShape::from_gel(&design.gel).ok()?;
    let frame = crate::geometry::Frame::of(&design.gel.placement, &shape).ok()?;
    Some(frame.world_bounds(&shape))
}

/// Title, electrodes in their step's polarity and the gel's bounding box cut by the plane.
pub fn figure_for_step(
    design: &Design,
    field: &DesignField,
    index: usize,
    plane: &PlotPlane,
) -> Result<Figure, FieldError> {
    let electrodes = match field.layout() {
        Some(layout) => plot_electrodes(layout, &pattern_from_step(design, index)?),
        None => Vec::new(),
    };
    let gel_outline = gel_bounds(design).map(|(lo, hi)| {
        let iu = plane.u.iamax();
        let iv = plane.v.iamax();
        let (ou, ov) = (plane.origin[iu], plane.origin[iv]);
        vec![
            (lo[iu] - ou, lo[iv] - ov),
            (hi[iu] - ou, lo[iv] - ov),
            (hi[iu] - ou, hi[iv] - ov),
            (lo[iu] - ou, hi[iv] - ov),
        ]
    });
    Ok(Figure {
        title: format!(
            "{} — step {} — {} field: φ (V) and current density",
            design.name,
            index + 1,
            field.name()
        ),
        electrodes,
        gel_outline,
    })
}

fn plot_err<E: std::fmt::Debug>(e: E) -> ReportError {
    ReportError::Plot {
        what: "the field figure",
        message: format!("{e:?}"),
    }
}

/// Renders the figure to PNG bytes, in memory.
pub fn render_png_bytes(grid: &Grid, figure: &Figure) -> Result<Vec<u8>, ReportError> {
    register_font();
    let (w, h) = figure_size(grid);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    draw(grid, figure, &mut buf, (w, h))?;
    encode_png(&buf, w, h).map_err(plot_err)
}

/// Pixel size of the figure: equal scales on both axes, as in a physics figure.
fn figure_size(grid: &Grid) -> (u32, u32) {
    let (u0, u1) = grid.plane.u_range;
    let (v0, v1) = grid.plane.v_range;
    let plot_h = (760.0 * (v1 - v0) / (u1 - u0)).clamp(240.0, 900.0);
    (760 + 230, plot_h as u32 + 110)
}

fn draw(
    grid: &Grid,
    figure: &Figure,
    buf: &mut [u8],
    (w, h): (u32, u32),
) -> Result<(), ReportError> {
    let plane = &grid.plane;
    let (u0, u1) = plane.u_range;
    let (v0, v1) = plane.v_range;
    let plot_w = 760.0;
    let root = BitMapBackend::with_buffer(buf, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let (main, bar) = root.split_horizontally(plot_w as u32 + 90);

    let outside: Vec<&GridPoint> = grid.points.iter().filter(|g| !g.inside).collect();
    let phi_abs = grid
        .points
        .iter()
        .map(|g| g.phi.abs())
        .fold(0.0f64, f64::max)
        .max(1e-12);
    let mut chart = ChartBuilder::on(&main)
        .caption(&figure.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(u0..u1, v0..v1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(plane.u_label.as_str())
        .y_desc(plane.v_label.as_str())
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(plot_err)?;

    // Colour map: one rectangle per grid cell, coloured by the mean of its corners.
    let (nu, nv) = (plane.nu, plane.nv);
    let du = (u1 - u0) / (nu - 1) as f64;
    let dv = (v1 - v0) / (nv - 1) as f64;
    let mut cells = Vec::with_capacity(nu * nv);
    for j in 0..nv {
        for i in 0..nu {
            let g = grid.at(i, j);
            let (s, t) = (g.s, g.t);
            let rect = [
                ((s - du / 2.0).max(u0), (t - dv / 2.0).max(v0)),
                ((s + du / 2.0).min(u1), (t + dv / 2.0).min(v1)),
            ];
            cells.push(Rectangle::new(rect, diverging(g.phi / phi_abs).filled()));
        }
    }
    chart.draw_series(cells).map_err(plot_err)?;

    // Contours at a 1-2-5 step, the zero level drawn heavier.
    let step = nice_step(2.0 * phi_abs, 12.0);
    let kmax = (phi_abs / step).floor() as i64;
    for k in -kmax..=kmax {
        let c = k as f64 * step;
        let mut segs = Vec::new();
        contour_segments(grid, c, &mut segs);
        let style = if k == 0 {
            BLACK.mix(0.8).stroke_width(2)
        } else {
            BLACK.mix(0.45).stroke_width(1)
        };
        chart
            .draw_series(
                segs.iter()
                    .map(|s| PathElement::new(vec![s[0], s[1]], style)),
            )
            .map_err(plot_err)?;
        // Label each level once, at its segment nearest the plot's upper-left third.
        if let Some(seg) = segs.iter().min_by(|a, b| {
            let score = |s: &[(f64, f64); 2]| {
                let (x, y) = s[0];
                (x - (u0 + 0.3 * (u1 - u0))).abs() + (y - (v0 + 0.15 * (v1 - v0))).abs() * 0.2
            };
            score(a).total_cmp(&score(b))
        }) {
            let label = format!("{}", (c * 1e6).round() / 1e6);
            chart
                .draw_series(std::iter::once(Text::new(
                    label,
                    seg[0],
                    ("sans-serif", 12).into_font().color(&BLACK.mix(0.8)),
                )))
                .map_err(plot_err)?;
        }
    }

    // Arrows on a coarser grid; the scale is set by the 90th percentile of |i| so that the
    // strong fields at electrode edges do not shrink all other arrows to dots.
    let mut mags: Vec<f64> = outside
        .iter()
        .map(|g| (g.i.dot(&plane.u)).hypot(g.i.dot(&plane.v)))
        .collect();
    mags.sort_by(|a, b| a.total_cmp(b));
    let i_ref = mags
        .get(((mags.len() as f64) * 0.9) as usize)
        .copied()
        .unwrap_or(0.0);
    // About 20 arrows across and at least 6 up, on a square pattern where the aspect allows.
    let spacing = ((u1 - u0) / 20.0).min((v1 - v0) / 6.0);
    let stride_u = ((spacing / du).round() as usize).max(1);
    let stride_v = ((spacing / dv).round() as usize).max(1);
    let cell = (stride_u as f64 * du).min(stride_v as f64 * dv);
    if i_ref > 0.0 {
        let mut arrows = Vec::new();
        for j in (stride_v / 2..nv).step_by(stride_v) {
            for i in (stride_u / 2..nu).step_by(stride_u) {
                let g = grid.at(i, j);
                if g.inside {
                    continue;
                }
                let (a, b) = (g.i.dot(&plane.u), g.i.dot(&plane.v));
                let m = a.hypot(b);
                if m <= 1e-12 * i_ref {
                    continue;
                }
                let len = 0.85 * cell * (m / i_ref).min(1.0);
                let (dx, dy) = (a / m * len, b / m * len);
                let (x0, y0) = (g.s - dx / 2.0, g.t - dy / 2.0);
                let (x1, y1) = (g.s + dx / 2.0, g.t + dy / 2.0);
                let head = 0.35 * len;
                let (hx, hy) = (dx / len * head, dy / len * head);
                let left = (x1 - hx - 0.5 * hy, y1 - hy + 0.5 * hx);
                let right = (x1 - hx + 0.5 * hy, y1 - hy - 0.5 * hx);
                arrows.push(vec![(x0, y0), (x1, y1)]);
                arrows.push(vec![left, (x1, y1), right]);
            }
        }
        chart
            .draw_series(
                arrows
                    .into_iter()
                    .map(|p| PathElement::new(p, RGBColor(20, 20, 20).stroke_width(1))),
            )
            .map_err(plot_err)?;
    }

    // Electrodes where they cut the plane, drawn at least 3 px thick so thin plates show.
    for e in &figure.electrodes {
        let poly = match &e.shape {
            Shape::Plate(p) => plate_section(p, plane),
            Shape::Cylinder(c) => cylinder_section(c, plane),
        };
        if poly.len() < 2 {
            continue;
        }
        let colour = match e.polarity {
            Polarity::Anode => RGBColor(220, 20, 20),
            Polarity::Cathode => RGBColor(20, 60, 220),
            Polarity::Neutral => RGBColor(130, 130, 130),
        };
        let mut closed = poly.clone();
        closed.push(poly[0]);
        chart
            .draw_series(std::iter::once(Polygon::new(poly.clone(), colour.filled())))
            .map_err(plot_err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                closed,
                colour.stroke_width(3),
            )))
            .map_err(plot_err)?;
        let top = poly.iter().fold(
            (0.0, f64::MIN),
            |acc, p| {
                if p.1 > acc.1 { (p.0, p.1) } else { acc }
            },
        );
        let cx = poly.iter().map(|p| p.0).sum::<f64>() / poly.len() as f64;
        let sign = match e.polarity {
            Polarity::Anode => "+",
            Polarity::Cathode => "−",
            Polarity::Neutral => "",
        };
        let text = format!("{}{sign}", e.label);
        if cx < u0 || cx > u1 || top.1 > v1 {
            continue;
        }
        // Centred above the plate; ~7 px per character at this size.
        let half_text = 3.5 * text.chars().count() as f64 * (u1 - u0) / plot_w;
        chart
            .draw_series(std::iter::once(Text::new(
                text,
                (cx - half_text, top.1 + 0.045 * (v1 - v0)),
                ("sans-serif", 13).into_font().color(&BLACK),
            )))
            .map_err(plot_err)?;
    }

    if let Some(gel) = &figure.gel_outline
        && gel.len() >= 2
    {
        let mut closed = gel.clone();
        closed.push(gel[0]);
        chart
            .draw_series(std::iter::once(PathElement::new(
                closed,
                RGBColor(0, 140, 60).stroke_width(3),
            )))
            .map_err(plot_err)?;
    }

    // Colour bar with the arrow scale underneath.
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(45)
        .margin_bottom(60)
        .margin_right(70)
        .y_label_area_size(0)
        .right_y_label_area_size(50)
        .caption("φ (V)", ("sans-serif", 15))
        .build_cartesian_2d(0.0..1.0, -phi_abs..phi_abs)
        .map_err(plot_err)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(plot_err)?;
    let n = 200;
    cb.draw_series((0..n).map(|k| {
        let a = -phi_abs + 2.0 * phi_abs * k as f64 / n as f64;
        let b = -phi_abs + 2.0 * phi_abs * (k + 1) as f64 / n as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            diverging((a + b) / 2.0 / phi_abs).filled(),
        )
    }))
    .map_err(plot_err)?;
    bar.draw(&Text::new(
        format!("arrow {:.1} mm long:", 0.85 * cell),
        (5, h as i32 - 40),
        ("sans-serif", 13).into_font(),
    ))
    .map_err(plot_err)?;
    bar.draw(&Text::new(
        format!("{:.3} mA/mm² (capped)", i_ref),
        (5, h as i32 - 22),
        ("sans-serif", 13).into_font(),
    ))
    .map_err(plot_err)?;
    root.present().map_err(plot_err)?;
    Ok(())
}
