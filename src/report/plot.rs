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
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

/// Observables `names` (those present) against time, one panel each, stacked.
pub fn plot_series(result: &SimResult, names: &[&str], title: &str) -> Result<Vec<u8>, String> {
    register_font();
    // A series that never changes (tip_z of a strip bending in x-y) would only waste a panel.
    let varies = |n: &str| {
        result.series.get(n).is_some_and(|s| {
            let (lo, hi) = s
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(*v), b.max(*v))
                });
            hi - lo > 1e-9
        })
    };
    let names: Vec<&str> = names.iter().copied().filter(|n| varies(n)).collect();
    let mut buf = vec![255u8; (W * H * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (W, H)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| format!("plotting failed: {e:?}");
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(title, ("sans-serif", 22))
            .map_err(|e| format!("plotting failed: {e:?}"))?;
        let panels = root.split_evenly((names.len().max(1), 1));
        let (t0, t1) = bounds(result.times.iter().copied());
        for (panel, name) in panels.iter().zip(&names) {
            let ys = &result.series[*name];
            let (y0, y1) = bounds(ys.iter().copied());
            let mut chart = ChartBuilder::on(panel)
                .margin(8)
                .x_label_area_size(32)
                .y_label_area_size(64)
                .build_cartesian_2d(t0..t1, y0..y1)
                .map_err(|e| format!("plotting failed: {e:?}"))?;
            chart
                .configure_mesh()
                .x_desc("t [s]")
                .y_desc(unit_label(name))
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(|e| format!("plotting failed: {e:?}"))?;
            chart
                .draw_series(LineSeries::new(
                    result.times.iter().copied().zip(ys.iter().copied()),
                    BLUE.stroke_width(2),
                ))
                .map_err(|e| format!("plotting failed: {e:?}"))?;
        }
        root.present()
            .map_err(|e| format!("plotting failed: {e:?}"))?;
    }
    encode_png(&buf, W, H)
}

/// Axis label with unit for a known observable.
fn unit_label(name: &str) -> String {
    let unit = match name {
        "tip_angle" => "rad",
        n if n.starts_with("tip_") || n.ends_with("height") || n == "end_to_end" => "mm",
        _ => "",
    };
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} [{unit}]")
    }
}

/// The body's shape at every snapshot, coloured from early (light) to late (dark): the book's
/// filmstrip on one page, equal scales on both axes so curvature looks like curvature.
/// A centre line (kinematic) is drawn as a line in the plane it spans most; a 3-D body's surface
/// points (lattice) as dots in a side view, the horizontal axis it spans most against height z.
pub fn plot_snapshots(result: &SimResult, title: &str) -> Result<Vec<u8>, String> {
    register_font();
    let cloud = result.model == crate::sim::ModelKind::Lattice;
    if cloud {
        return plot_body_snapshots(result, &[], &[], title);
    }
    let pts = || result.snapshots.iter().flat_map(|s| s.points.iter());
    let spread = |k: usize| {
        let (lo, hi) = bounds(pts().map(|p| p[k]));
        hi - lo
    };
    let (ax, ay) = if cloud {
        (if spread(1) > spread(0) { 1 } else { 0 }, 2)
    } else {
        let mut axes = [0usize, 1, 2];
        axes.sort_by(|a, b| spread(*b).total_cmp(&spread(*a)).then(a.cmp(b)));
        (axes[0].min(axes[1]), axes[0].max(axes[1]))
    };
    let names = ["x", "y", "z"];
    let (x0, x1) = bounds(pts().map(|p| p[ax]));
    let (y0, y1) = bounds(pts().map(|p| p[ay]));
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    // Pixel size and mm spans with one scale for both axes.
    let (size, wspan, hspan) = if cloud {
        let w = W;
        let plot_w = (w - 80) as f64;
        let hspan_needed = (y1 - y0).max(0.2 * (x1 - x0));
        let h = ((plot_w * hspan_needed / (x1 - x0)) as u32 + 90).clamp(260, H);
        let wspan = x1 - x0;
        ((w, h), wspan, wspan * (h - 90) as f64 / plot_w)
    } else {
        let span = (x1 - x0).max(y1 - y0);
        ((H, H), span, span)
    };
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
        for (k, s) in result.snapshots.iter().enumerate() {
            let shade = 1.0 - 0.8 * (k as f64 + 1.0) / n;
            let colour = RGBColor(
                (40.0 + 200.0 * shade) as u8,
                (60.0 + 180.0 * shade) as u8,
                255,
            );
            let label = format!("t = {:.0} s", s.time);
            let drawn = if cloud {
                chart.draw_series(
                    s.points
                        .iter()
                        .map(|p| Circle::new((p[ax], p[ay]), 1, colour.filled())),
                )
            } else {
                chart.draw_series(LineSeries::new(
                    s.points.iter().map(|p| (p[ax], p[ay])),
                    colour.stroke_width(2),
                ))
            };
            drawn
                .map_err(|e| format!("plotting failed: {e:?}"))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], colour));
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
/// each snapshot (V, `None` floating), for the top views of [`plot_body_snapshots`].
#[derive(Debug, Clone, PartialEq)]
pub struct ElectrodeMark {
    pub label: String,
    pub min: [f64; 2],
    pub max: [f64; 2],
    /// One entry per snapshot of the result (shorter: the last one holds).
    pub volts: Vec<Option<f64>>,
}

/// A design obstacle (`environment.obstacles`) as the views of [`plot_body_snapshots`] outline
/// it, mm: closed outlines in the top view (x, y) and in the side views (x, z) and (y, z).
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleMark {
    pub top: Vec<[f64; 2]>,
    /// `side[0]` in (x, z), `side[1]` in (y, z).
    pub side: [Vec<[f64; 2]>; 2],
}

/// Grey of the obstacles' outlines.
const OBSTACLE: RGBColor = RGBColor(110, 110, 110);

/// Colour of height `f` in [0, 1]: a viridis-like ramp (dark blue low, yellow high), readable
/// in grey scale too.
fn height_colour(f: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 5] = [
        (0.00, [68.0, 1.0, 84.0]),
        (0.25, [59.0, 82.0, 139.0]),
        (0.50, [33.0, 145.0, 140.0]),
        (0.75, [94.0, 201.0, 98.0]),
        (1.00, [253.0, 231.0, 37.0]),
    ];
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let k = STOPS
        .windows(2)
        .position(|w| f <= w[1].0)
        .unwrap_or(STOPS.len() - 2);
    let ((a, ca), (b, cb)) = (STOPS[k], STOPS[k + 1]);
    let u = (f - a) / (b - a);
    let c = |i: usize| (ca[i] + u * (cb[i] - ca[i])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// Pixels of a chart's margins and label areas (fixed, so equal scales can be computed).
const PANEL_MARGIN: u32 = 6;
const X_LABELS: u32 = 36;
const Y_LABELS: u32 = 44;

/// The deforming 3-D body as small multiples: for every snapshot a top view (x–y, particles
/// coloured by height z, the electrodes' outlines with their polarity when given: red +,
/// blue −) above a side view (the horizontal axis the body spans most against z, same
/// colours); obstacles outlined in grey in both. One scale for all panels and both axes of each, so shapes and motions compare
/// directly; the colour bar at the bottom gives the heights.
pub fn plot_body_snapshots(
    result: &SimResult,
    electrodes: &[ElectrodeMark],
    obstacles: &[ObstacleMark],
    title: &str,
) -> Result<Vec<u8>, String> {
    register_font();
    let err = |e: &dyn std::fmt::Debug| format!("plotting failed: {e:?}");
    let snaps = &result.snapshots;
    let n = snaps.len().max(1);
    let cols = n.min(4);
    let rows = n.div_ceil(cols);
    let pts = || snaps.iter().flat_map(|s| s.points.iter());
    let (x0, x1) = bounds(pts().map(|p| p[0]));
    let (y0, y1) = bounds(pts().map(|p| p[1]));
    let (z0, z1) = bounds(pts().map(|p| p[2]).chain([0.0]));
    let along = if y1 - y0 > x1 - x0 { 1 } else { 0 };
    let names = ["x", "y", "z"];
    let (a0, a1) = if along == 0 { (x0, x1) } else { (y0, y1) };
    // Pixel geometry: equal mm per pixel in every view.
    let width: u32 = 1200;
    let panel_w = (width - 20) / cols as u32;
    let plot_w = (panel_w - 2 * PANEL_MARGIN - Y_LABELS) as f64;
    let top_span = (x1 - x0).max(y1 - y0);
    let mm_per_px = top_span / plot_w;
    let top_h = (plot_w as u32 + 2 * PANEL_MARGIN + X_LABELS).min(700);
    let side_plot_h = (((z1 - z0) / mm_per_px).ceil() as u32).clamp(40, 400);
    let side_h = side_plot_h + 2 * PANEL_MARGIN + X_LABELS;
    let caption_h = 22;
    let cell_h = caption_h + top_h + side_h;
    let (title_h, bar_h) = (36, 56);
    let height = title_h + rows as u32 * cell_h + bar_h;
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        root.draw(&Text::new(
            title.to_string(),
            (10, 8),
            ("sans-serif", 20).into_font(),
        ))
        .map_err(|e| err(&e))?;
        let zf = |z: f64| (z - z0) / (z1 - z0);
        for (k, s) in snaps.iter().enumerate() {
            let (r, c) = (k / cols, k % cols);
            let left = 10 + c as i32 * panel_w as i32;
            let top = (title_h + r as u32 * cell_h) as i32;
            let cell = root.clone().shrink((left, top), (panel_w, cell_h));
            cell.draw(&Text::new(
                format!("t = {:.0} s", s.time),
                (Y_LABELS as i32 + 8, 4),
                ("sans-serif", 15).into_font(),
            ))
            .map_err(|e| err(&e))?;
            // Top view: centred on the whole run's extent.
            let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
            let half = 0.5 * top_span;
            let top_area = cell.clone().shrink((0, caption_h as i32), (panel_w, top_h));
            let mut chart = ChartBuilder::on(&top_area)
                .margin(PANEL_MARGIN)
                .x_label_area_size(X_LABELS)
                .y_label_area_size(Y_LABELS)
                .build_cartesian_2d((cx - half)..(cx + half), (cy - half)..(cy + half))
                .map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(5)
                .y_labels(5)
                .x_desc("x [mm]")
                .y_desc("y [mm]")
                .label_style(("sans-serif", 11))
                .draw()
                .map_err(|e| err(&e))?;
            for e in electrodes {
                let v = e.volts.get(k).or(e.volts.last()).copied().flatten();
                let colour = match v {
                    Some(v) if v > 0.0 => RGBColor(200, 40, 40),
                    Some(v) if v < 0.0 => RGBColor(40, 70, 210),
                    _ => RGBColor(150, 150, 150),
                };
                // Only the part over the view: the matrix is larger than the body.
                let lo = [e.min[0].max(cx - half), e.min[1].max(cy - half)];
                let hi = [e.max[0].min(cx + half), e.max[1].min(cy + half)];
                if lo[0] >= hi[0] || lo[1] >= hi[1] {
                    continue;
                }
                let rect = [
                    (lo[0], lo[1]),
                    (hi[0], lo[1]),
                    (hi[0], hi[1]),
                    (lo[0], hi[1]),
                    (lo[0], lo[1]),
                ];
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        rect.to_vec(),
                        colour.stroke_width(2),
                    )))
                    .map_err(|e| err(&e))?;
                let sign = match v {
                    Some(v) if v > 0.0 => "+",
                    Some(v) if v < 0.0 => "−",
                    _ => "f",
                };
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("{} {sign}", e.label),
                        (
                            lo[0] + 0.3 * mm_per_px * 10.0,
                            hi[1] - 0.3 * mm_per_px * 10.0,
                        ),
                        ("sans-serif", 16).into_font().color(&colour),
                    )))
                    .map_err(|e| err(&e))?;
            }
            for o in obstacles {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        o.top.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>(),
                        OBSTACLE.stroke_width(2),
                    )))
                    .map_err(|e| err(&e))?;
            }
            // Higher particles drawn last, so the view shows the body's upper surface.
            let mut order: Vec<usize> = (0..s.points.len()).collect();
            order.sort_by(|&a, &b| s.points[a][2].total_cmp(&s.points[b][2]).then(a.cmp(&b)));
            chart
                .draw_series(order.iter().map(|&i| {
                    let p = s.points[i];
                    Circle::new((p[0], p[1]), 2, height_colour(zf(p[2])).filled())
                }))
                .map_err(|e| err(&e))?;
            // Side view: the same mm per pixel, floor at z = 0 drawn.
            let side_area = cell
                .clone()
                .shrink((0, (caption_h + top_h) as i32), (panel_w, side_h));
            let ca = 0.5 * (a0 + a1);
            let side_half_z = 0.5 * side_plot_h as f64 * mm_per_px;
            let zc = 0.5 * (z0 + z1);
            let mut side = ChartBuilder::on(&side_area)
                .margin(PANEL_MARGIN)
                .x_label_area_size(X_LABELS)
                .y_label_area_size(Y_LABELS)
                .build_cartesian_2d(
                    (ca - half)..(ca + half),
                    (zc - side_half_z)..(zc + side_half_z),
                )
                .map_err(|e| err(&e))?;
            side.configure_mesh()
                .disable_mesh()
                .x_labels(5)
                .y_labels(3)
                .x_desc(format!("{} [mm]", names[along]))
                .y_desc("z [mm]")
                .label_style(("sans-serif", 11))
                .draw()
                .map_err(|e| err(&e))?;
            side.draw_series(std::iter::once(PathElement::new(
                vec![(ca - half, 0.0), (ca + half, 0.0)],
                RGBColor(120, 120, 120).stroke_width(1),
            )))
            .map_err(|e| err(&e))?;
            for o in obstacles {
                side.draw_series(std::iter::once(PathElement::new(
                    o.side[along]
                        .iter()
                        .map(|p| (p[0], p[1]))
                        .collect::<Vec<_>>(),
                    OBSTACLE.stroke_width(2),
                )))
                .map_err(|e| err(&e))?;
            }
            let depth = 1 - along;
            let mut order: Vec<usize> = (0..s.points.len()).collect();
            // Far side (large depth coordinate) first, near side over it.
            order.sort_by(|&a, &b| {
                s.points[b][depth]
                    .total_cmp(&s.points[a][depth])
                    .then(a.cmp(&b))
            });
            side.draw_series(order.iter().map(|&i| {
                let p = s.points[i];
                Circle::new((p[along], p[2]), 2, height_colour(zf(p[2])).filled())
            }))
            .map_err(|e| err(&e))?;
        }
        // Colour bar.
        let bar_top = (title_h + rows as u32 * cell_h) as i32 + 8;
        let (bar_left, bar_w) = (80i32, 600i32);
        for px in 0..bar_w {
            let colour = height_colour(px as f64 / (bar_w - 1) as f64);
            root.draw(&Rectangle::new(
                [(bar_left + px, bar_top), (bar_left + px + 1, bar_top + 14)],
                colour.filled(),
            ))
            .map_err(|e| err(&e))?;
        }
        for k in 0..=4 {
            let f = k as f64 / 4.0;
            let x = bar_left + (f * (bar_w - 1) as f64) as i32;
            root.draw(&Text::new(
                format!("{:.1}", z0 + f * (z1 - z0)),
                (x - 10, bar_top + 18),
                ("sans-serif", 12).into_font(),
            ))
            .map_err(|e| err(&e))?;
        }
        let mut legend = if electrodes.is_empty() {
            "height z [mm] (colour of every particle)".to_string()
        } else {
            "height z [mm] (colour of every particle); electrode plates: red +, blue −".to_string()
        };
        if !obstacles.is_empty() {
            legend.push_str("; obstacles grey");
        }
        root.draw(&Text::new(
            legend,
            (bar_left + bar_w + 16, bar_top),
            ("sans-serif", 13).into_font(),
        ))
        .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    encode_png(&buf, width, height)
}
