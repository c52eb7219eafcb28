//! The unit solutions of a charge simulation: square collocation (the book's bordered system;
//! the 2-D solver and the patches) or least-squares collocation (more potential rows than
//! unknowns; the macro basis, fitted at Gauss points on every plate).
//!
//! Both solve for x = [q; φ0] and one right-hand side per electrode (1 V on it, 0 V
//! elsewhere). Row i of B = [P  −1] asks φ(row i) − φ0 = V of its electrode; the last
//! unknown's row is charge neutrality Σq = 0 [5.11].
//! - Square (m = n rows): the bordered system [P −1; 1ᵀ 0] x = [V; 0], by LU [5.10].
//! - Least squares (m > n): min ‖B x − V‖² subject to Σq = 0 exactly. Neutrality is not one
//!   more residual to trade: a net charge would change the far field of every pattern. The
//!   constrained minimum solves the KKT system [BᵀB c; cᵀ 0] [x; λ] = [BᵀV; 0] with
//!   c = (1, …, 1, 0). Forming BᵀB squares B's condition number (2.95e2 for the 3-D patches
//!   on the 4 × 4 matrix, so ~9e4 for BᵀB, far from trouble in f64); the pivot check guards
//!   against worse.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::{Conj, Mat, MatRef, Par};
use nalgebra::DMatrix;

use super::FieldError;

/// Unit solutions, (n + 1) × ne: column e holds q (rows 0..n) and φ0 (row n) for 1 V on
/// electrode e. `p` holds the m × n potential matrix (m ≥ n rows) in its top-left corner and
/// one spare row and column (`assembly::assemble`); `owner[i]` is the electrode of row i.
/// The square system is bordered and factorised inside `p` itself: on a 16-strip array
/// (~2,000 unknowns, 32 MB per copy) a copy for the border and faer's owned L and U would
/// triple the peak memory of a run.
pub(crate) fn solve_units(
    mut p: Mat<f64>,
    owner: &[usize],
    ne: usize,
    charge: &[f64],
) -> Result<DMatrix<f64>, FieldError> {
    let (m, n) = (p.nrows() - 1, p.ncols() - 1);
    if m < n {
        return Err(FieldError::BadDiscretisation(format!(
            "{m} collocation rows for {n} unknowns"
        )));
    }
    let rhs = Mat::<f64>::from_fn(m, ne, |i, e| if owner[i] == e { 1.0 } else { 0.0 });
    let (k, g) = if m == n {
        for i in 0..n {
            p[(i, n)] = -1.0;
            p[(n, i)] = charge[i];
        }
        p[(n, n)] = 0.0;
        let g = Mat::<f64>::from_fn(n + 1, ne, |i, e| if i < n { rhs[(i, e)] } else { 0.0 });
        (p, g)
    } else {
        constrained_normal(p.as_ref().submatrix(0, 0, m, n), &rhs, charge)
    };
    factor_solve(k, g, n + 1, m == n, m)
}

/// [`solve_units`] for a square system whose unknowns pair up under a mirror symmetry of the
/// layout: `mirror[j]` is the unknown mirroring j (j itself on the mirror plane), with
/// P(mirror i, mirror j) = P(i, j) and equal charge weights on mirrored unknowns. Every
/// solution splits into a part even under the mirror (φ0 and the neutrality row belong to it)
/// and an odd one, each a system of about n/2 unknowns on one unknown of each pair: two
/// factorisations of a quarter of the work each, the same solution up to rounding. A row's
/// image is the same equation, so `p` holds only the rows of those unknowns, j ≤ mirror[j] in
/// order ([`mirror_rows`]), over all n columns (plus the spare row and column `assemble`
/// leaves): half the assembly and half the memory (`field::csm2d` finds the mirror of a strip
/// array).
pub(crate) fn solve_units_mirrored(
    p: Mat<f64>,
    owner: &[usize],
    ne: usize,
    charge: &[f64],
    mirror: &[usize],
) -> Result<DMatrix<f64>, FieldError> {
    let n = p.ncols() - 1;
    let even = mirror_rows(mirror);
    if mirror.len() != n || (0..n).any(|j| mirror[mirror[j]] != j) || p.nrows() != even.len() + 1 {
        return Err(FieldError::BadDiscretisation(
            "a mirrored solve needs an involution of the unknowns and one row per pair".into(),
        ));
    }
    // The odd part is zero on the plane: its unknowns are the paired ones, and so its rows.
    let odd_rows: Vec<usize> = (0..even.len())
        .filter(|&a| even[a] < mirror[even[a]])
        .collect();
    let odd: Vec<usize> = odd_rows.iter().map(|&a| even[a]).collect();
    let (r, o) = (even.len(), odd.len());
    let unit = |i: usize, e: usize| if owner[i] == e { 1.0 } else { 0.0 };
    let k_even = Mat::<f64>::from_fn(r + 1, r + 1, |a, b| match (a < r, b < r) {
        (true, true) => {
            let j = even[b];
            if mirror[j] == j {
                p[(a, j)]
            } else {
                p[(a, j)] + p[(a, mirror[j])]
            }
        }
        (true, false) => -1.0,
        (false, true) => {
            let j = even[b];
            if mirror[j] == j {
                charge[j]
            } else {
                charge[j] + charge[mirror[j]]
            }
        }
        (false, false) => 0.0,
    });
    let g_even = Mat::<f64>::from_fn(r + 1, ne, |a, e| {
        if a < r {
            0.5 * (unit(even[a], e) + unit(mirror[even[a]], e))
        } else {
            0.0
        }
    });
    let k_odd = Mat::<f64>::from_fn(o, o, |a, b| {
        let (i, j) = (odd_rows[a], odd[b]);
        p[(i, j)] - p[(i, mirror[j])]
    });
    let g_odd = Mat::<f64>::from_fn(o, ne, |a, e| {
        0.5 * (unit(odd[a], e) - unit(mirror[odd[a]], e))
    });
    drop(p);
    let u = factor_solve(k_even, g_even, r + 1, true, n)?;
    let w = if o > 0 {
        factor_solve(k_odd, g_odd, o, true, n)?
    } else {
        DMatrix::zeros(0, ne)
    };
    let mut x = DMatrix::<f64>::zeros(n + 1, ne);
    let mut odd_index = vec![usize::MAX; n];
    for (a, &j) in odd.iter().enumerate() {
        odd_index[j] = a;
    }
    for e in 0..ne {
        for (a, &j) in even.iter().enumerate() {
            let w_j = if mirror[j] == j {
                0.0
            } else {
                w[(odd_index[j], e)]
            };
            x[(j, e)] = u[(a, e)] + w_j;
            if mirror[j] != j {
                x[(mirror[j], e)] = u[(a, e)] - w_j;
            }
        }
        x[(n, e)] = u[(r, e)];
    }
    Ok(x)
}

/// Least squares with Σq = 0 exact: the KKT system [BᵀB c; cᵀ 0] of the normal equations,
/// B = [P −1], and its right-hand sides [BᵀV; 0].
fn constrained_normal(p: MatRef<'_, f64>, rhs: &Mat<f64>, charge: &[f64]) -> (Mat<f64>, Mat<f64>) {
    let (m, n) = (p.nrows(), p.ncols());
    let b = Mat::<f64>::from_fn(m, n + 1, |i, j| if j < n { p[(i, j)] } else { -1.0 });
    let btb = b.transpose() * &b;
    let btv = b.transpose() * rhs;
    // The neutrality row scaled to BᵀB's diagonal, so the LU's pivots stay balanced.
    let scale = (0..=n).map(|i| btb[(i, i)]).fold(0.0f64, f64::max).sqrt();
    let k = Mat::<f64>::from_fn(n + 2, n + 2, |i, j| match (i <= n, j <= n) {
        (true, true) => btb[(i, j)],
        (true, false) if i < n => scale * charge[i],
        (false, true) if j < n => scale * charge[j],
        _ => 0.0,
    });
    let g = Mat::<f64>::from_fn(
        n + 2,
        rhs.ncols(),
        |i, e| if i <= n { btv[(i, e)] } else { 0.0 },
    );
    (k, g)
}

/// The unknowns whose rows a mirrored system keeps: one of each pair (the lower index) and
/// those on the plane, in order.
pub(crate) fn mirror_rows(mirror: &[usize]) -> Vec<usize> {
    (0..mirror.len()).filter(|&j| j <= mirror[j]).collect()
}

/// LU of `k` in place (faer's blocked partial-pivoting LU: an order of magnitude faster than
/// nalgebra's unblocked one on the 1,000–2,000 unknowns of a 16-strip array; sequential, so
/// deterministic), the pivot check, and the first `keep` rows of the solution. `square`: a
/// collocation system (else the normal equations of `m` rows); `m` names the rows in messages.
fn factor_solve(
    mut k: Mat<f64>,
    mut g: Mat<f64>,
    keep: usize,
    square: bool,
    m: usize,
) -> Result<DMatrix<f64>, FieldError> {
    let (size, ne) = (k.nrows(), g.ncols());
    let par = Par::Seq;
    let mut fwd = vec![0usize; size];
    let mut bwd = vec![0usize; size];
    let mut buf = MemBuffer::new(
        factor::lu_in_place_scratch::<usize, f64>(size, size, par, Default::default())
            .or(solve::solve_in_place_scratch::<usize, f64>(size, ne, par)),
    );
    let (_, perm) = factor::lu_in_place(
        k.as_mut(),
        &mut fwd,
        &mut bwd,
        par,
        MemStack::new(&mut buf),
        Default::default(),
    );
    // U's diagonal is k's.
    let diag: Vec<f64> = (0..size).map(|i| k[(i, i)].abs()).collect();
    let dmax = diag.iter().copied().fold(0.0f64, f64::max);
    let dmin = diag.iter().copied().fold(f64::INFINITY, f64::min);
    // Normal equations square the pivot spread; allow for it.
    let floor = if square { 1e-13 } else { 1e-15 };
    if diag.iter().any(|d| d.is_nan()) || dmin <= dmax * floor {
        return Err(FieldError::Singular(format!(
            "collocation matrix ({size} unknowns, {m} rows) is singular or nearly so (pivot \
             ratio {:e}); are two electrodes coincident or the discretisation degenerate?",
            if dmax > 0.0 { dmin / dmax } else { 0.0 }
        )));
    }
    // L (unit lower, strictly below the diagonal) and U share k.
    solve::solve_in_place_with_conj(
        k.as_ref(),
        k.as_ref(),
        perm,
        Conj::No,
        g.as_mut(),
        par,
        MemStack::new(&mut buf),
    );
    Ok(DMatrix::<f64>::from_fn(keep, ne, |i, e| g[(i, e)]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The least-squares solution is the constrained minimum: Σq = 0 to rounding, and the
    /// residual r = Bx − V satisfies the KKT conditions Bᵀr = −λc, i.e. equal components on
    /// every q and zero on φ0. With as many rows as unknowns the square path must agree (the
    /// bordered system's solution has zero residual, which also minimises).
    #[test]
    fn least_squares_is_the_constrained_minimum() {
        let (m, n, ne) = (23, 7, 2);
        let p = Mat::<f64>::from_fn(m, n, |i, j| {
            let d = i as f64 / (m - 1) as f64 - j as f64 / (n - 1) as f64;
            1.0 / (0.05 + d * d) + 0.1 * ((i * 7 + j * 3) % 5) as f64
        });
        // With the spare row and column `assemble` leaves.
        let spare = |a: &Mat<f64>| {
            Mat::<f64>::from_fn(a.nrows() + 1, a.ncols() + 1, |i, j| {
                if i < a.nrows() && j < a.ncols() {
                    a[(i, j)]
                } else {
                    0.0
                }
            })
        };
        let owner: Vec<usize> = (0..m).map(|i| (i / 3) % ne).collect();
        let x = solve_units(spare(&p), &owner, ne, &[1.0; 7]).unwrap();
        for e in 0..ne {
            let q: f64 = (0..n).map(|j| x[(j, e)]).sum();
            let scale = (0..n).map(|j| x[(j, e)].abs()).fold(0.0, f64::max);
            assert!(q.abs() <= 1e-12 * scale, "net charge {q} of {scale}");
            // Residual of every row, then Bᵀr.
            let r: Vec<f64> = (0..m)
                .map(|i| {
                    let phi: f64 = (0..n).map(|j| p[(i, j)] * x[(j, e)]).sum();
                    phi - x[(n, e)] - if owner[i] == e { 1.0 } else { 0.0 }
                })
                .collect();
            let g: Vec<f64> = (0..n)
                .map(|j| (0..m).map(|i| p[(i, j)] * r[i]).sum())
                .collect();
            let g_phi0: f64 = -r.iter().sum::<f64>();
            let rn = r.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!(rn > 1e-6, "an overdetermined fit should leave a residual");
            for gj in &g {
                assert!((gj - g[0]).abs() <= 1e-9 * (1.0 + g[0].abs()), "{g:?}");
            }
            assert!(g_phi0.abs() <= 1e-9, "φ0 gradient {g_phi0}");
        }
        // Square: the rows are exact.
        let sq = Mat::<f64>::from_fn(n, n, |i, j| p[(3 * i, j)]);
        let own: Vec<usize> = (0..n).map(|i| owner[3 * i]).collect();
        let y = solve_units(spare(&sq), &own, ne, &[1.0; 7]).unwrap();
        for i in 0..n {
            let phi: f64 = (0..n).map(|j| sq[(i, j)] * y[(j, 0)]).sum();
            let v = if own[i] == 0 { 1.0 } else { 0.0 };
            assert!((phi - y[(n, 0)] - v).abs() <= 1e-10, "row {i}");
        }
    }
}
