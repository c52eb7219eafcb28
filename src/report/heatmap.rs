//! A study's map: one coloured cell per parameter pair (or per value, on one row), the cells
//! that failed to run hatched grey, and the criterion's boundary drawn between neighbouring
//! cells that fall on different sides of it.
//!
//! Cells are laid out by index, not by value, so uneven or non-numeric axes still give square
//! cells; the tick labels are the values as swept.

use plotters::prelude::*;

use super::plot::{encode_png, register_font};

/// What to draw. `values` and `side` are indexed `i * ny + j` (x index i, y index j), the
/// order of `study::grid::Grid::cells` with x the first axis.
pub struct Heatmap<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub x_ticks: &'a [String],
    /// The second axis; `None` draws one row.
    pub y_label: Option<&'a str>,
    pub y_ticks: &'a [String],
    /// The score of each cell; `None` where the run or its score failed.
    pub values: &'a [Option<f64>],
    /// Which side of the criterion each cell is on (`None`: no criterion, or no value).
    pub side: &'a [Option<bool>],
    /// The values are a criterion's verdicts (1 pass, 0 fail): a pass/fail key instead of a
    /// colour bar.
    pub pass_fail: bool,
}

const W: u32 = 900;
const H: u32 = 760;

/// The map as PNG bytes.
pub fn plot_heatmap(map: &Heatmap<'_>) -> Result<Vec<u8>, String> {
    register_font();
    let nx = map.x_ticks.len().max(1);
    let ny = if map.y_label.is_some() {
        map.y_ticks.len().max(1)
    } else {
        1
    };
    let (lo, hi) = super::min_max(
        map.values
            .iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite()),
    );
    let (lo, hi) = if lo > hi {
        (0.0, 1.0)
    } else if hi - lo < 1e-12 {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    };
    let height = if map.y_label.is_some() { H } else { 320 };
    let mut buf = vec![255u8; (W * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (W, height)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| e.to_string();
        root.fill(&WHITE).map_err(err)?;
        let (main, bar) = root.split_horizontally(W - 130);
        let caption = map.title.to_string();
        let mut chart = ChartBuilder::on(&main)
            .caption(caption, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(if map.y_label.is_some() { 90 } else { 20 })
            .build_cartesian_2d(0.0..nx as f64, 0.0..ny as f64)
            .map_err(err)?;
        let mut mesh = chart.configure_mesh();
        mesh.disable_mesh()
            .x_desc(map.x_label)
            .x_labels(0)
            .y_labels(0)
            .label_style(("sans-serif", 14));
        if let Some(y) = map.y_label {
            mesh.y_desc(y);
        }
        mesh.draw().map_err(err)?;
        // Tick labels at cell centres, at most about a dozen per axis.
        let every = |n: usize| n.div_ceil(12).max(1);
        let font = ("sans-serif", 13).into_font();
        for i in (0..nx).step_by(every(nx)) {
            let (px, py) = chart.backend_coord(&(i as f64 + 0.5, 0.0));
            let text = map.x_ticks.get(i).cloned().unwrap_or_default();
            let w = font.box_size(&text).map_or(0, |(w, _)| w as i32);
            root.draw(&Text::new(text, (px - w / 2, py + 6), font.clone()))
                .map_err(err)?;
        }
        if map.y_label.is_some() {
            for j in (0..ny).step_by(every(ny)) {
                let (px, py) = chart.backend_coord(&(0.0, j as f64 + 0.5));
                let text = map.y_ticks.get(j).cloned().unwrap_or_default();
                let w = font.box_size(&text).map_or(0, |(w, _)| w as i32);
                root.draw(&Text::new(text, (px - w - 6, py - 7), font.clone()))
                    .map_err(err)?;
            }
        }
        let colour = |v: f64| ViridisRGB.get_color_normalized(v, lo, hi);
        for i in 0..nx {
            for j in 0..ny {
                let k = i * ny + j;
                let cell = [(i as f64, j as f64), (i as f64 + 1.0, j as f64 + 1.0)];
                match map.values.get(k).copied().flatten() {
                    Some(v) if v.is_finite() => {
                        chart
                            .draw_series(std::iter::once(Rectangle::new(cell, colour(v).filled())))
                            .map_err(err)?;
                    }
                    _ => {
                        let grey = RGBColor(200, 200, 200);
                        chart
                            .draw_series(std::iter::once(Rectangle::new(cell, grey.filled())))
                            .map_err(err)?;
                        chart
                            .draw_series(std::iter::once(PathElement::new(
                                vec![cell[0], cell[1]],
                                RGBColor(120, 120, 120).stroke_width(1),
                            )))
                            .map_err(err)?;
                    }
                }
            }
        }
        // The boundary: an edge between two cells whose sides differ.
        let line = RED.stroke_width(3);
        let side = |i: usize, j: usize| map.side.get(i * ny + j).copied().flatten();
        let mut edges = Vec::new();
        for i in 0..nx {
            for j in 0..ny {
                let Some(a) = side(i, j) else { continue };
                if i + 1 < nx && side(i + 1, j).is_some_and(|b| b != a) {
                    let x = (i + 1) as f64;
                    edges.push(vec![(x, j as f64), (x, j as f64 + 1.0)]);
                }
                if j + 1 < ny && side(i, j + 1).is_some_and(|b| b != a) {
                    let y = (j + 1) as f64;
                    edges.push(vec![(i as f64, y), (i as f64 + 1.0, y)]);
                }
            }
        }
        chart
            .draw_series(edges.into_iter().map(|e| PathElement::new(e, line)))
            .map_err(err)?;
        let bar = bar.margin(60, 60, 10, 40);
        if map.pass_fail {
            // A key: the two colours a verdict takes.
            for (k, (v, text)) in [(1.0, "pass"), (0.0, "fail")].into_iter().enumerate() {
                let y = 40 * k as i32;
                bar.draw(&Rectangle::new([(0, y), (24, y + 24)], colour(v).filled()))
                    .map_err(err)?;
                bar.draw(&Text::new(text, (30, y + 5), font.clone()))
                    .map_err(err)?;
            }
        } else {
            // Colour bar, labelled at its ends and middle.
            let (_, bh) = bar.dim_in_pixel();
            let steps = 100;
            for s in 0..steps {
                let f = s as f64 / (steps - 1) as f64;
                let y0 = (bh as f64 * (1.0 - (s + 1) as f64 / steps as f64)) as i32;
                let y1 = (bh as f64 * (1.0 - s as f64 / steps as f64)) as i32;
                bar.draw(&Rectangle::new(
                    [(0, y0), (24, y1)],
                    colour(lo + f * (hi - lo)).filled(),
                ))
                .map_err(err)?;
            }
            for (f, y) in [(1.0, 0), (0.5, bh as i32 / 2), (0.0, bh as i32 - 12)] {
                let label = format!("{:.3}", crate::num::num(lo + f * (hi - lo)));
                bar.draw(&Text::new(label, (30, y), font.clone()))
                    .map_err(err)?;
            }
        }
        root.present().map_err(err)?;
    }
    encode_png(&buf, W, height)
}
