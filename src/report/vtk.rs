//! The body's surface at every snapshot as VTK files ParaView plays as an animation.
//!
//! One legacy-VTK POLYDATA file per snapshot (`snapshots/body-NNN.vtk`: the surface quads with
//! the snapshot's particle positions and their point values, e.g. α) and a `body.vtk.series`
//! file (ParaView's JSON file-series format) that gives each file its simulated time, so
//! opening the series shows the deformation on the time slider in seconds. ASCII with fixed
//! formatting and values in a `BTreeMap`'s order: same result, same bytes.

use crate::sim::SimResult;

/// `(file name, bytes)` of every snapshot's surface and the series file, for a body whose
/// surface is `quads` (particle indices into each snapshot's points). Snapshots whose point
/// count does not match the quads are skipped (none in a lattice result).
pub fn snapshot_series(result: &SimResult, quads: &[[usize; 4]]) -> Vec<(String, Vec<u8>)> {
    let mut files = Vec::new();
    let mut entries = Vec::new();
    for (k, s) in result.snapshots.iter().enumerate() {
        let n = s.points.len();
        if quads.iter().flatten().any(|&i| i >= n) {
            continue;
        }
        let name = format!("body-{k:03}.vtk");
        // Times to the microsecond: a sum of 0.1 s steps is 9.99999999999998, not 10.
        let time = (s.time * 1e6).round() / 1e6;
        let mut out = String::new();
        out.push_str("# vtk DataFile Version 3.0\n");
        out.push_str(&format!(
            "gelcad {} surface at t = {} s\nASCII\nDATASET POLYDATA\n",
            result.design.replace('\n', " "),
            time
        ));
        out.push_str(&format!("POINTS {n} double\n"));
        for p in &s.points {
            out.push_str(&format!("{:.6} {:.6} {:.6}\n", p[0], p[1], p[2]));
        }
        out.push_str(&format!("POLYGONS {} {}\n", quads.len(), quads.len() * 5));
        for q in quads {
            out.push_str(&format!("4 {} {} {} {}\n", q[0], q[1], q[2], q[3]));
        }
        let fields: Vec<(&String, &Vec<f64>)> =
            s.values.iter().filter(|(_, v)| v.len() == n).collect();
        if !fields.is_empty() {
            out.push_str(&format!("POINT_DATA {n}\n"));
            for (name, values) in fields {
                let name: String = name
                    .chars()
                    .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                    .collect();
                out.push_str(&format!("SCALARS {name} double 1\nLOOKUP_TABLE default\n"));
                for v in values {
                    out.push_str(&format!("{:.6e}\n", if v.is_finite() { *v } else { 0.0 }));
                }
            }
        }
        entries.push(format!("    {{ \"name\": \"{name}\", \"time\": {time} }}"));
        files.push((format!("snapshots/{name}"), out.into_bytes()));
    }
    if !entries.is_empty() {
        let series = format!(
            "{{\n  \"file-series-version\": \"1.0\",\n  \"files\": [\n{}\n  ]\n}}\n",
            entries.join(",\n")
        );
        files.push(("snapshots/body.vtk.series".to_string(), series.into_bytes()));
    }
    files
}
