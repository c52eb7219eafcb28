//! A run's body for ParaView: the surface at every snapshot as a VTK XML unstructured grid
//! (`snapshots/body-NNN.vtu`) and a `.pvd` collection giving each file its simulated time, so
//! opening `body.pvd` shows the deformation on the time slider in seconds.
//!
//! Each `.vtu` holds the snapshot's particle positions (world mm), the surface quads (VTK_QUAD)
//! with their face tag (0 top, 1 bottom, 2 side) as cell data, and as point data every per-node
//! value the model recorded (the lattice: `alpha`, `surface_strain`) plus `velocity`, mm/s, the
//! mean over the interval since the previous snapshot (zero at the first). ASCII, numbers in
//! Rust's shortest round-trip form, values in the snapshot's `BTreeMap` order: the same result
//! gives the same bytes, and a reader gets back exactly the result's numbers.

use std::fmt::Write as _;

use crate::geometry::mesh::SurfaceFace;
use crate::sim::SimResult;

/// VTK's cell type number of a four-node polygon.
const VTK_QUAD: u8 = 9;

/// `(file name, bytes)` of every snapshot's surface and of the collection, for a body whose
/// surface is `faces` (indices into each snapshot's points). Snapshots whose point count does
/// not match the faces are skipped (none in a lattice result).
pub fn snapshot_series(result: &SimResult, faces: &[SurfaceFace]) -> Vec<(String, Vec<u8>)> {
    let mut files = Vec::new();
    let mut entries = String::new();
    let mut previous: Option<(f64, &[[f64; 3]])> = None;
    for (k, s) in result.snapshots.iter().enumerate() {
        let n = s.points.len();
        if faces.iter().flat_map(|f| f.nodes).any(|i| i >= n) {
            continue;
        }
        let velocity: Vec<[f64; 3]> = match previous {
            Some((t0, p0)) if p0.len() == n && s.time > t0 => s
                .points
                .iter()
                .zip(p0)
                .map(|(p, q)| [0, 1, 2].map(|c| (p[c] - q[c]) / (s.time - t0)))
                .collect(),
            _ => vec![[0.0; 3]; n],
        };
        previous = Some((s.time, &s.points));
        let values: Vec<(&str, &[f64])> = s
            .values
            .iter()
            .filter(|(_, v)| v.len() == n)
            .map(|(k, v)| (k.as_str(), v.as_slice()))
            .collect();
        let name = format!("body-{k:03}.vtu");
        files.push((
            format!("snapshots/{name}"),
            surface_vtu(&s.points, faces, &values, &velocity).into_bytes(),
        ));
        // Times to the microsecond: a sum of 0.1 s steps is 9.99999999999998, not 10.
        let time = (s.time * 1e6).round() / 1e6;
        let _ = writeln!(
            entries,
            "    <DataSet timestep=\"{time}\" group=\"\" part=\"0\" file=\"{name}\"/>"
        );
    }
    if !entries.is_empty() {
        let pvd = format!(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" \
             byte_order=\"LittleEndian\">\n  <Collection>\n{entries}  </Collection>\n</VTKFile>\n"
        );
        files.push(("snapshots/body.pvd".to_string(), pvd.into_bytes()));
    }
    files
}

/// One surface as a `.vtu` document.
fn surface_vtu(
    points: &[[f64; 3]],
    faces: &[SurfaceFace],
    values: &[(&str, &[f64])],
    velocity: &[[f64; 3]],
) -> String {
    let mut s = String::new();
    s.push_str(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" \
         byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n",
    );
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        points.len(),
        faces.len()
    );
    s.push_str("      <PointData Vectors=\"velocity\">\n");
    for (name, v) in values {
        array(
            &mut s,
            "Float64",
            &super::vtk::array_name(name),
            1,
            v.iter(),
        );
    }
    array(
        &mut s,
        "Float64",
        "velocity",
        3,
        velocity.iter().flat_map(|v| v.iter()),
    );
    s.push_str("      </PointData>\n      <CellData Scalars=\"face_tag\">\n");
    array(
        &mut s,
        "Int32",
        "face_tag",
        1,
        faces.iter().map(|f| f.tag.code()),
    );
    s.push_str("      </CellData>\n      <Points>\n");
    array(
        &mut s,
        "Float64",
        "Points",
        3,
        points.iter().flat_map(|p| p.iter()),
    );
    s.push_str("      </Points>\n      <Cells>\n");
    array(
        &mut s,
        "Int64",
        "connectivity",
        1,
        faces.iter().flat_map(|f| f.nodes),
    );
    array(
        &mut s,
        "Int64",
        "offsets",
        1,
        (1..=faces.len()).map(|k| 4 * k),
    );
    array(&mut s, "UInt8", "types", 1, faces.iter().map(|_| VTK_QUAD));
    s.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    s
}

/// One `<DataArray>`, its values on lines of up to 12 (`components` per tuple).
fn array<T: std::fmt::Display>(
    s: &mut String,
    kind: &str,
    name: &str,
    components: usize,
    values: impl Iterator<Item = T>,
) {
    // One component is VTK's default; readers then give a flat array.
    let components = if components > 1 {
        format!(" NumberOfComponents=\"{components}\"")
    } else {
        String::new()
    };
    let _ = writeln!(
        s,
        "        <DataArray type=\"{kind}\" Name=\"{name}\"{components} format=\"ascii\">"
    );
    for (k, v) in values.enumerate() {
        s.push_str(if k % 12 == 0 { "          " } else { " " });
        let _ = write!(s, "{v}");
        if k % 12 == 11 {
            s.push('\n');
        }
    }
    if !s.ends_with('\n') {
        s.push('\n');
    }
    s.push_str("        </DataArray>\n");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::FaceTag;

    #[test]
    fn a_quad_and_its_velocity() {
        let faces = [SurfaceFace {
            nodes: [0, 1, 2, 3],
            tag: FaceTag::Top,
        }];
        let pts = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let text = surface_vtu(
            &pts,
            &faces,
            &[("alpha", &[0.1, 0.2, 0.3, 0.4])],
            &[[0.5, 0.0, -1.0]; 4],
        );
        assert!(text.contains("<Piece NumberOfPoints=\"4\" NumberOfCells=\"1\">"));
        assert!(text.contains("          0 1 2 3\n"));
        assert!(text.contains("Name=\"types\" format=\"ascii\">\n          9\n"));
        assert!(text.contains("          0.1 0.2 0.3 0.4\n"));
        assert!(text.contains("          0.5 0 -1 0.5 0 -1 0.5 0 -1 0.5 0 -1\n"));
    }
}
