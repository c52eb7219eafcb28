//! PNG plots of a result: observables over time and the body's shape at each snapshot.
//!
//! Rendered into memory with plotters and encoded with the `image` PNG encoder, so the bytes
//! depend only on the result (no system fonts: the font ships in `assets/`).

use std::sync::Once;

use plotters::prelude::*;

use crate::sim::SimResult;

const FONT: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/DejaVuSans.ttf"
));

/// Makes the bundled DejaVu Sans the "sans-serif" font for every plot.
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font shipped with the crate; failure would be a
        // packaging error, and plots would then lack text rather than abort.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

const W: u32 = 960;
const H: u32 = 640;

/// RGB buffer → PNG bytes (deterministic).
pub fn encode_png(buf: &[u8], w: u32, h: u32) -> Result<Vec<u8>, String> {
    use image::ImageEncoder;
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(buf, w, h, image::ColorType::Rgb8)
        .map_err(|e| format!("PNG encoding failed: {e}"))?;
    Ok(png)
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = super::min_max(values.filter(|v| v.is_finite()));
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

/// Observables `names` (those present) against time, one panel each, stacked.
pub fn plot_series(result: &SimResult, names: &[&str], title: &str) -> Result<Vec<u8>, String> {
    plot_overlay(&[("", result)], names, title)
}

/// Line colours of overlaid runs (distinct in print and for common colour blindness).
const LINES: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(230, 159, 0),
];

/// Observables `names` against time for every run of `runs` (label, result), one panel per
/// observable that changes in some run, one line per run on a common time axis; a key of the
/// labels when there is more than one run.
pub fn plot_overlay(
    runs: &[(&str, &SimResult)],
    names: &[&str],
    title: &str,
) -> Result<Vec<u8>, String> {
    register_font();
    // A series that never changes (tip_z of a strip bending in x-y) would only waste a panel.
    let varies = |n: &str| {
        runs.iter().any(|(_, r)| {
            r.series.get(n).is_some_and(|s| {
                let (lo, hi) = super::min_max(s.iter().copied());
                hi - lo > 1e-9
            })
        })
    };
    let names: Vec<&str> = names.iter().copied().filter(|n| varies(n)).collect();
    let height = if runs.len() > 1 {
        (H as usize).max(200 * names.len()) as u32
    } else {
        H
    };
    let mut buf = vec![255u8; (W * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (W, height)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| format!("plotting failed: {e:?}");
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(title, ("sans-serif", 22))
            .map_err(|e| format!("plotting failed: {e:?}"))?;
        let panels = root.split_evenly((names.len().max(1), 1));
        let (t0, t1) = bounds(runs.iter().flat_map(|(_, r)| r.times.iter().copied()));
        for (p, (panel, name)) in panels.iter().zip(&names).enumerate() {
            let (y0, y1) = bounds(
                runs.iter()
                    .filter_map(|(_, r)| r.series.get(*name))
                    .flat_map(|s| s.iter().copied()),
            );
            let mut chart = ChartBuilder::on(panel)
                .margin(8)
                .x_label_area_size(32)
                .y_label_area_size(64)
                .build_cartesian_2d(t0..t1, y0..y1)
                .map_err(|e| format!("plotting failed: {e:?}"))?;
            chart
                .configure_mesh()
                .x_desc("t [s]")
                .y_desc(super::units::with_unit(name))
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(|e| format!("plotting failed: {e:?}"))?;
            for (k, (label, r)) in runs.iter().enumerate() {
                let Some(ys) = r.series.get(*name) else {
                    continue;
                };
                let colour = LINES[k % LINES.len()];
                let drawn = chart
                    .draw_series(LineSeries::new(
                        r.times.iter().copied().zip(ys.iter().copied()),
                        colour.stroke_width(2),
                    ))
                    .map_err(|e| format!("plotting failed: {e:?}"))?;
                if runs.len() > 1 && p == 0 {
                    drawn.label(label.to_string()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
                    });
                }
            }
            if runs.len() > 1 && p == 0 {
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperRight)
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 12))
                    .draw()
                    .map_err(|e| format!("plotting failed: {e:?}"))?;
            }
        }
        root.present()
            .map_err(|e| format!("plotting failed: {e:?}"))?;
    }
    encode_png(&buf, W, height)
}

/// The body's shape at every snapshot, coloured from early (light) to late (dark): the book's
/// filmstrip on one page, equal scales on both axes so curvature looks like curvature.
/// The centre line (kinematic) is drawn in the plane it spans most; a 3-D body has its surface
/// pictures (`render`). The key names at most eight of the times, so it never covers the
/// drawing's whole height.
pub fn plot_snapshots(result: &SimResult, title: &str) -> Result<Vec<u8>, String> {
    register_font();
    let pts = || result.snapshots.iter().flat_map(|s| s.points.iter());
    let spread = |k: usize| {
        let (lo, hi) = bounds(pts().map(|p| p[k]));
        hi - lo
    };
    let (ax, ay) = {
        let mut axes = [0usize, 1, 2];
        axes.sort_by(|a, b| spread(*b).total_cmp(&spread(*a)).then(a.cmp(b)));
        (axes[0].min(axes[1]), axes[0].max(axes[1]))
    };
    let names = ["x", "y", "z"];
    let (x0, x1) = bounds(pts().map(|p| p[ax]));
    let (y0, y1) = bounds(pts().map(|p| p[ay]));
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    // Pixel size and mm spans with one scale for both axes.
    let span = (x1 - x0).max(y1 - y0);
    let (size, wspan, hspan) = ((H, H), span, span);
    let mut buf = vec![255u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| format!("plotting failed: {e:?}"))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(48)
            .build_cartesian_2d(
                (cx - 0.5 * wspan)..(cx + 0.5 * wspan),
                (cy - 0.5 * hspan)..(cy + 0.5 * hspan),
            )
            .map_err(|e| format!("plotting failed: {e:?}"))?;
        chart
            .configure_mesh()
            .x_desc(format!("{} [mm]", names[ax]))
            .y_desc(format!("{} [mm]", names[ay]))
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| format!("plotting failed: {e:?}"))?;
        let n = result.snapshots.len().max(1) as f64;
        let every = result.snapshots.len().div_ceil(8).max(1);
        for (k, s) in result.snapshots.iter().enumerate() {
            let shade = 1.0 - 0.8 * (k as f64 + 1.0) / n;
            let colour = RGBColor(
                (40.0 + 200.0 * shade) as u8,
                (60.0 + 180.0 * shade) as u8,
                255,
            );
            let drawn = chart
                .draw_series(LineSeries::new(
                    s.points.iter().map(|p| (p[ax], p[ay])),
                    colour.stroke_width(2),
                ))
                .map_err(|e| format!("plotting failed: {e:?}"))?;
            if k % every == 0 || k + 1 == result.snapshots.len() {
                drawn
                    .label(format!("t = {:.0} s", s.time))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], colour));
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(|e| format!("plotting failed: {e:?}"))?;
        root.present()
            .map_err(|e| format!("plotting failed: {e:?}"))?;
    }
    encode_png(&buf, size.0, size.1)
}

/// An electrode seen from above: its outline in the world x–y plane (mm) and its potential at
/// each snapshot (V, `None` floating), for the pictures of `render`.
#[derive(Debug, Clone, PartialEq)]
pub struct ElectrodeMark {
    pub label: String,
    pub min: [f64; 2],
    pub max: [f64; 2],
    /// One entry per snapshot of the result (shorter: the last one holds).
    pub volts: Vec<Option<f64>>,
}

/// A design obstacle (`environment.obstacles`) as the views of `render` outline
/// it, mm: closed outlines in the top view (x, y) and in the side views (x, z) and (y, z).
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleMark {
    pub top: Vec<[f64; 2]>,
    /// `side[0]` in (x, z), `side[1]` in (y, z).
    pub side: [Vec<[f64; 2]>; 2],
    /// Its surface as quads in the world (mm), for the isometric view.
    pub solid: Vec<[[f64; 3]; 4]>,
}
