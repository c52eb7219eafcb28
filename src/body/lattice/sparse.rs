//! Symmetric positive-definite systems in compressed sparse columns of 3 × 3 blocks, factored by
//! faer's supernodal sparse Cholesky.
//!
//! The caller numbers the blocks by approximate minimum degree of the block graph
//! ([`minimum_degree`]: the particles, not their 3 coordinates, so the ordering is cheap and the
//! blocks stay contiguous); the matrix is then factored in that order, with no permutation at
//! each factorisation. The pattern is fixed when the body is built (or when self-contact adds
//! couplings): the symbolic factorisation is computed then, once, and every refactorisation of
//! the Newton solver reuses it, refilling only the values. Unlike the envelope, fill stays where
//! minimum degree puts it, not between a row's first neighbour and its diagonal, which is what a
//! plate refined in plane, several layers thick, or folded onto itself needs.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::LltError;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::linalg::{SupernodalThreshold, amd};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use nalgebra::Matrix3;

use super::envelope::NotPositive;

/// The lower triangle of a symmetric matrix with 3 × 3 blocks, its symbolic Cholesky
/// factorisation and, after [`factor`](Self::factor), its numeric factor.
pub struct SparseLlt {
    /// Off-diagonal block rows of each block column, sorted (`block_rows[block_ptr[c]..]`).
    block_ptr: Vec<usize>,
    block_rows: Vec<usize>,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
    symbolic: SymbolicCholesky<usize>,
    factor: Vec<f64>,
    scratch: MemBuffer,
}

impl std::fmt::Debug for SparseLlt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseLlt")
            .field("dim", &self.dim())
            .field("entries", &self.values.len())
            .field("factor_entries", &self.factor.len())
            .finish()
    }
}

impl Clone for SparseLlt {
    fn clone(&self) -> Self {
        // The symbolic factorisation holds no values: recomputing it gives the same one.
        let mut copy = SparseLlt::from_pattern(self.block_ptr.clone(), self.block_rows.clone());
        copy.values.copy_from_slice(&self.values);
        copy.factor.copy_from_slice(&self.factor);
        copy
    }
}

impl SparseLlt {
    /// A zero matrix whose blocks may be non-zero where `neighbours[b]` lists block `c`
    /// (either way round; the diagonal blocks always are), for `neighbours.len()` blocks,
    /// factored in the blocks' own order.
    pub fn new(neighbours: &[Vec<usize>]) -> SparseLlt {
        let blocks = neighbours.len();
        // Lower-triangle block columns: for block column c, the block rows r > c.
        let mut lower: Vec<Vec<usize>> = vec![Vec::new(); blocks];
        for (b, list) in neighbours.iter().enumerate() {
            for &c in list.iter().filter(|&&c| c != b) {
                let (r, c) = if b > c { (b, c) } else { (c, b) };
                lower[c].push(r);
            }
        }
        let mut block_ptr = vec![0];
        let mut block_rows = Vec::new();
        for rows in lower.iter_mut() {
            rows.sort_unstable();
            rows.dedup();
            block_rows.extend_from_slice(rows);
            block_ptr.push(block_rows.len());
        }
        SparseLlt::from_pattern(block_ptr, block_rows)
    }

    fn from_pattern(block_ptr: Vec<usize>, block_rows: Vec<usize>) -> SparseLlt {
        let blocks = block_ptr.len() - 1;
        let n = 3 * blocks;
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for c in 0..blocks {
            for k in 0..3 {
                // The diagonal block's column 3c + k holds rows 3c + k.. only; then each
                // off-diagonal block's three rows.
                row_idx.extend((k..3).map(|i| 3 * c + i));
                for &r in &block_rows[block_ptr[c]..block_ptr[c + 1]] {
                    row_idx.extend((0..3).map(|i| 3 * r + i));
                }
                col_ptr.push(row_idx.len());
            }
        }
        // With no ordering of its own faer's symbolic factorisation reads the upper triangle:
        // it is given the transpose of the pattern once; the supernodal numeric one reads the
        // lower, as stored.
        let (up_ptr, up_idx) = transpose(n, &col_ptr, &row_idx);
        let pattern = SymbolicSparseColMatRef::new_checked(n, n, &up_ptr, None, &up_idx);
        let symbolic = factorize_symbolic_cholesky(
            pattern,
            Side::Upper,
            SymmetricOrdering::Identity,
            CholeskySymbolicParams {
                // Supernodal even where faer's flop estimate would pick the simplicial code:
                // on the 510 unknowns of free-a-minus the simplicial factor took twice the
                // supernodal's time (docs/PERFORMANCE.md, "Linear solver").
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            },
        )
        .expect("the symbolic factorisation of the body's pattern fits in memory");
        let scratch = MemBuffer::new(StackReq::any_of(&[
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]));
        let factor = vec![0.0; symbolic.len_val()];
        SparseLlt {
            values: vec![0.0; row_idx.len()],
            block_ptr,
            block_rows,
            col_ptr,
            row_idx,
            symbolic,
            factor,
            scratch,
        }
    }

    pub fn dim(&self) -> usize {
        self.col_ptr.len() - 1
    }

    /// Entries of the factor (a measure of the factorisation's memory).
    pub fn stored(&self) -> usize {
        self.factor.len()
    }

    pub fn clear(&mut self) {
        self.values.iter_mut().for_each(|v| *v = 0.0);
    }

    /// Adds block `m` at block (i, j) if it lies in the lower triangle (j ≤ i; its mirror
    /// (j, i) is implied and skipped, so a caller adds both and each counts once).
    #[inline]
    pub fn add_block(&mut self, i: usize, j: usize, m: &Matrix3<f64>) {
        if j > i {
            return;
        }
        if i == j {
            for k in 0..3 {
                let at = self.col_ptr[3 * j + k];
                for r in k..3 {
                    self.values[at + r - k] += m[(r, k)];
                }
            }
            return;
        }
        let (lo, hi) = (self.block_ptr[j], self.block_ptr[j + 1]);
        let t = self.block_rows[lo..hi]
            .binary_search(&i)
            .unwrap_or_else(|_| panic!("block ({i}, {j}) outside the pattern"));
        for k in 0..3 {
            let at = self.col_ptr[3 * j + k] + (3 - k) + 3 * t;
            for r in 0..3 {
                self.values[at + r] += m[(r, k)];
            }
        }
    }

    /// Factors the matrix as L Lᵀ; the matrix is kept.
    pub fn factor(&mut self) -> Result<(), NotPositive> {
        let n = self.dim();
        let a = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx),
            &self.values,
        );
        let stack = MemStack::new(&mut self.scratch);
        match self.symbolic.factorize_numeric_llt(
            &mut self.factor,
            a,
            Side::Lower,
            Default::default(),
            Par::Seq,
            stack,
            Default::default(),
        ) {
            Ok(_) => Ok(()),
            // faer does not say the pivot's value, only where it failed.
            Err(LltError::NonPositivePivot { index }) => Err(NotPositive {
                row: index,
                pivot: f64::NAN,
            }),
        }
    }

    /// Solves A x = b in place (after [`factor`](Self::factor)).
    pub fn solve(&mut self, b: &mut [f64]) {
        let n = self.dim();
        let stack = MemStack::new(&mut self.scratch);
        LltRef::new(&self.symbolic, &self.factor).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(b, n, 1),
            Par::Seq,
            stack,
        );
    }
}

/// The pattern (`col_ptr`, `row_idx`) of an n × n matrix transposed, rows sorted.
fn transpose(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let mut count = vec![0usize; n + 1];
    for &r in row_idx {
        count[r + 1] += 1;
    }
    for i in 0..n {
        count[i + 1] += count[i];
    }
    let mut next = count.clone();
    let mut idx = vec![0usize; row_idx.len()];
    for c in 0..n {
        for &r in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
            idx[next[r]] = c;
            next[r] += 1;
        }
    }
    (count, idx)
}

/// The blocks of `graph` (each block's neighbours, either way round) in approximate minimum
/// degree order: `order[k]` is the block numbered k.
pub fn minimum_degree(graph: &[Vec<usize>]) -> Vec<usize> {
    let n = graph.len();
    let mut col_ptr = vec![0usize];
    let mut row_idx = Vec::new();
    for (c, list) in graph.iter().enumerate() {
        let mut rows: Vec<usize> = list.iter().copied().filter(|&r| r != c).collect();
        rows.sort_unstable();
        rows.dedup();
        row_idx.extend(rows);
        col_ptr.push(row_idx.len());
    }
    let pattern = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
    let (mut fwd, mut inv) = (vec![0usize; n], vec![0usize; n]);
    let mut mem = MemBuffer::new(amd::order_scratch::<usize>(n, row_idx.len()));
    amd::order(
        &mut fwd,
        &mut inv,
        pattern,
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .expect("minimum degree of the body's graph fits in memory");
    fwd
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_degree_numbers_a_star_s_centre_last() {
        // A star graph: eliminating the centre first would fill the whole matrix.
        let graph: Vec<Vec<usize>> = (0..6)
            .map(|b| if b == 0 { (1..6).collect() } else { vec![0] })
            .collect();
        let order = minimum_degree(&graph);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..6).collect::<Vec<_>>());
        assert_eq!(order[5], 0, "{order:?}");
    }

    /// A 1-D chain of blocks (a tridiagonal block matrix) solved against the envelope.
    #[test]
    fn solves_a_block_chain_as_the_envelope_does() {
        let blocks = 7;
        let neighbours: Vec<Vec<usize>> = (0..blocks)
            .map(|b| {
                let mut v = Vec::new();
                if b > 0 {
                    v.push(b - 1);
                }
                if b + 1 < blocks {
                    v.push(b + 1);
                }
                v
            })
            .collect();
        let mut sparse = SparseLlt::new(&neighbours);
        let first: Vec<usize> = (0..3 * blocks)
            .map(|i| 3 * (i / 3).saturating_sub(1))
            .collect();
        let mut envelope = super::super::envelope::Envelope::new(first);
        let n = 3 * blocks;
        let entry = |i: usize, j: usize| {
            let (i, j) = (i.max(j), i.min(j));
            if i == j {
                6.0 + (i % 3) as f64
            } else {
                -0.5 - 0.1 * ((i + 2 * j) % 5) as f64 / 5.0
            }
        };
        for bi in 0..blocks {
            for bj in bi.saturating_sub(1)..(bi + 2).min(blocks) {
                let m = Matrix3::from_fn(|r, c| entry(3 * bi + r, 3 * bj + c));
                sparse.add_block(bi, bj, &m);
                for r in 0..3 {
                    for c in 0..3 {
                        if 3 * bj + c <= 3 * bi + r {
                            envelope.add(3 * bi + r, 3 * bj + c, m[(r, c)]);
                        }
                    }
                }
            }
        }
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
        let (mut xs, mut xe) = (b.clone(), b.clone());
        sparse.factor().unwrap();
        envelope.factor().unwrap();
        sparse.solve(&mut xs);
        envelope.solve(&mut xe);
        for (s, e) in xs.iter().zip(&xe) {
            assert!((s - e).abs() < 1e-12, "{s} vs {e}");
        }
        let mut copy = sparse.clone();
        let mut xc = b.clone();
        copy.solve(&mut xc);
        assert_eq!(xc, xs, "a clone solves bit for bit as the original");
    }

    #[test]
    fn reports_a_matrix_that_is_not_positive_definite() {
        let mut m = SparseLlt::new(&[vec![]]);
        m.add_block(
            0,
            0,
            &Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, -1.0, 1.0)),
        );
        assert!(m.factor().is_err());
    }
}
