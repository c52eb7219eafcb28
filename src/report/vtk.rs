//! The body's surface at every snapshot as VTK files ParaView plays as an animation.
//!
//! One legacy-VTK POLYDATA file per snapshot (`snapshots/body-NNN.vtk`: the surface quads with
//! the snapshot's particle positions and their point values, e.g. α) and a `body.vtk.series`
//! file (ParaView's JSON file-series format) that gives each file its simulated time, so
//! opening the series shows the deformation on the time slider in seconds. ASCII with fixed
//! formatting and values in a `BTreeMap`'s order: same result, same bytes.

use nalgebra::Point3;

use crate::geometry::mesh::{SurfaceFace, vtk_surface};
use crate::sim::SimResult;

/// `(file name, bytes)` of every snapshot's surface and the series file, for a body whose
/// surface is `faces` (particle indices into each snapshot's points). Snapshots whose point
/// count does not match the faces are skipped (none in a lattice result).
pub fn snapshot_series(result: &SimResult, faces: &[SurfaceFace]) -> Vec<(String, Vec<u8>)> {
    let mut files = Vec::new();
    let mut entries = Vec::new();
    for (k, s) in result.snapshots.iter().enumerate() {
        let n = s.points.len();
        if faces.iter().flat_map(|f| f.nodes).any(|i| i >= n) {
            continue;
        }
        let name = format!("body-{k:03}.vtk");
        // Times to the microsecond: a sum of 0.1 s steps is 9.99999999999998, not 10.
        let time = (s.time * 1e6).round() / 1e6;
        let title = format!("gelcad {} surface at t = {} s", result.design, time);
        let points: Vec<Point3<f64>> = s.points.iter().map(|p| Point3::from(*p)).collect();
        let values: Vec<(&str, &[f64])> = s
            .values
            .iter()
            .filter(|(_, v)| v.len() == n)
            .map(|(k, v)| (k.as_str(), v.as_slice()))
            .collect();
        let out = vtk_surface(&title, &points, faces, &[], &values);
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
