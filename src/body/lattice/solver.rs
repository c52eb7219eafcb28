//! The Newton solver's linear systems: one interface over the two factorisations gelcad has,
//! the envelope (`envelope`, hand-written, reverse Cuthill–McKee) and faer's sparse Cholesky
//! (`sparse`, minimum degree, supernodal), so the body can be built with either and the two
//! compared on the same scene (docs/PERFORMANCE.md, "Linear solver").
//!
//! The automatic choice compares the entries each factor would store for the body's pattern,
//! weighed by their measured cost per entry: a cheap, deterministic proxy of their
//! factorisation times on the shipped bodies (`cargo bench --bench lattice -- solver`). The envelope wins on thin
//! strips, whose reverse Cuthill–McKee profile is already narrow and which are too small for
//! supernodes to pay; minimum degree wins on plates and stars, 2–5× at 0.5 mm.

use nalgebra::Matrix3;

use super::envelope::{Envelope, NotPositive};
use super::sparse::SparseLlt;

/// Which factorisation a body's Newton iterations use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinearSolver {
    /// Skyline Cholesky after reverse Cuthill–McKee.
    Envelope,
    /// faer's sparse Cholesky after approximate minimum degree.
    Sparse,
}

impl LinearSolver {
    /// Factorisation time per stored entry, relative to the envelope's: the supernodal code's
    /// dense kernels factor 1.25× the envelope's entries in the same time on the shipped
    /// bodies (width-10 at 1 mm: 1.18× the entries, 0.71× the time; free-a-minus at 1 mm:
    /// 1.38×, 1.20× the time; `cargo bench --bench lattice -- solver`).
    pub fn cost_per_entry(self) -> f64 {
        match self {
            LinearSolver::Envelope => 1.0,
            LinearSolver::Sparse => 0.8,
        }
    }

    /// The particles of `graph` in the order this solver numbers them.
    pub fn order(self, graph: &[Vec<usize>]) -> Vec<usize> {
        match self {
            LinearSolver::Envelope => super::envelope::reverse_cuthill_mckee(graph),
            LinearSolver::Sparse => super::sparse::minimum_degree(graph),
        }
    }
}

/// A symmetric positive-definite matrix in 3 × 3 blocks, filled, factored and solved.
#[derive(Debug, Clone)]
pub enum SpdMatrix {
    Envelope(Envelope),
    /// Boxed: faer's symbolic factorisation is several hundred bytes.
    Sparse(Box<SparseLlt>),
}

impl SpdMatrix {
    /// A zero matrix: `first` is each scalar row's first column (the envelope's structure),
    /// `neighbours` each block row's neighbouring blocks (the sparse pattern).
    pub fn new(solver: LinearSolver, first: &[usize], neighbours: &[Vec<usize>]) -> SpdMatrix {
        match solver {
            LinearSolver::Envelope => SpdMatrix::Envelope(Envelope::new(first.to_vec())),
            LinearSolver::Sparse => SpdMatrix::Sparse(Box::new(SparseLlt::new(neighbours))),
        }
    }

    pub fn dim(&self) -> usize {
        match self {
            SpdMatrix::Envelope(m) => m.dim(),
            SpdMatrix::Sparse(m) => m.dim(),
        }
    }

    /// Entries the factorisation stores (memory ~ 8 bytes each).
    pub fn stored(&self) -> usize {
        match self {
            SpdMatrix::Envelope(m) => m.stored(),
            SpdMatrix::Sparse(m) => m.stored(),
        }
    }

    pub fn clear(&mut self) {
        match self {
            SpdMatrix::Envelope(m) => m.clear(),
            SpdMatrix::Sparse(m) => m.clear(),
        }
    }

    /// Adds block `b` at block (i, j) of the lower triangle; a block above the diagonal is
    /// skipped (its mirror is added by the caller and implies it).
    #[inline]
    pub fn add_block(&mut self, i: usize, j: usize, b: &Matrix3<f64>) {
        match self {
            SpdMatrix::Envelope(m) => {
                for r in 0..3 {
                    for c in 0..3 {
                        let (gi, gj) = (3 * i + r, 3 * j + c);
                        if gj <= gi {
                            m.add(gi, gj, b[(r, c)]);
                        }
                    }
                }
            }
            SpdMatrix::Sparse(m) => m.add_block(i, j, b),
        }
    }

    pub fn factor(&mut self) -> Result<(), NotPositive> {
        match self {
            SpdMatrix::Envelope(m) => m.factor(),
            SpdMatrix::Sparse(m) => m.factor(),
        }
    }

    pub fn solve(&mut self, b: &mut [f64]) {
        match self {
            SpdMatrix::Envelope(m) => m.solve(b),
            SpdMatrix::Sparse(m) => m.solve(b),
        }
    }
}
