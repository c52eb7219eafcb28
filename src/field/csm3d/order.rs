//! p-refinement of the 3-D patches (`Discretisation::patch_order`): the basis functions of one
//! patch, its charge shape times each Bernstein polynomial of degree p in the patch
//! coordinates, and their collocation (and least-squares fit) points.
//!
//! Why: the shapes (measured edge wrap, corner factor) are right at the scale of the default's
//! 5 mm patches, but with one unknown per patch the collocation can only rescale a patch, not
//! reshape it (VALIDATION.md). Refining the patches instead (h-refinement) shrinks the corner
//! patch below the scale its factor was fitted at. The Bernstein polynomials of degree p are
//! positive and sum to one, so each basis function is a positive charge on the patch
//! (normalised to unit charge: Σq stays the neutrality row and each unknown a charge), and the
//! p + 1 of an axis span every polynomial of degree ≤ p times the shape. A voltage pattern's
//! basis functions on one patch add up to one patch again (`PatchKernel::merge`), so the
//! evaluation still visits one source per patch.

use super::super::macro_basis::gauss_nodes;
use super::{Patch, SUB, strips};

/// The binomial coefficient C(n, k).
fn binomial(n: u32, k: u32) -> f64 {
    (0..k).fold(1.0, |c, i| c * f64::from(n - i) / f64::from(i + 1))
}

/// The Bernstein polynomial B_k^p(t) = C(p, k) t^k (1 − t)^(p − k), t ∈ [0, 1].
fn bernstein(p: u32, k: u32, t: f64) -> f64 {
    binomial(p, k) * t.powi(k as i32) * (1.0 - t).powi((p - k) as i32)
}

/// The mean of B_k^p over [t0, t1]: its antiderivative is Σ_{j > k} B_j^(p+1) / (p + 1). The
/// patch's density is constant on each sub-strip cell, so a cell's modulated charge is its
/// charge times this mean.
fn bernstein_mean(p: u32, k: u32, t0: f64, t1: f64) -> f64 {
    let anti = |t: f64| (k + 1..=p + 1).map(|j| bernstein(p + 1, j, t)).sum::<f64>();
    (anti(t1) - anti(t0)) / ((t1 - t0) * f64::from(p + 1))
}

/// The basis functions of `shape` at degree `p` along the axes `along` (e1, e2): the shape's
/// sub-strip charges (its grid, or the product of its two axis profiles) times the cell means
/// of B_i^p(u) B_j^p(v), u and v mapped to [0, 1] across the patch, each normalised to unit
/// charge; with the collocation point of each as fractions of the half sides (the (p + 1)-point
/// Gauss–Legendre nodes, 0 across an axis that is not modulated). Degree 0 is the shape itself,
/// collocated at the centre.
pub(super) fn basis(shape: &Patch, p: u32, along: [bool; 2]) -> Vec<(Patch, [f64; 2])> {
    if p == 0 || along == [false, false] {
        return vec![(*shape, [0.0, 0.0])];
    }
    let mut base = *shape;
    for (sing, &on) in base.sing.iter_mut().zip(&along) {
        // A uniform axis gets equal sub-strips to carry the polynomial (a grid exists only on
        // patches profiled along both axes, so its cells do not change).
        if on && *sing == 0 && shape.grid.is_none() {
            *sing = 5;
        }
    }
    let (su, nu) = strips(base.a, base.sing[0], base.delta[0], &base.weights[0]);
    let (sv, nv) = strips(base.b, base.sing[1], base.delta[1], &base.weights[1]);
    let cell = |k: usize, l: usize| base.grid.map_or(su[k][2] * sv[l][2], |g| g[k][l]);
    // Per axis: the degrees it carries (one unmodulated factor when off), and each cell's mean.
    let means = |on: bool, st: &[[f64; 3]], half: f64| -> Vec<Vec<f64>> {
        if !on {
            return vec![vec![1.0; st.len()]];
        }
        (0..=p)
            .map(|i| {
                st.iter()
                    .map(|c| {
                        let t = |u: f64| 0.5 * (u / half + 1.0);
                        bernstein_mean(p, i, t(c[0] - c[1]), t(c[0] + c[1]))
                    })
                    .collect()
            })
            .collect()
    };
    let (mu, mv) = (
        means(along[0], &su[..nu], base.a),
        means(along[1], &sv[..nv], base.b),
    );
    let nodes = gauss_nodes(p as usize + 1);
    let at = |on: bool, i: usize| if on { nodes[i] } else { 0.0 };
    let mut out = Vec::with_capacity(mu.len() * mv.len());
    for (i, wu) in mu.iter().enumerate() {
        for (j, wv) in mv.iter().enumerate() {
            let mut g = [[0.0; SUB]; SUB];
            let mut total = 0.0;
            for k in 0..nu {
                for l in 0..nv {
                    g[k][l] = cell(k, l) * wu[k] * wv[l];
                    total += g[k][l];
                }
            }
            for x in g.iter_mut().flatten() {
                *x /= total;
            }
            out.push((
                Patch {
                    grid: Some(g),
                    ..base
                },
                [at(along[0], i), at(along[1], j)],
            ));
        }
    }
    out
}

/// Least-squares fit points of one patch of degree `p` ≥ 1, as fractions of the half sides:
/// the (p + 2)-point Gauss–Legendre nodes along a modulated axis (between and beyond the
/// collocation nodes, never at the patch corners, mid-sides or thirds where the boundary is
/// checked), ±1/2 across one that is not.
pub(super) fn fit_fractions(p: u32, along: [bool; 2]) -> Vec<[f64; 2]> {
    let axis = |on: bool| {
        if on {
            gauss_nodes(p as usize + 2)
        } else {
            vec![-0.5, 0.5]
        }
    };
    let (fu, fv) = (axis(along[0]), axis(along[1]));
    fu.iter()
        .flat_map(|&u| fv.iter().map(move |&v| [u, v]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Vector3};

    /// The basis functions are positive unit charges on the patch; on a uniform patch, where
    /// every Bernstein polynomial carries the same charge (its integral is 1/(p + 1)), their sum
    /// with equal strengths is the uniform shape itself (they sum to one, cell by cell); and
    /// on a profiled one the centroid along a modulated axis rises with the polynomial's index.
    #[test]
    fn basis_is_a_positive_partition_of_the_shape() {
        let uniform = Patch::uniform(Point3::origin(), Vector3::x(), Vector3::y(), 2.5, 1.0);
        let profiled = Patch {
            sing: [3, 0],
            weights: [[0.3, 0.2, 0.15, 0.15, 0.1, 0.1], [0.0; SUB]],
            ..uniform
        };
        for p in 1..=3 {
            let n = (p + 1) * (p + 1);
            for shape in [uniform, profiled] {
                let b = basis(&shape, p, [true, true]);
                assert_eq!(b.len(), n as usize);
                for (s, f) in &b {
                    let g = s.grid.unwrap();
                    assert!((g.iter().flatten().sum::<f64>() - 1.0).abs() < 1e-12);
                    assert!(g.iter().flatten().all(|x| *x > 0.0), "{g:?}");
                    assert!(f.iter().all(|x| x.abs() < 1.0));
                }
            }
            let b = basis(&uniform, p, [true, true]);
            for k in 0..SUB {
                for l in 0..SUB {
                    let sum: f64 = b.iter().map(|(s, _)| s.grid.unwrap()[k][l]).sum();
                    let want = f64::from(n) / (SUB * SUB) as f64;
                    assert!((sum - want).abs() < 1e-12, "{p} {k} {l}: {sum}");
                }
            }
            let b = basis(&profiled, p, [true, true]);
            let mean_u: Vec<f64> = b
                .iter()
                .step_by(p as usize + 1)
                .map(|(s, _)| s.centroid().x)
                .collect();
            assert!(mean_u.windows(2).all(|w| w[1] > w[0]), "{mean_u:?}");
        }
    }
}
