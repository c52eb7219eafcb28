//! Mesh validity, checked on exactly what is written: closed, 2-manifold, consistently and
//! outwardly oriented, no degenerate triangles, finite unit normals.
//!
//! Two independent judges: our own edge-use counting (every directed edge once, its reverse
//! once; every vertex's fan a single disk; each connected shell of positive volume) and parry3d's
//! half-edge topology, which rejects meshes whose neighbours disagree in orientation.

use std::collections::HashMap;

use parry3d::math::Vector;
use parry3d::shape::{TriMesh, TriMeshFlags};
use serde::Serialize;

use super::mesh::{Mesh, norm};

/// Smallest triangle area accepted, mm². Well above `f32` rounding of coordinates up to ~1 m,
/// far below any triangle the builders make on purpose.
const MIN_AREA: f64 = 1e-10;

/// What the validity check found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshCheck {
    pub triangles: usize,
    pub vertices: usize,
    pub shells: usize,
    /// Signed volume, mm³ (positive: outward normals).
    pub volume: f64,
    /// Problems; empty when the mesh is valid.
    pub problems: Vec<String>,
}

impl MeshCheck {
    pub fn ok(&self) -> bool {
        self.problems.is_empty()
    }
}

/// Checks `mesh`; never panics, reports at most a few examples of each problem.
pub fn check(mesh: &Mesh) -> MeshCheck {
    let mut problems = Vec::new();
    let n = mesh.triangles.len();
    if n == 0 {
        problems.push("the mesh has no triangles".into());
    }
    // Degenerate triangles and normals.
    let mut degenerate = Vec::new();
    for t in 0..n {
        let [a, b, c] = mesh.triangles[t];
        let av = mesh.area_vector(t);
        let len = norm(av);
        let unit_ok = len.is_finite() && {
            let u = av.map(|c| (c / len) as f32);
            let l = (u.iter().map(|c| f64::from(*c).powi(2)).sum::<f64>()).sqrt();
            (l - 1.0).abs() < 1e-5
        };
        if a == b || b == c || a == c || 0.5 * len < MIN_AREA || !unit_ok {
            degenerate.push(t);
        }
    }
    if !degenerate.is_empty() {
        problems.push(format!(
            "{} degenerate triangles (repeated vertex or area below {MIN_AREA} mm²), e.g. #{}",
            degenerate.len(),
            degenerate[0]
        ));
    }
    // Directed edge uses.
    let mut uses: HashMap<[u32; 2], u32> = HashMap::with_capacity(3 * n);
    for t in &mesh.triangles {
        for k in 0..3 {
            *uses.entry([t[k], t[(k + 1) % 3]]).or_default() += 1;
        }
    }
    let (mut twice, mut open, mut flipped) = (0usize, 0usize, 0usize);
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let fwd = uses[&[a, b]];
            let back = uses.get(&[b, a]).copied().unwrap_or(0);
            if fwd > 1 {
                flipped += 1;
            } else if back == 0 {
                open += 1;
            } else if back > 1 {
                twice += 1;
            }
        }
    }
    if open > 0 {
        problems.push(format!("{open} boundary edges: the surface is not closed"));
    }
    if flipped > 0 {
        problems.push(format!(
            "{flipped} edges used twice in the same direction: neighbouring triangles disagree \
             in orientation, or more than two triangles meet at an edge"
        ));
    }
    if twice > 0 {
        problems.push(format!("{twice} edges shared by more than two triangles"));
    }
    // Vertex fans: around each vertex, triangle (v, a, b) maps a → b; a single cycle is a disk.
    let mut fans: HashMap<u32, Vec<(u32, u32)>> = HashMap::new();
    for t in &mesh.triangles {
        for k in 0..3 {
            fans.entry(t[k])
                .or_default()
                .push((t[(k + 1) % 3], t[(k + 2) % 3]));
        }
    }
    let mut pinched = 0usize;
    for (_, fan) in fans.iter() {
        let next: HashMap<u32, u32> = fan.iter().copied().collect();
        if next.len() != fan.len() {
            pinched += 1;
            continue;
        }
        let mut seen = 1usize;
        let start = fan[0].0;
        let mut cur = fan[0].1;
        while cur != start && seen <= fan.len() {
            match next.get(&cur) {
                Some(&nx) => cur = nx,
                None => break,
            }
            seen += 1;
        }
        if cur != start || seen != fan.len() {
            pinched += 1;
        }
    }
    if pinched > 0 {
        problems.push(format!(
            "{pinched} non-manifold vertices (their triangles do not form one disk)"
        ));
    }
    // Shells and their volumes.
    let shells = shells(mesh);
    for (k, v) in shells.iter().enumerate() {
        if *v <= 0.0 {
            problems.push(format!(
                "shell {k} has volume {v:.6} mm³: its normals point inward"
            ));
        }
    }
    // parry3d's own topology.
    if n > 0 {
        let vertices: Vec<Vector> = mesh
            .vertices
            .iter()
            .map(|v| Vector::new(v[0], v[1], v[2]))
            .collect();
        match TriMesh::new(vertices, mesh.triangles.clone()) {
            Ok(mut tm) => {
                if let Err(e) = tm.set_flags(
                    TriMeshFlags::HALF_EDGE_TOPOLOGY
                        | TriMeshFlags::ORIENTED
                        | TriMeshFlags::CONNECTED_COMPONENTS,
                ) {
                    problems.push(format!("parry3d topology: {e}"));
                }
            }
            Err(e) => problems.push(format!("parry3d: {e}")),
        }
    }
    MeshCheck {
        triangles: n,
        vertices: mesh.vertices.len(),
        shells: shells.len(),
        volume: mesh.volume(),
        problems,
    }
}

/// Signed volume of each connected shell (triangles sharing vertices), in order of first
/// triangle.
fn shells(mesh: &Mesh) -> Vec<f64> {
    let nv = mesh.vertices.len();
    let mut parent: Vec<u32> = (0..nv as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    for t in &mesh.triangles {
        let r0 = find(&mut parent, t[0]);
        for &v in &t[1..] {
            let r = find(&mut parent, v);
            if r != r0 {
                parent[r as usize] = r0;
            }
        }
    }
    let mut order: HashMap<u32, usize> = HashMap::new();
    let mut vols: Vec<f64> = Vec::new();
    let o = {
        let b = mesh.bounds();
        [0, 1, 2].map(|k| 0.5 * (b.min[k] + b.max[k]))
    };
    for t in &mesh.triangles {
        let r = find(&mut parent, t[0]);
        let next = vols.len();
        let k = *order.entry(r).or_insert(next);
        if k == vols.len() {
            vols.push(0.0);
        }
        let [a, b, c] = t.map(|i| {
            let p = mesh.point(i);
            [p[0] - o[0], p[1] - o[1], p[2] - o[2]]
        });
        vols[k] += super::mesh::dot(a, super::mesh::cross(b, c)) / 6.0;
    }
    vols
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> Mesh {
        let v = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
            [0.0, 1.0, 1.0],
        ];
        let t = vec![
            [0, 2, 1],
            [0, 3, 2],
            [4, 5, 6],
            [4, 6, 7],
            [0, 1, 5],
            [0, 5, 4],
            [1, 2, 6],
            [1, 6, 5],
            [2, 3, 7],
            [2, 7, 6],
            [3, 0, 4],
            [3, 4, 7],
        ];
        Mesh {
            vertices: v.to_vec(),
            triangles: t,
        }
    }

    #[test]
    fn a_cube_passes_with_unit_volume() {
        let c = check(&cube());
        assert!(c.ok(), "{:?}", c.problems);
        assert!((c.volume - 1.0).abs() < 1e-12);
        assert_eq!(c.shells, 1);
    }

    #[test]
    fn a_flipped_triangle_is_caught() {
        let mut m = cube();
        m.triangles[3] = [4, 7, 6];
        let c = check(&m);
        assert!(
            c.problems.iter().any(|p| p.contains("same direction")),
            "{:?}",
            c.problems
        );
        assert!(
            c.problems.iter().any(|p| p.contains("parry3d")),
            "{:?}",
            c.problems
        );
    }

    #[test]
    fn a_missing_triangle_is_caught() {
        let mut m = cube();
        m.triangles.pop();
        let c = check(&m);
        assert!(
            c.problems.iter().any(|p| p.contains("not closed")),
            "{:?}",
            c.problems
        );
    }

    #[test]
    fn an_inside_out_mesh_is_caught() {
        let mut m = cube();
        for t in &mut m.triangles {
            t.swap(1, 2);
        }
        let c = check(&m);
        assert!(
            c.problems.iter().any(|p| p.contains("inward")),
            "{:?}",
            c.problems
        );
    }

    #[test]
    fn a_degenerate_triangle_is_caught() {
        let mut m = cube();
        m.vertices.push([0.5, 0.0, 0.0]);
        // Split the bottom-front edge's triangle with a zero-area sliver along the edge.
        m.triangles.push([0, 8, 1]);
        let c = check(&m);
        assert!(
            c.problems.iter().any(|p| p.contains("degenerate")),
            "{:?}",
            c.problems
        );
    }
}
