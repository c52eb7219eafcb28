//! Legacy VTK files for ParaView: the body's lattice and surface at rest (`gelcad mesh`).
//! ASCII with fixed formatting: same design, same bytes. A run's snapshots are VTK XML
//! (`vtu`).

use nalgebra::Point3;

use crate::body::BodyError;
use crate::design::LoadedDesign;
use crate::geometry::mesh::{Mesh, SurfaceFace};
use crate::geometry::{Frame, GelShape};
use crate::output::Artifacts;

/// `gelcad mesh`: the design's lattice, placed in the world, as `lattice.vtk` (hexahedra, with
/// each node's layer) and `surface.vtk` (surface quads tagged top 0, bottom 1, side 2).
pub fn mesh_files(loaded: &LoadedDesign) -> Result<Artifacts, BodyError> {
    let design = &loaded.design;
    let shape = GelShape::from_gel(&design.gel)?;
    let mesh = Mesh::for_design(&shape, &design.simulate)?;
    let frame = Frame::of(&design.gel.placement, &shape)?;
    let world: Vec<Point3<f64>> = mesh.nodes.iter().map(|p| frame.to_world(*p)).collect();
    let title = format!(
        "gelcad lattice of {} ({} particles, {} layers, spacing {:.4} x {:.4} mm)",
        design.name,
        mesh.nodes.len(),
        mesh.layers,
        mesh.spacing[0],
        mesh.spacing[1]
    );
    let layer: Vec<f64> = (0..mesh.nodes.len())
        .map(|n| (n % mesh.layers) as f64)
        .collect();
    let mut files = Artifacts::new();
    let volume = vtk_volume(&title, &world, &mesh.cells, &[("layer", &layer)]);
    files.add("lattice.vtk", volume.into_bytes());
    let surface = vtk_surface(&title, &world, &mesh.faces, &[], &[]);
    files.add("surface.vtk", surface.into_bytes());
    Ok(files)
}

/// The lattice (hexahedra) as a legacy ASCII VTK unstructured grid, with optional per-node
/// scalars.
pub fn vtk_volume(
    title: &str,
    x: &[Point3<f64>],
    cells: &[[usize; 8]],
    point_scalars: &[(&str, &[f64])],
) -> String {
    let mut s = String::new();
    vtk_header(&mut s, title, x);
    s.push_str(&format!("CELLS {} {}\n", cells.len(), cells.len() * 9));
    for c in cells {
        s.push('8');
        for n in c {
            s.push_str(&format!(" {n}"));
        }
        s.push('\n');
    }
    s.push_str(&format!("CELL_TYPES {}\n", cells.len()));
    for _ in cells {
        s.push_str("12\n");
    }
    vtk_point_data(&mut s, x.len(), point_scalars);
    s
}

/// Surface quads as legacy ASCII VTK polydata: the face tag (0 top, 1 bottom, 2 side) and any
/// per-face scalars as cell data, per-node scalars as point data (also one frame of a run's
/// snapshot series).
pub fn vtk_surface(
    title: &str,
    x: &[Point3<f64>],
    faces: &[SurfaceFace],
    face_scalars: &[(&str, &[f64])],
    point_scalars: &[(&str, &[f64])],
) -> String {
    let mut s = String::new();
    s.push_str("# vtk DataFile Version 3.0\n");
    s.push_str(&format!(
        "{}\nASCII\nDATASET POLYDATA\n",
        title.replace('\n', " ")
    ));
    vtk_points(&mut s, x);
    s.push_str(&format!("POLYGONS {} {}\n", faces.len(), faces.len() * 5));
    for f in faces {
        s.push('4');
        for n in f.nodes {
            s.push_str(&format!(" {n}"));
        }
        s.push('\n');
    }
    s.push_str(&format!(
        "CELL_DATA {}\nSCALARS face_tag int 1\nLOOKUP_TABLE default\n",
        faces.len()
    ));
    for f in faces {
        s.push_str(&format!("{}\n", f.tag.code()));
    }
    for (name, values) in face_scalars {
        scalar_block(&mut s, name, values);
    }
    vtk_point_data(&mut s, x.len(), point_scalars);
    s
}

fn vtk_header(s: &mut String, title: &str, x: &[Point3<f64>]) {
    s.push_str("# vtk DataFile Version 3.0\n");
    s.push_str(&format!(
        "{}\nASCII\nDATASET UNSTRUCTURED_GRID\n",
        title.replace('\n', " ")
    ));
    vtk_points(s, x);
}

fn vtk_points(s: &mut String, x: &[Point3<f64>]) {
    s.push_str(&format!("POINTS {} double\n", x.len()));
    for p in x {
        s.push_str(&format!("{:.6} {:.6} {:.6}\n", p.x, p.y, p.z));
    }
}

fn vtk_point_data(s: &mut String, n: usize, scalars: &[(&str, &[f64])]) {
    if scalars.is_empty() {
        return;
    }
    s.push_str(&format!("POINT_DATA {n}\n"));
    for (name, values) in scalars {
        scalar_block(s, name, values);
    }
}

/// A value's name as VTK readers take it, legacy and XML alike: letters, digits and `_`.
pub(super) fn array_name(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

fn scalar_block(s: &mut String, name: &str, values: &[f64]) {
    let name = array_name(name);
    s.push_str(&format!("SCALARS {name} double 1\nLOOKUP_TABLE default\n"));
    for v in values {
        s.push_str(&format!("{v:.6e}\n"));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::GelShape;
    use crate::geometry::mesh::Mesh;

    const STRIP: &str = "outline = { kind = \"rectangle\", length = 16.0, width = 4.0 }\n\
        thickness = { kind = \"uniform\", value = 1.0 }\nplacement = { on = \"floor\" }";

    fn shape(gel: &str) -> GelShape {
        let text = format!(
            "name = \"t\"\n[gel]\n{gel}\n[electrodes]\nkind = \"uniform\"\n\
             [[program.step]]\ncurrent_density = 0.1\nduration = 1.0\n"
        );
        let loaded =
            crate::design::load_bytes("t.toml", text.as_bytes(), &[]).expect("valid design");
        GelShape::from_gel(&loaded.design.gel).expect("valid shape")
    }

    #[test]
    fn vtk_is_deterministic() {
        let m = Mesh::build(&shape(STRIP), 1.0, 2).unwrap();
        let surface = || vtk_surface("strip", &m.nodes, &m.faces, &[], &[]);
        let text = surface();
        assert_eq!(text, surface());
        assert!(text.starts_with("# vtk DataFile Version 3.0\nstrip\nASCII\nDATASET POLYDATA\n"));
        assert!(text.contains(&format!("POINTS {} double", m.nodes.len())));
        let text = vtk_volume("strip", &m.nodes, &m.cells, &[]);
        assert!(text.contains("CELL_TYPES 64"));
    }
}
