//! Symmetric positive-definite systems in envelope (skyline) storage, factored by Cholesky.
//!
//! The lattice's stiffness matrix couples each particle only to its neighbours, so after a
//! reverse Cuthill–McKee ordering every row reaches back only a short way from the diagonal.
//! Storing each row from its first non-zero to the diagonal and factoring in place keeps the
//! cost near `n · b²` (b the mean row width) with no fill outside the envelope. Hand-written,
//! and kept beside faer's supernodal factorisation (`sparse`) because it wins where the profile
//! is narrow: on a thin strip at 1 mm it stores fewer entries and factors as fast or faster
//! (docs/PERFORMANCE.md, "Linear solver"). The structure is fixed when the body is built; the values are
//! refilled and refactored only when the Newton solver asks for it (`elastic`: a factor is
//! reused across iterations and steps while it still contracts fast).

/// A symmetric matrix stored by rows, each from column `first[i]` to the diagonal.
#[derive(Debug, Clone)]
pub struct Envelope {
    first: Vec<usize>,
    start: Vec<usize>,
    values: Vec<f64>,
}

/// The matrix was not positive definite (pivot `row` was `pivot`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NotPositive {
    pub row: usize,
    pub pivot: f64,
}

impl Envelope {
    /// An all-zero matrix whose row `i` may hold entries in columns `first[i]..=i`.
    pub fn new(first: Vec<usize>) -> Envelope {
        let mut start = Vec::with_capacity(first.len() + 1);
        let mut total = 0;
        for (i, &f) in first.iter().enumerate() {
            assert!(f <= i, "envelope row {i} starts after its diagonal");
            start.push(total);
            total += i - f + 1;
        }
        start.push(total);
        Envelope {
            first,
            start,
            values: vec![0.0; total],
        }
    }

    pub fn dim(&self) -> usize {
        self.first.len()
    }

    /// Stored entries (a measure of the factorisation's memory).
    pub fn stored(&self) -> usize {
        self.values.len()
    }

    pub fn clear(&mut self) {
        self.values.iter_mut().for_each(|v| *v = 0.0);
    }

    /// Adds `v` to entry (i, j) of the lower triangle (j ≤ i); (j, i) is implied.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = if j > i { (j, i) } else { (i, j) };
        debug_assert!(j >= self.first[i], "entry ({i}, {j}) outside the envelope");
        self.values[self.start[i] + j - self.first[i]] += v;
    }

    /// Overwrites the matrix with its Cholesky factor L (A = L Lᵀ).
    pub fn factor(&mut self) -> Result<(), NotPositive> {
        let n = self.dim();
        for i in 0..n {
            let fi = self.first[i];
            let si = self.start[i];
            for j in fi..i {
                let fj = self.first[j];
                let k0 = fi.max(fj);
                let sj = self.start[j];
                let row_i = &self.values[si + k0 - fi..si + j - fi];
                let row_j = &self.values[sj + k0 - fj..sj + j - fj];
                let dot = dot(row_i, row_j);
                let diag_j = self.values[sj + j - fj];
                let idx = si + j - fi;
                self.values[idx] = (self.values[idx] - dot) / diag_j;
            }
            let row = &self.values[si..si + i - fi];
            let sq = dot(row, row);
            let d = self.values[si + i - fi] - sq;
            if !(d > 0.0 && d.is_finite()) {
                return Err(NotPositive { row: i, pivot: d });
            }
            self.values[si + i - fi] = d.sqrt();
        }
        Ok(())
    }

    /// Solves L Lᵀ x = b in place (after [`factor`](Self::factor)).
    pub fn solve(&self, b: &mut [f64]) {
        let n = self.dim();
        for i in 0..n {
            let (fi, si) = (self.first[i], self.start[i]);
            let row = &self.values[si..si + i - fi];
            let dot = dot(row, &b[fi..i]);
            b[i] = (b[i] - dot) / self.values[si + i - fi];
        }
        for i in (0..n).rev() {
            let (fi, si) = (self.first[i], self.start[i]);
            b[i] /= self.values[si + i - fi];
            let xi = b[i];
            for (k, l) in (fi..i).zip(&self.values[si..si + i - fi]) {
                b[k] -= l * xi;
            }
        }
    }
}

/// Dot product with four running sums: the compiler may not reorder a floating-point sum, so a
/// single accumulator runs at one add per cycle's latency; four independent ones let it
/// vectorise (the factorisation spends nearly all its time here). The order of operations is
/// fixed, so results are the same on every run.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}

/// Reverse Cuthill–McKee order of a graph given as sorted adjacency lists: `order[k]` is the
/// node placed k-th. Each connected piece starts from a pseudo-peripheral node; ties break by
/// index, so the order is deterministic.
pub fn reverse_cuthill_mckee(adjacency: &[Vec<usize>]) -> Vec<usize> {
    let n = adjacency.len();
    let mut placed = vec![false; n];
    let mut order = Vec::with_capacity(n);
    let degree = |v: usize| adjacency[v].len();
    for seed in 0..n {
        if placed[seed] {
            continue;
        }
        let start = peripheral(adjacency, seed);
        let piece_start = order.len();
        placed[start] = true;
        order.push(start);
        let mut head = piece_start;
        while head < order.len() {
            let v = order[head];
            head += 1;
            let mut next: Vec<usize> = adjacency[v]
                .iter()
                .copied()
                .filter(|&w| !placed[w])
                .collect();
            next.sort_by_key(|&w| (degree(w), w));
            for w in next {
                placed[w] = true;
                order.push(w);
            }
        }
    }
    order.reverse();
    order
}

/// A node far from `seed` in its piece (repeated breadth-first search to the farthest level).
fn peripheral(adjacency: &[Vec<usize>], seed: usize) -> usize {
    let mut current = seed;
    let mut best_depth = 0;
    for _ in 0..4 {
        let (far, depth) = farthest(adjacency, current);
        if depth <= best_depth && current != seed {
            break;
        }
        best_depth = depth;
        current = far;
    }
    current
}

fn farthest(adjacency: &[Vec<usize>], from: usize) -> (usize, usize) {
    let mut dist = vec![usize::MAX; adjacency.len()];
    dist[from] = 0;
    let mut queue = std::collections::VecDeque::from([from]);
    let mut last = (from, 0);
    while let Some(v) = queue.pop_front() {
        let d = dist[v];
        // Farthest level, lowest degree, lowest index: deterministic.
        if d > last.1 || (d == last.1 && adjacency[v].len() < adjacency[last.0].len()) {
            last = (v, d);
        }
        for &w in &adjacency[v] {
            if dist[w] == usize::MAX {
                dist[w] = d + 1;
                queue.push_back(w);
            }
        }
    }
    last
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factor_and_solve_match_a_dense_system() {
        // A banded SPD matrix (1-D Laplacian plus identity, with a long-range coupling inside
        // the envelope) against nalgebra's dense Cholesky.
        let n = 12;
        let mut dense = nalgebra::DMatrix::<f64>::zeros(n, n);
        let mut first = vec![0; n];
        for i in 0..n {
            dense[(i, i)] = 3.0;
            if i > 0 {
                dense[(i, i - 1)] = -1.0;
                dense[(i - 1, i)] = -1.0;
            }
            if i >= 4 {
                dense[(i, i - 4)] = 0.3;
                dense[(i - 4, i)] = 0.3;
            }
            first[i] = i.saturating_sub(4);
        }
        let mut env = Envelope::new(first);
        for i in 0..n {
            for j in 0..=i {
                if dense[(i, j)] != 0.0 {
                    env.add(i, j, dense[(i, j)]);
                }
            }
        }
        env.factor().unwrap();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
        let mut x = b.clone();
        env.solve(&mut x);
        let expected = dense
            .cholesky()
            .unwrap()
            .solve(&nalgebra::DVector::from_vec(b));
        for i in 0..n {
            assert!(
                (x[i] - expected[i]).abs() < 1e-12,
                "{i}: {} vs {}",
                x[i],
                expected[i]
            );
        }
    }

    #[test]
    fn indefinite_matrix_is_reported() {
        let mut env = Envelope::new(vec![0, 0]);
        env.add(0, 0, 1.0);
        env.add(1, 0, 2.0);
        env.add(1, 1, 1.0);
        assert_eq!(env.factor().unwrap_err().row, 1);
    }

    #[test]
    fn rcm_of_a_grid_has_a_narrow_band() {
        // A 20 x 3 grid numbered along the short side first has bandwidth 3 (good), numbered
        // along the long side 20; RCM must find a band no wider than 4.
        let (nx, ny) = (20, 3);
        let id = |i: usize, j: usize| j * nx + i; // long-side-first numbering: bandwidth 20
        let mut adj = vec![Vec::new(); nx * ny];
        for i in 0..nx {
            for j in 0..ny {
                if i + 1 < nx {
                    adj[id(i, j)].push(id(i + 1, j));
                    adj[id(i + 1, j)].push(id(i, j));
                }
                if j + 1 < ny {
                    adj[id(i, j)].push(id(i, j + 1));
                    adj[id(i, j + 1)].push(id(i, j));
                }
            }
        }
        adj.iter_mut().for_each(|a| a.sort_unstable());
        let order = reverse_cuthill_mckee(&adj);
        let mut pos = vec![0; order.len()];
        for (k, &v) in order.iter().enumerate() {
            pos[v] = k;
        }
        let band = (0..adj.len())
            .flat_map(|v| adj[v].iter().map(move |&w| (v, w)))
            .map(|(v, w)| pos[v].abs_diff(pos[w]))
            .max()
            .unwrap();
        assert!(band <= 4, "bandwidth {band}");
        assert_eq!(order, reverse_cuthill_mckee(&adj), "deterministic");
    }
}
