//! Binary STL through stl_io, with true unit facet normals computed from the `f32` vertices as
//! written (some slicers and CAM tools hang on zero normals, and admesh counts any normal that
//! disagrees with the vertex order as a repair).

use stl_io::{Normal, Triangle, Vertex};

use super::mesh::{Mesh, norm};

/// The mesh as binary STL bytes: 80-byte zero header, count, facets. Deterministic.
pub fn to_bytes(mesh: &Mesh) -> Vec<u8> {
    let facets: Vec<Triangle> = (0..mesh.triangles.len())
        .map(|t| {
            let n = mesh.area_vector(t);
            let len = norm(n);
            let unit = n.map(|c| (c / len) as f32);
            Triangle {
                normal: Normal::new(unit),
                vertices: mesh.triangles[t].map(|i| Vertex::new(mesh.vertices[i as usize])),
            }
        })
        .collect();
    let mut out = Vec::with_capacity(84 + 50 * facets.len());
    // Writing into a Vec cannot fail.
    let _ = stl_io::write_stl(&mut out, facets.iter());
    out
}
