//! The charge simulation core shared by the 2-D and 3-D solvers (docs/physics.md §4.2, [5.6]–[5.11]).
//!
//! Each electrode is replaced by fictitious sources whose strengths make the potential equal the
//! electrode's at collocation (contour) points. Only relative voltages are known: electrode e
//! sits at `V_e + φ0` with one unknown φ0 common to all [5.10], fixed by charge neutrality
//! Σq = 0 [5.11]. The bordered system
//!
//! ```text
//! [ P  −1 ] [ q  ]   [ V ]
//! [ 1ᵀ  0 ] [ φ0 ] = [ 0 ]
//! ```
//!
//! is LU-factorised once per layout and solved for one unit pattern per electrode (1 V on it,
//! 0 V elsewhere). With extra fit points (`Discretised::fit`, least-squares collocation) the
//! potential rows outnumber the unknowns: q and φ0 then minimise the squared potential error
//! over all rows while Σq = 0 stays exact (the constrained normal equations, see
//! `collocation.rs`). Any pattern is then a superposition; floating electrodes add a small
//! Schur-complement solve on the unit solutions' net charges, never a refactorisation.

use std::borrow::Cow;

use nalgebra::{DMatrix, DVector, Point3, Vector3};

use super::assembly::assemble;
use super::collocation::{mirror_rows, solve_units, solve_units_mirrored};
use super::images::{ImagePlanes, Mirror, ZMap};
use super::layout::{Layout, Potential};
use super::{FieldError, FieldSolver, MILLIAMPS_PER_AMP, Sample, check_point};

/// The potential and field of a unit-strength source; 2-D line charges and 3-D patches.
pub trait Kernel: std::fmt::Debug + Sync {
    type Source: Clone + Mirror + std::fmt::Debug + Sync;

    /// Potential at `p` of a unit source, in the kernel's own (consistent) units.
    fn potential(&self, s: &Self::Source, p: &Point3<f64>) -> f64;

    /// Adds the potential of a unit source `s` at every point of `pts` to `out` (one column of
    /// the collocation matrix). Kernels override it to reuse per-source work across the column.
    fn add_potentials(&self, s: &Self::Source, pts: &[Point3<f64>], out: &mut [f64]) {
        for (p, o) in pts.iter().zip(out.iter_mut()) {
            *o += self.potential(s, p);
        }
    }

    /// [`Kernel::add_potentials`] for a run of sources that share a support
    /// ([`Kernel::same_support`]): source k's column is `out[k·n .. (k + 1)·n]`, n = `pts.len()`.
    /// Kernels override it to share the work the sources have in common; the default does
    /// each column alone.
    fn add_potentials_shared(&self, group: &[&Self::Source], pts: &[Point3<f64>], out: &mut [f64]) {
        for (s, col) in group.iter().zip(out.chunks_mut(pts.len().max(1))) {
            self.add_potentials(s, pts, col);
        }
    }

    /// Whether source `b` is source `a` moved by `t` (to rounding), so that b's potential at
    /// p + t is a's at p; lets the assembly reuse blocks between translated electrodes
    /// (`assembly.rs`). The default never reuses.
    fn is_translate(&self, _a: &Self::Source, _b: &Self::Source, _t: &Vector3<f64>) -> bool {
        false
    }

    /// Potential and E = −∇φ at `p` of a unit source.
    fn potential_and_field(&self, s: &Self::Source, p: &Point3<f64>) -> (f64, Vector3<f64>);

    /// For 2-D kernels, the long axis along which nothing varies (inside tests ignore it).
    fn invariant_axis(&self) -> Option<Vector3<f64>> {
        None
    }

    /// The net charge of a unit-strength source: what charge neutrality (Σq = 0) and the
    /// floating electrodes' zero net charge weigh its strength by. 1 for a point, line or
    /// patch charge; a macro basis function carries its response's net charge, zero for the
    /// odd ones.
    fn net_charge(&self, _s: &Self::Source) -> f64 {
        1.0
    }

    /// Where the source sits for its far form.
    fn anchor(&self, s: &Self::Source) -> Point3<f64>;

    /// Squared distance from the anchor beyond which [`Kernel::far`] is accurate enough.
    fn far_radius2(&self, s: &Self::Source) -> f64;

    /// The cheap form (potential and E of a unit source) at offset `d` from the anchor; it
    /// carries most evaluations, so it is kept branch-free and inlinable.
    fn far(&self, d: &Vector3<f64>) -> (f64, Vector3<f64>);

    /// For 1/r kernels: the squared distance from the anchor beyond which the source is its
    /// point charge plus the traceless second moment Q (xx, xy, xz, yy, yz, zz; φ = 1/r +
    /// dᵀQd/2r⁵), and Q. The evaluation loop then skips the exact form in that zone.
    fn quadrupole_zone(&self, _s: &Self::Source) -> Option<(f64, [f64; 6])> {
        None
    }

    /// Whether sources `a` and `b` share their support (one plate's macro responses), so that a
    /// combination of them may be one source ([`Kernel::merge`]).
    /// Consecutive sources that share a support are merged for each voltage pattern, so the
    /// evaluation loop visits one source per support however many unknowns it carries. The
    /// default never merges.
    fn same_support(&self, _a: &Self::Source, _b: &Self::Source) -> bool {
        false
    }

    /// One source and its strength equal to Σ q·s over `parts` (sources sharing a support), or
    /// `None` when no single source of the kernel's kind represents the sum as accurately as
    /// the parts (then the parts are evaluated one by one).
    fn merge(&self, _parts: &[(&Self::Source, f64)]) -> Option<(Self::Source, f64)> {
        None
    }
}

/// φ and E of a unit point charge with traceless second moment `q` at offset `d` (1/r kernel).
#[inline]
pub(crate) fn point_quadrupole(q: &[f64; 6], d: &Vector3<f64>, d2: f64) -> (f64, Vector3<f64>) {
    let qd = Vector3::new(
        q[0] * d.x + q[1] * d.y + q[2] * d.z,
        q[1] * d.x + q[3] * d.y + q[4] * d.z,
        q[2] * d.x + q[4] * d.y + q[5] * d.z,
    );
    let quad = d.dot(&qd);
    let inv = 1.0 / d2.sqrt();
    let inv2 = inv * inv;
    let inv5 = inv2 * inv2 * inv;
    let phi = inv + 0.5 * quad * inv5;
    let e = d * (inv2 * inv + 2.5 * quad * inv5 * inv2) - qd * inv5;
    (phi, e)
}

/// A source's anchor and far radius, flat for the evaluation loop.
#[derive(Debug, Clone, Copy)]
struct Anchor {
    at: [f64; 3],
    far2: f64,
    /// Beyond this (and within `far2`) the point + quadrupole form with `quad`.
    mid2: f64,
    quad: [f64; 6],
}

impl Anchor {
    fn of<K: Kernel>(kernel: &K, s: &K::Source) -> Anchor {
        let a = kernel.anchor(s);
        let far2 = kernel.far_radius2(s);
        let (mid2, quad) = kernel.quadrupole_zone(s).unwrap_or((far2, [0.0; 6]));
        Anchor {
            at: [a.x, a.y, a.z],
            far2,
            mid2,
            quad,
        }
    }
}

/// A kernel's discretisation of a layout: one source and one collocation point per unknown.
#[derive(Debug, Clone)]
pub struct Discretised<S> {
    pub sources: Vec<S>,
    pub collocation: Vec<Point3<f64>>,
    /// Electrode index of each source.
    pub owner: Vec<usize>,
    /// Points on electrode surfaces between collocation points, with their electrode index,
    /// where the boundary condition is checked.
    pub test_points: Vec<(usize, Point3<f64>)>,
    /// Extra fit points (electrode index, point) for least-squares collocation; empty = the
    /// square system, one collocation point per unknown.
    pub fit: Vec<(usize, Point3<f64>)>,
    /// For each unknown, the unknown mirroring it under a mirror symmetry of the layout and of
    /// the kernel (itself on the plane), when the discretisation has one: the square system
    /// then splits into its even and odd parts (`collocation::solve_units_mirrored`).
    pub mirror: Option<Vec<usize>>,
}

// Not derived: a derive would demand `S: Default`, which sources need not be.
impl<S> Default for Discretised<S> {
    fn default() -> Self {
        Discretised {
            sources: Vec::new(),
            collocation: Vec::new(),
            owner: Vec::new(),
            test_points: Vec::new(),
            fit: Vec::new(),
            mirror: None,
        }
    }
}

impl<S> Discretised<S> {
    /// The points where the potential is imposed — the collocation points, then the extra fit
    /// points — and the electrode each belongs to: the rows of the system.
    pub fn rows(&self) -> (Vec<Point3<f64>>, Vec<usize>) {
        let points = self
            .collocation
            .iter()
            .copied()
            .chain(self.fit.iter().map(|f| f.1))
            .collect();
        let owners = self
            .owner
            .iter()
            .copied()
            .chain(self.fit.iter().map(|f| f.0))
            .collect();
        (points, owners)
    }
}

/// A factorised layout: unit solutions for every electrode, ready for any voltage pattern.
#[derive(Debug, Clone)]
pub struct ChargeSystem<K: Kernel> {
    kernel: K,
    layout: Layout,
    planes: ImagePlanes,
    disc: Discretised<K::Source>,
    /// Every source and its images ("copies"), and the index of the unknown each copies.
    copy_sources: Vec<K::Source>,
    copy_of: Vec<usize>,
    anchors: Vec<Anchor>,
    /// Runs of consecutive copies (start, length ≥ 2) that share a support
    /// ([`Kernel::same_support`]); merged into one source per run for each pattern.
    merge_runs: Vec<(usize, usize)>,
    /// Column e: source strengths for 1 V on electrode e, 0 V elsewhere.
    unit_q: DMatrix<f64>,
    /// φ0 of each unit solution.
    unit_phi0: DVector<f64>,
    /// net[(f, e)]: net charge on electrode f in unit solution e.
    net: DMatrix<f64>,
}

impl<K: Kernel> ChargeSystem<K> {
    /// Assembles, factorises and solves the unit patterns.
    pub fn new(
        kernel: K,
        layout: Layout,
        planes: ImagePlanes,
        disc: Discretised<K::Source>,
    ) -> Result<Self, FieldError> {
        let n = disc.sources.len();
        let ne = layout.electrodes.len();
        if n == 0 || disc.collocation.len() != n || disc.owner.len() != n {
            return Err(FieldError::BadDiscretisation(
                "no sources or mismatched collocation points".into(),
            ));
        }
        let maps: Vec<ZMap> = planes.maps();
        let copies: Vec<(usize, K::Source)> = maps
            .iter()
            .flat_map(|m| {
                disc.sources
                    .iter()
                    .enumerate()
                    .map(|(j, s)| (j, s.map_z(m)))
            })
            .collect();

        let (rows, row_owner) = disc.rows();
        if row_owner.iter().any(|&e| e >= ne) {
            return Err(FieldError::BadDiscretisation(
                "fit point on no electrode".into(),
            ));
        }
        let m = rows.len();
        if m < n {
            return Err(FieldError::BadDiscretisation(format!(
                "{m} collocation rows for {n} unknowns"
            )));
        }
        let charge: Vec<f64> = disc.sources.iter().map(|s| kernel.net_charge(s)).collect();
        let free = planes.is_free_space();
        let sol = match &disc.mirror {
            Some(mirror) if m == n && mirror.len() == n => {
                // A row's mirror image is the same equation: one row of each pair is assembled.
                let keep = mirror_rows(mirror);
                let kept: Vec<Point3<f64>> = keep.iter().map(|&i| rows[i]).collect();
                let kept_owner: Vec<usize> = keep.iter().map(|&i| row_owner[i]).collect();
                let p = assemble(&kernel, &disc, &copies, &kept, &kept_owner, ne, free);
                solve_units_mirrored(p, &row_owner, ne, &charge, mirror)?
            }
            _ => {
                let p = assemble(&kernel, &disc, &copies, &rows, &row_owner, ne, free);
                solve_units(p, &row_owner, ne, &charge)?
            }
        };
        if sol.iter().any(|v| !v.is_finite()) {
            return Err(FieldError::Singular("unit solutions are not finite".into()));
        }
        let unit_q = sol.rows(0, n).into_owned();
        let unit_phi0 = sol.row(n).transpose();
        let mut net = DMatrix::<f64>::zeros(ne, ne);
        for (j, &f) in disc.owner.iter().enumerate() {
            for e in 0..ne {
                net[(f, e)] += charge[j] * unit_q[(j, e)];
            }
        }
        let anchors = copies.iter().map(|(_, s)| Anchor::of(&kernel, s)).collect();
        let (copy_of, copy_sources): (Vec<usize>, Vec<K::Source>) = copies.into_iter().unzip();
        let mut merge_runs = Vec::new();
        let mut start = 0;
        for i in 1..=copy_sources.len() {
            if i == copy_sources.len()
                || !kernel.same_support(&copy_sources[i - 1], &copy_sources[i])
            {
                if i - start > 1 {
                    merge_runs.push((start, i - start));
                }
                start = i;
            }
        }
        Ok(ChargeSystem {
            kernel,
            layout,
            planes,
            disc,
            copy_sources,
            copy_of,
            anchors,
            merge_runs,
            unit_q,
            unit_phi0,
            net,
        })
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    pub fn planes(&self) -> &ImagePlanes {
        &self.planes
    }

    pub fn kernel(&self) -> &K {
        &self.kernel
    }

    pub fn discretised(&self) -> &Discretised<K::Source> {
        &self.disc
    }

    /// Number of unknown source strengths (without φ0).
    pub fn unknowns(&self) -> usize {
        self.disc.sources.len()
    }

    /// The field of one voltage pattern, by superposition of the unit solutions.
    pub fn with_pattern(&self, pattern: &[Potential]) -> Result<PatternField<'_, K>, FieldError> {
        let ne = self.layout.electrodes.len();
        if pattern.len() != ne {
            return Err(FieldError::PatternLength {
                expected: ne,
                got: pattern.len(),
            });
        }
        let mut coef = DVector::<f64>::zeros(ne);
        let mut fixed = Vec::new();
        let mut floating = Vec::new();
        for (e, p) in pattern.iter().enumerate() {
            match *p {
                Potential::Fixed(v) if v.is_finite() => {
                    coef[e] = v;
                    fixed.push(e);
                }
                Potential::Fixed(v) => {
                    return Err(FieldError::BadVoltage {
                        label: self.layout.electrodes[e].label.clone(),
                        value: v,
                    });
                }
                Potential::Floating => floating.push(e),
            }
        }
        if !floating.is_empty() && !fixed.is_empty() {
            // Floating potentials U solve net[G,G] U = −net[G,F] V_F: zero net charge on each.
            let g = floating.len();
            let mut m = DMatrix::<f64>::zeros(g, g);
            let mut b = DVector::<f64>::zeros(g);
            for (r, &f) in floating.iter().enumerate() {
                for (c, &h) in floating.iter().enumerate() {
                    m[(r, c)] = self.net[(f, h)];
                }
                b[r] = -fixed
                    .iter()
                    .map(|&e| self.net[(f, e)] * coef[e])
                    .sum::<f64>();
            }
            let u = m.lu().solve(&b).filter(|u| u.iter().all(|v| v.is_finite()));
            let u = u.ok_or_else(|| {
                FieldError::Singular("floating-electrode system is singular".into())
            })?;
            for (r, &f) in floating.iter().enumerate() {
                coef[f] = u[r];
            }
        }
        // With every electrode floating nothing drives a current: coef stays 0, no field.
        let q = &self.unit_q * &coef;
        let phi0 = self.unit_phi0.dot(&coef);
        let copy_q: Vec<f64> = self.copy_of.iter().map(|&j| q[j]).collect();
        let (sources, anchors, strength) = self.merged(copy_q);
        Ok(PatternField {
            system: self,
            sources,
            anchors,
            strength,
            q: q.iter().copied().collect(),
            phi0,
            electrode_potential: coef.iter().copied().collect(),
        })
    }
}

impl<K: Kernel> ChargeSystem<K> {
    /// The sources one pattern is evaluated with, their anchors and strengths: the copies with
    /// strengths `copy_q`, every run sharing a support merged into one source where the kernel
    /// can ([`Kernel::merge`]). Without runs, the system's own copies, borrowed.
    #[allow(clippy::type_complexity)]
    fn merged(&self, copy_q: Vec<f64>) -> (Cow<'_, [K::Source]>, Cow<'_, [Anchor]>, Vec<f64>) {
        if self.merge_runs.is_empty() {
            return (
                Cow::Borrowed(&self.copy_sources),
                Cow::Borrowed(&self.anchors),
                copy_q,
            );
        }
        let mut sources = Vec::with_capacity(self.copy_sources.len());
        let mut anchors = Vec::with_capacity(self.copy_sources.len());
        let mut strength = Vec::with_capacity(self.copy_sources.len());
        let mut next = 0;
        let mut parts = Vec::new();
        // Every copy once, in order: the unmerged ones before each run, then the run itself.
        for &(start, len) in self
            .merge_runs
            .iter()
            .chain([&(self.copy_sources.len(), 0)])
        {
            sources.extend_from_slice(&self.copy_sources[next..start]);
            anchors.extend_from_slice(&self.anchors[next..start]);
            strength.extend_from_slice(&copy_q[next..start]);
            next = start + len;
            if len == 0 {
                continue;
            }
            parts.clear();
            parts.extend((start..next).map(|i| (&self.copy_sources[i], copy_q[i])));
            if let Some((s, q)) = self.kernel.merge(&parts) {
                anchors.push(Anchor::of(&self.kernel, &s));
                sources.push(s);
                strength.push(q);
            } else {
                sources.extend_from_slice(&self.copy_sources[start..next]);
                anchors.extend_from_slice(&self.anchors[start..next]);
                strength.extend_from_slice(&copy_q[start..next]);
            }
        }
        (Cow::Owned(sources), Cow::Owned(anchors), strength)
    }
}

/// The field of one voltage pattern on a factorised layout.
#[derive(Debug, Clone)]
pub struct PatternField<'a, K: Kernel> {
    system: &'a ChargeSystem<K>,
    /// The sources the pattern is evaluated with (every copy, or runs sharing a support merged
    /// into one), their anchors and strengths.
    sources: Cow<'a, [K::Source]>,
    anchors: Cow<'a, [Anchor]>,
    strength: Vec<f64>,
    q: Vec<f64>,
    phi0: f64,
    electrode_potential: Vec<f64>,
}

impl<K: Kernel> PatternField<'_, K> {
    /// The potential every electrode ends up at (floating ones solved for), V.
    pub fn electrode_potentials(&self) -> &[f64] {
        &self.electrode_potential
    }

    /// Source strengths (kernel units), one per unknown.
    pub fn charges(&self) -> &[f64] {
        &self.q
    }

    /// The net charge on every electrode (kernel units, Σ strength × the source's net charge;
    /// zero on a floating electrode, and in sum by neutrality).
    pub fn net_charges(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.system.layout.electrodes.len()];
        let d = &self.system.disc;
        for ((s, &e), q) in d.sources.iter().zip(&d.owner).zip(&self.q) {
            out[e] += q * self.system.kernel.net_charge(s);
        }
        out
    }

    /// How many sources (copies included) the evaluation visits for this pattern: after
    /// merging the runs that share a support ([`Kernel::merge`]), one per patch.
    pub fn sources_evaluated(&self) -> usize {
        self.sources.len()
    }

    /// The book's φ0: the absolute potential of the 0 V level.
    pub fn phi0(&self) -> f64 {
        self.phi0
    }

    fn inside(&self, p: &Point3<f64>) -> Option<usize> {
        let layout = &self.system.layout;
        match self.system.kernel.invariant_axis() {
            None => layout.electrode_containing(p),
            Some(axis) => layout.electrodes.iter().position(|e| match e.as_plate() {
                Some(pl) => pl.contains_ignoring(p, &axis),
                None => e.contains(p),
            }),
        }
    }
}

impl<K: Kernel> FieldSolver for PatternField<'_, K> {
    fn try_sample(&self, p: &Point3<f64>) -> Result<Sample, FieldError> {
        check_point(p)?;
        if let Some(i) = self.inside(p) {
            return Err(FieldError::PointInsideElectrode {
                label: self.system.layout.electrodes[i].label.clone(),
                x: p.x,
                y: p.y,
                z: p.z,
            });
        }
        let mut phi = 0.0;
        let mut e = Vector3::zeros();
        let kernel = &self.system.kernel;
        for ((a, s), &qj) in self
            .anchors
            .iter()
            .zip(self.sources.iter())
            .zip(&self.strength)
        {
            let d = Vector3::new(p.x - a.at[0], p.y - a.at[1], p.z - a.at[2]);
            let d2 = d.norm_squared();
            let (ph, f) = if d2 > a.far2 {
                kernel.far(&d)
            } else if d2 > a.mid2 {
                point_quadrupole(&a.quad, &d, d2)
            } else {
                kernel.potential_and_field(s, p)
            };
            phi += qj * ph;
            e += f * qj;
        }
        let i = e * (self.system.layout.conductivity * MILLIAMPS_PER_AMP);
        let sample = Sample {
            phi: phi - self.phi0,
            current_density: i,
        };
        if sample.phi.is_finite() && i.iter().all(|v| v.is_finite()) {
            Ok(sample)
        } else {
            Err(FieldError::Singular(format!(
                "field at ({}, {}, {}) is not finite (on a source?)",
                p.x, p.y, p.z
            )))
        }
    }

    fn fallback(&self, p: &Point3<f64>) -> Sample {
        Sample {
            phi: self
                .inside(p)
                .map(|i| self.electrode_potential[i])
                .unwrap_or(0.0),
            current_density: Vector3::zeros(),
        }
    }
}

/// Segment boundaries along an edge of length `len`: spacing `h`, halved `levels` times toward
/// both corners (h/8, h/8, h/4, h/2 for three levels: the graded zone is one spacing long).
/// Corners and edges carry singular charge densities (a strip's end is a pair of 90° corners
/// where the exact potential varies like r^(2/3)); with equal spacing the 2-D error there stays
/// near 1.6 % of V however fine the spacing, because the thickness, not the spacing, sets the
/// scale. Grading resolves the singularity at the cost of 2·levels extra points per edge.
pub fn graded_cuts(len: f64, h: f64, levels: u32) -> Vec<f64> {
    let mut zone = vec![0.0];
    let mut x = 0.0;
    for k in 0..=levels {
        let s = if k == 0 {
            h / f64::from(1u32 << levels)
        } else {
            h / f64::from(1u32 << (levels + 1 - k))
        };
        x += s;
        zone.push(x);
    }
    let graded = *zone.last().unwrap_or(&0.0);
    if len < 2.0 * graded * (1.0 - 1e-9) {
        let fine = h / f64::from(1u32 << levels);
        let m = ((len / fine).round() as usize).max(1);
        return (0..=m).map(|i| len * i as f64 / m as f64).collect();
    }
    let mid = len - 2.0 * graded;
    let m = (mid / h).round() as usize;
    let mut cuts = zone.clone();
    for i in 1..=m {
        cuts.push(graded + mid * i as f64 / m as f64);
    }
    for z in zone.iter().rev() {
        cuts.push(len - z);
    }
    cuts.dedup_by(|a, b| (*a - *b).abs() < 1e-12 * len);
    cuts
}

#[cfg(test)]
mod tests {
    use super::graded_cuts;
    use crate::field::{Electrode, ImagePlanes, Layout, Macro3d, Plate, Potential};
    use nalgebra::Point3;

    /// The merging of sources that share a support (`Kernel::merge`, the macro basis): two
    /// plates' 42 responses are evaluated through one source per plate.
    #[test]
    fn merged_runs_are_one_source_per_support() {
        let plate = |l: &str, x: f64| {
            Electrode::plate(
                l,
                Plate::axis_aligned(Point3::new(x, 0.0, 15.0), [10.0, 10.0], 2),
            )
        };
        let layout = Layout::new(vec![plate("1", 0.0), plate("2", 15.0)]);
        let sys = Macro3d::macro_plates(layout, ImagePlanes::none()).unwrap();
        assert_eq!(sys.unknowns(), 42);
        let f = sys
            .with_pattern(&[Potential::Fixed(10.0), Potential::Fixed(-10.0)])
            .unwrap();
        assert_eq!(f.sources_evaluated(), 2);
    }

    /// The cuts span the edge exactly, increase, and the corner segments are h / 2^levels.
    #[test]
    fn graded_cuts_cover_the_edge() {
        for (len, h, levels) in [
            (30.0, 0.1, 5),
            (0.2, 0.1, 5),
            (4.0, 0.1, 3),
            (10.0, 5.0, 0),
            (0.05, 0.1, 2),
        ] {
            let c = graded_cuts(len, h, levels);
            assert_eq!(c[0], 0.0);
            assert!(
                (c[c.len() - 1] - len).abs() < 1e-12,
                "{len} {h} {levels}: {c:?}"
            );
            assert!(c.windows(2).all(|w| w[1] > w[0]), "{c:?}");
            if len >= 2.0 * h {
                let first = c[1] - c[0];
                assert!(
                    (first - h / f64::from(1u32 << levels)).abs() < 1e-12,
                    "{first}"
                );
            }
        }
    }
}
