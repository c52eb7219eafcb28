//! Turning results into files people open: result.json, CSV time series, PNG plots and VTK.
//!
//! Everything here returns bytes; `output::Artifacts` decides when they reach the disk.

pub mod compare;
pub mod field;
mod heatmap;
pub mod page;
mod plot;
pub mod render;
mod units;
mod vtk;
mod vtu;

pub use heatmap::{Heatmap, plot_heatmap};
pub use plot::{
    ElectrodeMark, ObstacleMark, encode_png, plot_overlay, plot_series, plot_snapshots,
    register_font,
};
pub use units::{unit_of, with_unit};
pub use vtk::{mesh_files, vtk_surface, vtk_volume};
pub use vtu::snapshot_series;

use crate::body::BodyError;
use crate::design::LoadedDesign;
use crate::output::Artifacts;
use crate::sim::{ModelKind, SimResult};

/// Why a report could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The plotting back end failed (its own message).
    #[error("drawing {what}: {message}")]
    Plot { what: &'static str, message: String },
    /// The design's body could not be built for its mesh files.
    #[error(transparent)]
    Body(#[from] BodyError),
    /// The field could not be evaluated for a figure.
    #[error(transparent)]
    Field(#[from] crate::field::FieldError),
}

/// A simulation's files, as `outputs` asks: result.json always; series.csv, snapshots.csv and
/// the lattice's VTK series with `csv`; series.png and snapshots.png with `plots`.
pub fn result_files(loaded: &LoadedDesign, result: &SimResult) -> Result<Artifacts, ReportError> {
    let mut files = Artifacts::new();
    files.add("result.json", result_json(result));
    let outputs = &loaded.design.outputs;
    if outputs.csv {
        files.add("series.csv", series_csv(result));
        if !result.snapshots.is_empty() {
            files.add("snapshots.csv", snapshots_csv(result));
        }
        // A 3-D body's surface per snapshot, for ParaView (snapshots/body.pvd).
        if let Some(faces) = &result.surface {
            for (name, bytes) in snapshot_series(result, faces) {
                files.add(name, bytes);
            }
        }
    }
    if outputs.plots {
        let name = &loaded.design.name;
        let plot = |what| move |message| ReportError::Plot { what, message };
        let title = format!("{name} — {} model", result.model.name());
        let series = plot_series(
            result,
            &["tip_x", "tip_y", "tip_z", "tip_angle", "center_height"],
            &title,
        )
        .map_err(plot("series.png"))?;
        files.add("series.png", series);
        if !result.snapshots.is_empty() {
            if let (ModelKind::Lattice, Some(faces)) = (result.model, &result.surface) {
                let marks = electrode_marks(&loaded.design, result);
                let obstacles = obstacle_marks(&loaded.design);
                let scene = render::Scene {
                    result,
                    faces,
                    electrodes: &marks,
                    obstacles: &obstacles,
                };
                let frames = render::filmstrip_frames(result.snapshots.len(), 6);
                let views: Vec<render::View> = outputs.views.iter().map(|v| (*v).into()).collect();
                let title = format!("{name} — the body at {} times", frames.len());
                let colour = outputs.colour.into();
                files.add(
                    "snapshots.png",
                    render::filmstrip_png(&scene, &frames, &views, colour, &title)
                        .map_err(plot("snapshots.png"))?,
                );
                files.add(
                    "snapshots.svg",
                    render::filmstrip_svg(&scene, &frames, &views, colour, &title)
                        .map_err(plot("snapshots.svg"))?,
                );
                // With the default heights, the adsorption too.
                if colour == render::Colouring::Height {
                    files.add(
                        "snapshots-alpha.png",
                        render::filmstrip_png(
                            &scene,
                            &frames,
                            &views,
                            render::Colouring::Alpha,
                            &title,
                        )
                        .map_err(plot("snapshots-alpha.png"))?,
                    );
                }
                files.add(
                    "animation.gif",
                    render::animation_gif(
                        &scene,
                        &format!("{name} — {}", result.model.name()),
                        150,
                    )
                    .map_err(plot("animation.gif"))?,
                );
            } else {
                let title = format!("{name} — shape snapshots");
                files.add(
                    "snapshots.png",
                    plot_snapshots(result, &title).map_err(plot("snapshots.png"))?,
                );
            }
        }
    }
    Ok(files)
}

/// The least and greatest of `values` ((∞, −∞) when there are none; NaN is passed over).
pub(crate) fn min_max(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    values
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

/// `result.json`: the result contract of ARCHITECTURE.md, schema in docs/result-format.md.
pub fn result_json(result: &SimResult) -> Vec<u8> {
    let mut bytes = serde_json::to_vec_pretty(result).unwrap_or_else(|e| {
        // Serialising plain data with string keys cannot fail; say so loudly if it ever does.
        format!("{{\"error\": \"serialising the result failed: {e}\"}}").into_bytes()
    });
    bytes.push(b'\n');
    bytes
}

/// A CSV field, quoted when it holds a comma, quote or line break (RFC 4180).
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `program.csv` (`gelcad export-program`): the open-loop schedule a run followed, one row per
/// held interval — `start_s,end_s,step,label,cause,waveform`, then the potential of each
/// electrode by its label (V, `float` for an insulated one) or, for a uniform field,
/// `current_density` (mA/mm²). A waveform multiplies the row's values (its shape, frequency
/// in Hz and duty).
pub fn schedule_csv(
    design: &crate::design::Design,
    rows: &[crate::control::ScheduledStep],
) -> Vec<u8> {
    use crate::control::Drive;
    let plates = design.electrodes.plates();
    let mut out = String::from("start_s,end_s,step,label,cause,waveform");
    if plates.is_empty() {
        out.push_str(",current_density");
    }
    for p in &plates {
        out.push_str(&format!(",V_{}", p.label));
    }
    out.push('\n');
    for r in rows {
        let waveform = r.waveform.as_ref().map_or(String::new(), |w| {
            let shape = format!("{:?}", w.shape).to_lowercase();
            format!("{shape} {} Hz duty {}", w.frequency, w.duty)
        });
        // The run's clock sums its steps; hardware wants the times to the nanosecond.
        let t = |x: f64| (x * 1e9).round() / 1e9;
        out.push_str(&format!(
            "{},{},{},{},{},{}",
            t(r.start),
            t(r.end),
            r.step,
            csv_field(&r.label),
            csv_field(&r.cause),
            csv_field(&waveform)
        ));
        match &r.drive {
            Drive::CurrentDensity(i) => out.push_str(&format!(",{i}")),
            Drive::Potentials(v) => {
                for x in v {
                    match x {
                        Some(x) => out.push_str(&format!(",{x}")),
                        None => out.push_str(",float"),
                    }
                }
            }
            Drive::Off => {
                for _ in 0..plates.len().max(1) {
                    out.push_str(",0");
                }
            }
        }
        out.push('\n');
    }
    out.into_bytes()
}

/// `series.csv`: one row per time, one column per observable (header `t,<names...>`).
pub fn series_csv(result: &SimResult) -> Vec<u8> {
    let names: Vec<&String> = result.series.keys().collect();
    let mut out = String::from("t");
    for n in &names {
        out.push(',');
        out.push_str(n);
    }
    out.push('\n');
    for (k, t) in result.times.iter().enumerate() {
        out.push_str(&format!("{t}"));
        for n in &names {
            out.push_str(&format!(",{}", result.series[*n][k]));
        }
        out.push('\n');
    }
    out.into_bytes()
}

/// `snapshots.csv`: every snapshot point (`t,index,x,y,z,<values...>`).
pub fn snapshots_csv(result: &SimResult) -> Vec<u8> {
    let mut names: Vec<&String> = Vec::new();
    for s in &result.snapshots {
        for n in s.values.keys() {
            if !names.contains(&n) {
                names.push(n);
            }
        }
    }
    let mut out = String::from("t,index,x,y,z");
    for n in &names {
        out.push(',');
        out.push_str(n);
    }
    out.push('\n');
    for s in &result.snapshots {
        for (i, p) in s.points.iter().enumerate() {
            out.push_str(&format!("{},{i},{},{},{}", s.time, p[0], p[1], p[2]));
            for n in &names {
                match s.values.get(*n).and_then(|v| v.get(i)) {
                    Some(v) => out.push_str(&format!(",{v}")),
                    None => out.push(','),
                }
            }
            out.push('\n');
        }
    }
    out.into_bytes()
}

/// The electrodes above (or below) the body as `render` draws them: every horizontal plate's
/// outline and its potential when each snapshot of `result` was taken — the drive held just
/// before it, read from the run's switch log (`control::schedule`), so `until` events,
/// controllers and following operators are drawn as they happened. Empty when the layout has
/// no horizontal plates.
pub fn electrode_marks(design: &crate::design::Design, result: &SimResult) -> Vec<ElectrodeMark> {
    use crate::control::{Drive, schedule};
    use crate::field::layout_from_design;
    let Ok(Some(layout)) = layout_from_design(design) else {
        return Vec::new();
    };
    let end = result.times.last().copied().unwrap_or(0.0);
    let Ok(rows) = schedule(design, &result.switches, end) else {
        return Vec::new();
    };
    let plates = design.electrodes.plates();
    // The potentials by plate that made the shape at time t: those held just before t.
    let held = |t: f64| -> Option<Vec<Option<f64>>> {
        let row = rows
            .iter()
            .find(|r| r.start < t - 1e-9 && t <= r.end + 1e-9)
            .or(rows.first())?;
        let factor = row.waveform.as_ref().map_or(1.0, |w| {
            crate::control::program::waveform_value(w, (t - 1e-9 - row.start).max(0.0))
        });
        match &row.drive {
            Drive::Potentials(v) => Some(v.iter().map(|x| x.map(|x| x * factor)).collect()),
            _ => None,
        }
    };
    let at: Vec<Option<Vec<Option<f64>>>> = result.snapshots.iter().map(|s| held(s.time)).collect();
    let mut marks = Vec::new();
    for electrode in &layout.electrodes {
        // Upright cylinders have no plate outline for the top view.
        let Some(plate) = electrode.as_plate() else {
            continue;
        };
        let normal = plate.half_u.cross(&plate.half_v);
        if normal.norm() <= 0.0 || normal.z.abs() < 0.99 * normal.norm() {
            continue;
        }
        let (du, dv) = (plate.half_u, plate.half_v);
        let corners = [du + dv, du - dv, -du + dv, -du - dv];
        let xs = corners.iter().map(|c| plate.center.x + c.x);
        let ys = corners.iter().map(|c| plate.center.y + c.y);
        let min = [
            xs.clone().fold(f64::INFINITY, f64::min),
            ys.clone().fold(f64::INFINITY, f64::min),
        ];
        let max = [
            xs.fold(f64::NEG_INFINITY, f64::max),
            ys.fold(f64::NEG_INFINITY, f64::max),
        ];
        let plate_index = plates.iter().position(|p| p.label == electrode.label);
        let volts = at
            .iter()
            .map(|v| {
                v.as_ref()
                    .zip(plate_index)
                    .and_then(|(v, k)| v.get(k).copied().flatten())
            })
            .collect();
        marks.push(ElectrodeMark {
            label: electrode.label.clone(),
            min,
            max,
            volts,
        });
    }
    marks
}

/// The design's obstacles as [`plot_body_snapshots`] outlines them: a cylinder is a circle in
/// the view across its axis and a rectangle in the others, a ball a circle, a box a rectangle.
/// Centres with two components rest on the floor, as in the lattice world
/// (`body::lattice::world`).
pub fn obstacle_marks(design: &crate::design::Design) -> Vec<ObstacleMark> {
    use crate::design::Obstacle;
    let on_floor = |c: &[f64], r: f64| match c {
        [x, y] => [*x, *y, r],
        [x, y, z, ..] => [*x, *y, *z],
        _ => [0.0, 0.0, r],
    };
    // (centre, half extents, which views are round: top, side x–z, side y–z).
    let shapes = design.environment.obstacles.iter().map(|o| match o {
        Obstacle::Cylinder(c) => {
            let axis = c.axis.unit();
            let k = (0..3).find(|&k| axis[k] != 0.0).unwrap_or(2);
            let mut half = [c.radius; 3];
            half[k] = 0.5 * c.length;
            (
                on_floor(&c.center, c.radius),
                half,
                [k == 2, k == 1, k == 0],
            )
        }
        Obstacle::Sphere(sp) => (on_floor(&sp.center, sp.radius), [sp.radius; 3], [true; 3]),
        Obstacle::Box(b) => (b.center, b.size.map(|a| 0.5 * a), [false; 3]),
    });
    let outline = |c: [f64; 3], half: [f64; 3], (p, q): (usize, usize), round: bool| {
        if round {
            (0..=48)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / 48.0;
                    [c[p] + half[p] * a.cos(), c[q] + half[q] * a.sin()]
                })
                .collect()
        } else {
            [
                (-1.0, -1.0),
                (1.0, -1.0),
                (1.0, 1.0),
                (-1.0, 1.0),
                (-1.0, -1.0),
            ]
            .iter()
            .map(|(u, v)| [c[p] + u * half[p], c[q] + v * half[q]])
            .collect()
        }
    };
    shapes
        .zip(&design.environment.obstacles)
        .map(|((c, half, round), o)| ObstacleMark {
            top: outline(c, half, (0, 1), round[0]),
            side: [
                outline(c, half, (0, 2), round[1]),
                outline(c, half, (1, 2), round[2]),
            ],
            solid: solid(o, c, half),
        })
        .collect()
}

/// An obstacle's surface as quads (world mm) for the isometric view: a cylinder's side in 32
/// strips and its caps in four rings of 32, a ball in 12 × 24 patches, a box's six faces.
fn solid(o: &crate::design::Obstacle, c: [f64; 3], half: [f64; 3]) -> Vec<[[f64; 3]; 4]> {
    use crate::design::Obstacle;
    use std::f64::consts::{PI, TAU};
    let at = |i: usize, j: usize, k: usize, a: f64, b: f64, s: f64| {
        let mut p = c;
        p[i] += a;
        p[j] += b;
        p[k] += s;
        p
    };
    match o {
        Obstacle::Cylinder(cy) => {
            let axis = cy.axis.unit();
            let k = (0..3).find(|&k| axis[k] != 0.0).unwrap_or(2);
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            let (r, l) = (cy.radius, half[k]);
            let ring = |n: usize| {
                let a = TAU * n as f64 / 32.0;
                (r * a.cos(), r * a.sin())
            };
            let mut q = Vec::new();
            for n in 0..32 {
                let ((a0, b0), (a1, b1)) = (ring(n), ring(n + 1));
                q.push([
                    at(i, j, k, a0, b0, -l),
                    at(i, j, k, a1, b1, -l),
                    at(i, j, k, a1, b1, l),
                    at(i, j, k, a0, b0, l),
                ]);
                // Caps in four rings: small quads keep the painter's order right against a
                // strip lying on the cylinder.
                for s in [-l, l] {
                    for m in 0..4 {
                        let (f0, f1) = (m as f64 / 4.0, (m + 1) as f64 / 4.0);
                        q.push([
                            at(i, j, k, f0 * a0, f0 * b0, s),
                            at(i, j, k, f1 * a0, f1 * b0, s),
                            at(i, j, k, f1 * a1, f1 * b1, s),
                            at(i, j, k, f0 * a1, f0 * b1, s),
                        ]);
                    }
                }
            }
            q
        }
        Obstacle::Sphere(sp) => {
            let r = sp.radius;
            let point = |lat: usize, lon: usize| {
                let (t, f) = (PI * lat as f64 / 12.0, TAU * lon as f64 / 24.0);
                [
                    c[0] + r * t.sin() * f.cos(),
                    c[1] + r * t.sin() * f.sin(),
                    c[2] + r * t.cos(),
                ]
            };
            (0..12)
                .flat_map(|a| (0..24).map(move |b| (a, b)))
                .map(|(a, b)| {
                    [
                        point(a, b),
                        point(a + 1, b),
                        point(a + 1, b + 1),
                        point(a, b + 1),
                    ]
                })
                .collect()
        }
        Obstacle::Box(_) => {
            let corner = |sx: f64, sy: f64, sz: f64| {
                [
                    c[0] + sx * half[0],
                    c[1] + sy * half[1],
                    c[2] + sz * half[2],
                ]
            };
            let mut q = Vec::new();
            for k in 0..3 {
                for s in [-1.0, 1.0] {
                    let p = |u: f64, v: f64| {
                        let mut e = [0.0; 3];
                        e[k] = s;
                        e[(k + 1) % 3] = u;
                        e[(k + 2) % 3] = v;
                        corner(e[0], e[1], e[2])
                    };
                    q.push([p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0)]);
                }
            }
            q
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Snapshot;

    fn starfish() -> crate::design::LoadedDesign {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("designs")
            .join("starfish-turnover.toml");
        crate::design::load_file(&path, &[]).expect("shipped design")
    }

    fn snapshot(time: f64, lift: f64) -> Snapshot {
        Snapshot {
            time,
            points: (0..40)
                .map(|i| {
                    let (x, y) = ((i % 8) as f64 - 11.0, (i / 8) as f64 - 10.0);
                    [x, y, 0.5 + lift * (1.0 - (x + 7.5).abs() / 4.0)]
                })
                .collect(),
            values: Default::default(),
        }
    }

    #[test]
    fn obstacle_outlines_follow_the_shapes() {
        // curl-m2's spacer: a cylinder along y on the floor (radius 1.75 mm, 5 mm long, centre
        // at x = 0): a circle about (0, 1.75) in the x–z view, a 3.5 × 5 mm rectangle from
        // above and a 5 × 3.5 mm one in the y–z view (reference: the construction).
        let loaded = crate::design::load_bytes(
            "curl-m2",
            include_str!("../../designs/curl-m2.toml").as_bytes(),
            &[],
        )
        .unwrap();
        let marks = obstacle_marks(&loaded.design);
        assert_eq!(marks.len(), 1);
        let m = &marks[0];
        assert!(
            m.side[0]
                .iter()
                .all(|p| (p[0].hypot(p[1] - 1.75) - 1.75).abs() < 1e-12)
        );
        let extent = |pts: &[[f64; 2]], k: usize| {
            let v = pts.iter().map(|p| p[k]);
            v.clone().fold(f64::NEG_INFINITY, f64::max) - v.fold(f64::INFINITY, f64::min)
        };
        assert_eq!((extent(&m.top, 0), extent(&m.top, 1)), (3.5, 5.0));
        // Its surface for the isometric view: 32 side strips and two caps of 4 rings × 32, every
        // corner on the cylinder (radius 1.75 about y = 0.. along y, z = 1.75) or its caps.
        assert_eq!(m.solid.len(), 32 + 2 * 4 * 32);
        for p in m.solid.iter().flatten() {
            assert!(p[0].hypot(p[2] - 1.75) <= 1.75 + 1e-12 && p[1].abs() <= 2.5 + 1e-12);
        }
        assert_eq!((extent(&m.side[1], 0), extent(&m.side[1], 1)), (5.0, 3.5));
    }

    #[test]
    fn electrode_marks_follow_the_starfish_program() {
        // Reference: designs/starfish-turnover.toml — E21, E32, E43 at −10 V for the first
        // 40 s, then E12, E23, E34 at −10 V for 20 s; every other plate +10 V. The 4 × 4
        // matrix is 10 mm plates at a 15 mm pitch centred on the origin: E32 spans
        // x ∈ [−12.5, −2.5], y ∈ [−12.5, −2.5] (row 3 from the north, column 2 from the west).
        let loaded = starfish();
        let mut result = SimResult::new(&loaded, ModelKind::Lattice, "test".into(), 0.1);
        for t in [0.0, 40.0, 50.0, 60.0] {
            result.snapshots.push(snapshot(t, 1.0));
        }
        result.times = vec![0.0, 60.0];
        let switch = |time, from, to| crate::control::Switch {
            time,
            from,
            to,
            cause: "duration".into(),
            placed_at: None,
            polarity: None,
        };
        result.switches = vec![switch(40.0, 0, Some(1)), switch(60.0, 1, None)];
        let marks = electrode_marks(&loaded.design, &result);
        assert_eq!(marks.len(), 16);
        let get = |label: &str| marks.iter().find(|m| m.label == label).expect(label);
        let e32 = get("E32");
        for (got, want) in e32.min.iter().zip([-12.5, -12.5]) {
            assert!((got - want).abs() < 1e-9, "E32 min {:?}", e32.min);
        }
        for (got, want) in e32.max.iter().zip([-2.5, -2.5]) {
            assert!((got - want).abs() < 1e-9, "E32 max {:?}", e32.max);
        }
        // The shape at 40 s was made by the first pattern; 50 and 60 s by the second.
        assert_eq!(
            e32.volts,
            vec![Some(-10.0), Some(-10.0), Some(10.0), Some(10.0)]
        );
        assert_eq!(
            get("E23").volts,
            vec![Some(10.0), Some(10.0), Some(-10.0), Some(-10.0)]
        );
    }

    #[test]
    fn the_body_filmstrip_is_a_deterministic_png_and_svg() {
        let loaded = starfish();
        let mut result = SimResult::new(&loaded, ModelKind::Lattice, "test".into(), 0.1);
        for (k, t) in [0.0, 20.0, 40.0, 60.0, 80.0].iter().enumerate() {
            result.snapshots.push(snapshot(*t, k as f64));
        }
        result.times = vec![0.0, 80.0];
        // The 8 × 5 grid of `snapshot` as quads.
        let faces: Vec<crate::geometry::mesh::SurfaceFace> = (0..4)
            .flat_map(|r| (0..7).map(move |c| (r, c)))
            .map(|(r, c)| crate::geometry::mesh::SurfaceFace {
                nodes: [
                    r * 8 + c,
                    r * 8 + c + 1,
                    (r + 1) * 8 + c + 1,
                    (r + 1) * 8 + c,
                ],
                tag: crate::geometry::mesh::FaceTag::Top,
            })
            .collect();
        let marks = electrode_marks(&loaded.design, &result);
        let scene = render::Scene {
            result: &result,
            faces: &faces,
            electrodes: &marks,
            obstacles: &[],
        };
        let frames = render::filmstrip_frames(result.snapshots.len(), 6);
        let views = [render::View::Iso, render::View::Side, render::View::Top];
        let png = |c| render::filmstrip_png(&scene, &frames, &views, c, "test").expect("png");
        let a = png(render::Colouring::Height);
        assert_eq!(a, png(render::Colouring::Height), "same result, same bytes");
        assert_eq!(&a[..8], b"\x89PNG\r\n\x1a\n");
        assert_ne!(a, png(render::Colouring::Alpha));
        let svg = render::filmstrip_svg(&scene, &frames, &views, render::Colouring::Height, "t")
            .expect("svg");
        let svg = String::from_utf8(svg).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("<polygon"));
        let gif = render::animation_gif(&scene, "test", 100).expect("gif");
        assert_eq!(&gif[..6], b"GIF89a");
        assert_eq!(gif, render::animation_gif(&scene, "test", 100).unwrap());
    }
}
