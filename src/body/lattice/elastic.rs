//! The gel's elasticity and motion: springs from E and density, stepped by implicit Euler.
//!
//! Why not rapier's soft bodies or spring joints: measured when the lattice was built,
//! both soften with the step and cost 0.7 µs per joint per step or 2–4 ms per step, while the
//! book's scenes want 0.1–1 s steps of a body that is stiff against its own weight. Backward
//! Euler over the particles is stable at any step, and in the quasi-static regime of these
//! scenes (gel in a viscous solution, seconds per step) it is simply the equilibrium at each
//! step. Each step minimises the incremental potential
//!
//! ```text
//! Φ(x) = Σ mᵢ/(2h²)|xᵢ − xᵢⁿ − h vᵢⁿ|² + Σ cᵢ/(2h)|xᵢ − xᵢⁿ|² − Σ fᵢ·xᵢ
//!        + Σ_springs ½ k (|x_a − x_b| − l₀)² + contact and friction potentials
//!        + the self-contact barrier (`contact`) + the cells' volume term (`volume`, an option)
//! ```
//!
//! by Newton's method with a line search; the Hessian (springs' geometric term clamped where
//! compression makes it indefinite) is factored by Cholesky now and then, and between
//! factorisations the kept factor preconditions conjugate gradients on the current Hessian
//! (`krylov_direction`). The factor is the envelope's, after a reverse Cuthill–McKee
//! ordering (`envelope`), or faer's supernodal one after minimum degree (`sparse`), whichever
//! costs less by the entries it stores (`solver`). Rest lengths change with adsorption
//! (`active`) without touching the structure.
//!
//! The contact and friction potentials are those of the floor, obstacles and plates of the
//! rapier world (`world`): penalty ½ k d² behind each contact plane rapier gave for the step
//! (k = E × spacing) and lagged smoothed Coulomb friction with the collider's coefficient.
//!
//! Stiffness. Each hexahedral cell gives each of its 24 springs `k = β E V / l²` (V the cell's
//! volume): with β = 0.1 for edges and 0.4 for face diagonals a cubic lattice is isotropic with
//! Young's modulus E (its Poisson ratio is 1/4, the Cauchy value: central springs cannot
//! represent the gel's 1/2). A lattice with few layers lumps its in-plane stiffness on the
//! layers, which overstates bending stiffness (two layers at ±h/2 give 3× b h³/12) and, more
//! quietly, its plate Poisson ratio: two layers have no node inside the thickness to take up the
//! through-thickness strain of plate bending, so their D₁₂/D₁₁ is that of the layer faces alone,
//! 1/2 instead of 1/4, and a plate under an isotropic surface strain bends (1 + ν) further
//! (docs/physics.md §3.2). The in-plane springs of each cell — edges along each axis and the layer
//! faces' diagonals, three scales — are set so that the plate bending stiffness of the cell's
//! column (D₁₁, D₂₂, D₁₂, through-thickness strain relaxed) is the continuum lattice's
//! (`plate_scales`). The self-weight cantilever of docs/physics.md §3.4 and the free strips'
//! convergence check the result (`tests/lattice_validation.rs`, docs/VALIDATION.md).

use nalgebra::{Matrix3, Point3, Vector3};

use super::contact::SelfContact;
use super::solver::{LinearSolver, SpdMatrix};
use super::volume::{LATTICE_POISSON, RestLength, VolumeTerm, spring_scale};
use super::world::{ContactPlane, World};
use crate::design::LinearSolverChoice;
use crate::geometry::mesh::{Mesh, SpringKind, cell_springs};

/// Edge springs' share of a cell's stiffness (see the module comment).
pub const BETA_EDGE: f64 = 0.1;
/// Face diagonals' share.
pub const BETA_DIAGONAL: f64 = 0.4;

/// A spring of the body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring {
    pub a: usize,
    pub b: usize,
    pub kind: SpringKind,
    /// Stiffness, mg/s².
    pub k: f64,
    /// Rest length as built, mm.
    pub rest_init: f64,
    /// Current rest length (changed by adsorption), mm.
    pub rest: f64,
}

impl RestLength for Spring {
    fn ratio(&self) -> f64 {
        self.rest / self.rest_init
    }
}

/// A contact held fixed over one step: its normal, the collider's friction coefficient and the
/// normal force at the step's start, which set the friction of that step (friction lagged one
/// step, as in IPC-style solvers).
#[derive(Debug, Clone, Copy, PartialEq)]
struct LaggedContact {
    node: usize,
    normal: Vector3<f64>,
    force: f64,
    friction: f64,
}

/// Most Newton iterations of one solve. Steps that need more than a few are those where the
/// body goes through an event Newton contracts slowly on: a buckling or snap-through (the
/// exact Hessian indefinite, the clamped one too stiff along the soft mode), or a particle
/// resting on a plane with almost no load (its contact curvature switching on and off between
/// iterations); there every iteration shortens the correction by only a few per cent. 40 cut
/// those steps off at corrections of 2e-5–9e-2 mm (starfish-turnover: 12 of 600 steps,
/// beam-turnover 15 of 1000, the same events at any simulate.dt: docs/VALIDATION.md "Stable
/// ranges"). With 200 the few steps that still miss the tolerance are halved (`Body::step`);
/// the convergence test is unchanged, so they end at the same accuracy as every other step,
/// and a run is bit for bit as before up to its first step that needed more than 40. 200 and
/// two halvings cost less than 400 alone (starfish-turnover 1 232 against 1 501
/// factorisations; 100 left a step unconverged after two halvings; docs/PERFORMANCE.md).
pub const MAX_ITERATIONS: usize = 200;

/// Relative residual at which the conjugate gradients stop: an inexact Newton direction whose
/// error is far below the step's own contraction.
const KRYLOV_TOLERANCE: f64 = 1e-2;

/// Most times a step that missed Newton's tolerance is halved (`Body::step`): it ends as at most
/// 2^`MAX_HALVINGS` parts.
pub const MAX_HALVINGS: usize = 2;

/// Most times a step is solved for its contacts (`Body::step`).
pub const CONTACT_ROUNDS: usize = 4;

/// How far a pressed contact plane may be from rapier's plane at the particle's end before the
/// step is solved again with the new one, mm: Newton's own tolerance (`Body::tolerance`).
pub const PLANE_TOLERANCE: f64 = 1e-5;

/// The floor and obstacle contacts of one step: rapier's planes held fixed, their penalty
/// stiffness, and the friction lagged from the step's start.
struct Contacts<'a> {
    planes: &'a [ContactPlane],
    lagged: &'a [LaggedContact],
    stiffness: f64,
}

/// The friction contacts at a step's start: planes the particle presses, with their normal
/// force there.
fn lagged_friction(
    planes: &[ContactPlane],
    x0: &[Vector3<f64>],
    stiffness: f64,
) -> Vec<LaggedContact> {
    planes
        .iter()
        .filter_map(|c| {
            let d = c.distance(&x0[c.node]);
            (d < 0.0 && c.friction > 0.0).then_some(LaggedContact {
                node: c.node,
                normal: c.normal,
                force: -stiffness * d,
                friction: c.friction,
            })
        })
        .collect()
}

/// Why a step failed; the caller turns it into `SimError::Numerical` with the time.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    #[error("a particle position became {0}; reduce simulate.dt")]
    NotFinite(f64),
    #[error(
        "a particle moved at {speed:.3e} mm/s (limit {limit:.0e}): the run is blowing up; \
         reduce simulate.dt below {dt_hint:.3} s"
    )]
    Runaway {
        speed: f64,
        limit: f64,
        dt_hint: f64,
    },
    #[error(
        "cell {cell} turned inside out (volume {volume:.3e} mm³); increase simulate.resolution \
         or reduce simulate.dt below {dt_hint:.3} s"
    )]
    Inverted {
        cell: usize,
        volume: f64,
        dt_hint: f64,
    },
    #[error("the stiffness system lost positive definiteness (pivot {0:.3e}); reduce simulate.dt")]
    Indefinite(f64),
    #[error(
        "particle {node} is {depth:.3} mm inside the floor or an obstacle (limit {limit:.3} mm, \
         half a lattice cell): the contact (stiffness E × spacing) cannot hold the load; check \
         material.youngs_modulus and material.density, or reduce simulate.dt below \
         {dt_hint:.3} s if the body struck it fast"
    )]
    Penetration {
        node: usize,
        depth: f64,
        limit: f64,
        dt_hint: f64,
    },
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepStats {
    pub newton_iterations: usize,
    /// Hessian factorisations (the dominant cost; 0 when an earlier factor served).
    pub factorizations: usize,
    /// Conjugate-gradient iterations spent with a kept factor (`Body::krylov_iterations`).
    pub krylov_iterations: usize,
    /// Whether Newton met its tolerance within its iteration limit.
    pub converged: bool,
    /// Times the step was solved again because rapier's contacts at its end were not those
    /// held: a contact missed at its start, or a pressed plane that moved.
    pub contact_rounds: usize,
    /// Largest particle motion of the last Newton iteration, mm: below `Body::tolerance` when
    /// converged; otherwise the size of the correction still being made when the iteration
    /// limit stopped Newton (the order of the step's lag behind its equilibrium while Newton
    /// contracts steadily).
    pub last_correction: f64,
    /// Steps (this one or its parts) that missed the tolerance and were solved again as two
    /// halves (`Body::step`).
    pub halvings: usize,
}

impl StepStats {
    /// The effort of two consecutive parts of a step added to this one's; converged when both
    /// parts are.
    fn absorb(&mut self, part: &StepStats) {
        self.newton_iterations += part.newton_iterations;
        self.factorizations += part.factorizations;
        self.krylov_iterations += part.krylov_iterations;
        self.contact_rounds += part.contact_rounds;
        self.halvings += part.halvings;
    }
}

/// Fastest a particle of a gel in solution can plausibly move, mm/s: far above anything the
/// book's scenes show (mm per second at most), far below a blow-up.
pub const SPEED_LIMIT: f64 = 1.0e4;

/// The gel body: particles, springs and the linear solver's structure.
#[derive(Debug, Clone)]
pub struct Body {
    /// World positions, mm.
    pub x: Vec<Vector3<f64>>,
    /// Velocities, mm/s.
    pub v: Vec<Vector3<f64>>,
    /// Masses, mg.
    pub mass: Vec<f64>,
    /// Constant external force per particle (gravity less buoyancy), mg·mm/s².
    pub force: Vec<Vector3<f64>>,
    /// Linear drag coefficient per particle, mg/s (viscous drag of the solution).
    pub drag: Vec<f64>,
    pub springs: Vec<Spring>,
    /// Pinned particles do not move (the clamp).
    pub pinned: Vec<bool>,
    /// Cells (for the inverted-element check).
    pub cells: Vec<[usize; 8]>,
    /// Contact of the body's surface with itself (None: parts may pass through each other).
    pub self_contact: Option<SelfContact>,
    /// The cells' volume term when the gel's Poisson ratio is honoured (`volume`); None: the
    /// springs' own 1/4.
    pub volume: Option<VolumeTerm>,
    /// Unknown index of each free particle (pinned: `usize::MAX`).
    dof: Vec<usize>,
    /// `simulate.linear_solver`.
    solver_choice: LinearSolverChoice,
    /// The factorisation the Newton iterations use (`solver`).
    solver: LinearSolver,
    matrix: SpdMatrix,
    /// Spring neighbours of each particle, and the volume term's body diagonals (the matrix's
    /// graph before self-contact).
    adjacency: Vec<Vec<usize>>,
    /// The envelope's first column of each row (`matrix`'s structure with the envelope).
    first: Vec<usize>,
    /// Each unknown block's neighbouring blocks (`matrix`'s structure with the sparse solver).
    neighbours: Vec<Vec<usize>>,
    /// The step length the stored factor was built for (None: no valid factor).
    factored_for: Option<f64>,
    /// A reused factor is replaced when an iteration's step is longer than this fraction of
    /// the previous one (slow contraction).
    pub refactor_ratio: f64,
    /// Most conjugate-gradient iterations an iteration with a kept factor spends on the current
    /// Hessian, the factor as preconditioner (`krylov_direction`); 0: the kept factor's own
    /// direction (plain modified Newton).
    pub krylov_iterations: usize,
    /// The current Hessian's blocks for the conjugate-gradient products (unknown indices),
    /// the springs' apart (`Blocks::Listed`).
    products: Vec<(usize, usize, Matrix3<f64>)>,
    spring_products: Vec<(usize, usize, Matrix3<f64>)>,
    /// Newton stops when no particle moves more than this in an iteration, mm: 10 nm, far below
    /// what any observable resolves (1e-6 tripled the iterations of a starfish resting on its
    /// tips and moved its centre by 0.1 µm).
    pub tolerance: f64,
    /// Most Newton iterations per solve (`MAX_ITERATIONS`).
    pub max_iterations: usize,
    /// Deepest a particle may sink into the floor or an obstacle before the step fails, mm
    /// (half the shortest spring at rest).
    pub penetration_limit: f64,
    /// Free particles on the body's surface: those rapier is asked about at a step's start.
    pub surface: Vec<usize>,
    /// All free particles: those checked for penetration at a step's end.
    free: Vec<usize>,
    /// Distance from a collider within which a particle holds a contact plane for a step,
    /// beyond twice its last motion over the step, mm (the shortest spring at rest).
    pub contact_margin: f64,
}

impl Body {
    /// A body from its mesh placed in the world by `to_world`, with Young's modulus `e`
    /// (mg/(mm·s²), i.e. Pa × 1e3), density `rho` (mg/mm³) and, if given, Poisson ratio
    /// `poisson` (a volume term on each cell, `volume`; None: the springs' own 1/4), its
    /// linear systems factored as `solver_choice` says (`simulate.linear_solver`). Forces and
    /// drag start at zero.
    pub fn new(
        mesh: &Mesh,
        to_world: impl Fn(Point3<f64>) -> Point3<f64>,
        e: f64,
        rho: f64,
        poisson: Option<f64>,
        pinned: Vec<bool>,
        solver_choice: LinearSolverChoice,
    ) -> Body {
        let n = mesh.nodes.len();
        let x: Vec<Vector3<f64>> = mesh.nodes.iter().map(|p| to_world(*p).coords).collect();
        let index: std::collections::HashMap<(usize, usize), usize> = mesh
            .springs
            .iter()
            .enumerate()
            .map(|(i, s)| ((s.a, s.b), i))
            .collect();
        let mut k = vec![0.0; mesh.springs.len()];
        let layers = mesh.layers;
        // The springs keep their own ν = 1/4 in bending; the gel's enters through the volume
        // term (three layers or more, `volume`).
        let shear = poisson.map_or(1.0, spring_scale);
        for (cell, &vol) in mesh.cells.iter().zip(&mesh.cell_volumes) {
            let scales = plate_scales(&mesh.nodes, cell, layers, LATTICE_POISSON);
            let first_axis = mesh.nodes[cell[1]] - mesh.nodes[cell[0]];
            let second_axis = mesh.nodes[cell[3]] - mesh.nodes[cell[0]];
            for (a, b, kind) in cell_springs(cell) {
                let s = &mesh.springs[index[&(a, b)]];
                let (beta, f) = match kind {
                    SpringKind::EdgeInPlane => {
                        let d = mesh.nodes[b] - mesh.nodes[a];
                        let along_first = d.dot(&first_axis).abs() >= d.dot(&second_axis).abs();
                        (BETA_EDGE, scales.edge[usize::from(!along_first)])
                    }
                    SpringKind::DiagonalInPlane => (BETA_DIAGONAL, scales.diagonal),
                    SpringKind::EdgeThrough => (BETA_EDGE, 1.0),
                    SpringKind::DiagonalThrough => (BETA_DIAGONAL, 1.0),
                };
                k[index[&(a, b)]] += shear * f * beta * e * vol / (s.rest * s.rest);
            }
        }
        let springs = mesh
            .springs
            .iter()
            .zip(&k)
            .map(|(s, &k)| Spring {
                a: s.a,
                b: s.b,
                kind: s.kind,
                k,
                rest_init: s.rest,
                rest: s.rest,
            })
            .collect();
        let mass = mesh.node_volumes.iter().map(|v| v * rho).collect();

        let volume = poisson.map(|nu| {
            let spring = |a: usize, b: usize| index[&(a.min(b), a.max(b))];
            VolumeTerm::new(&mesh.nodes, &mesh.cells, &mesh.cell_volumes, e, nu, spring)
        });

        // Unknowns: free particles in reverse Cuthill–McKee order of the spring graph (and of
        // the volume term's body diagonals).
        let mut adjacency = vec![Vec::new(); n];
        let pairs = mesh.springs.iter().map(|s| (s.a, s.b));
        let diagonals = volume.iter().flat_map(|v| v.couplings());
        for (a, b) in pairs.chain(diagonals) {
            adjacency[a].push(b);
            adjacency[b].push(a);
        }
        adjacency.iter_mut().for_each(|a| {
            a.sort_unstable();
            a.dedup()
        });
        let structure = Structure::choose(&adjacency, &pinned, solver_choice, None)
            .expect("a structure when there is none to keep");
        let mut on_surface = vec![false; n];
        for f in &mesh.faces {
            for &k in &f.nodes {
                on_surface[k] = true;
            }
        }
        let surface = (0..n).filter(|&i| on_surface[i] && !pinned[i]).collect();
        let free = (0..n).filter(|&i| !pinned[i]).collect();
        let shortest = mesh
            .springs
            .iter()
            .map(|s| s.rest)
            .fold(f64::INFINITY, f64::min)
            .min(1e3);
        Body {
            v: vec![Vector3::zeros(); n],
            x,
            mass,
            force: vec![Vector3::zeros(); n],
            drag: vec![0.0; n],
            springs,
            pinned,
            cells: mesh.cells.clone(),
            self_contact: None,
            volume,
            dof: structure.dof,
            solver_choice,
            solver: structure.solver,
            matrix: structure.matrix,
            first: structure.first,
            neighbours: structure.neighbours,
            adjacency,
            factored_for: None,
            refactor_ratio: 0.25,
            krylov_iterations: crate::design::KRYLOV_ITERATIONS as usize,
            products: Vec::new(),
            spring_products: Vec::new(),
            tolerance: 1e-5,
            max_iterations: MAX_ITERATIONS,
            penetration_limit: 0.5 * shortest,
            surface,
            free,
            contact_margin: shortest,
        }
    }

    /// Number of unknowns (3 per free particle).
    pub fn unknowns(&self) -> usize {
        self.matrix.dim()
    }

    /// Entries the factorisation stores (memory ~ 8 bytes each).
    pub fn factor_entries(&self) -> usize {
        self.matrix.stored()
    }

    /// Sets `simulate.linear_solver` and rebuilds the linear system's structure for it (the
    /// unknowns are renumbered).
    pub fn set_linear_solver(&mut self, choice: LinearSolverChoice) {
        self.solver_choice = choice;
        let graph = self.graph();
        if let Some(structure) = Structure::choose(&graph, &self.pinned, choice, None) {
            self.install(structure);
        }
    }

    /// The factorisation in use.
    pub fn linear_solver(&self) -> LinearSolver {
        self.solver
    }

    fn install(&mut self, structure: Structure) {
        self.solver = structure.solver;
        self.dof = structure.dof;
        self.first = structure.first;
        self.neighbours = structure.neighbours;
        self.matrix = structure.matrix;
        self.factored_for = None;
    }

    /// The matrix's graph: the springs' (and volume term's) couplings and the self-contact
    /// candidates'.
    fn graph(&self) -> Vec<Vec<usize>> {
        let mut graph = self.adjacency.clone();
        let Some(contact) = self.self_contact.as_ref() else {
            return graph;
        };
        for (p, v) in contact.couplings() {
            graph[p].push(v);
            graph[v].push(p);
        }
        graph.iter_mut().for_each(|a| {
            a.sort_unstable();
            a.dedup()
        });
        graph
    }

    /// Assembles the Hessian of a step of `h` at the current positions, with no contacts, and
    /// factors it: the Newton solver's unit of work, which the benchmarks time per solver.
    pub fn factor_hessian(&mut self, h: f64) -> Result<(), StepError> {
        let x = self.x.clone();
        let mut rhs = vec![0.0; self.unknowns()];
        let contacts = Contacts {
            planes: &[],
            lagged: &[],
            stiffness: 0.0,
        };
        self.assemble(&x, &x, &x, h, &contacts, &mut rhs, Hessian::Exact);
        self.factored_for = None;
        self.matrix
            .factor()
            .map_err(|e| StepError::Indefinite(e.pivot))?;
        self.matrix.solve(&mut rhs);
        Ok(())
    }

    /// Advances the body by `h` seconds in `world`.
    ///
    /// rapier gives the step's contact planes at its start (`world::World::contact_planes`:
    /// colliders within one cell plus twice the particle's last motion); the Newton solve uses
    /// them as fixed f64 planes. The step is solved again, from the last solution, when its
    /// end shows the planes were not the world's: a particle inside a collider it held no
    /// plane with (it came further than the margin) gets one there, and a pressed plane that
    /// differs from rapier's at the particle's end by more than `PLANE_TOLERANCE` (a particle
    /// that slid over a curved surface) is taken again there — up to `CONTACT_ROUNDS` solves.
    ///
    /// A step whose Newton solve stops at the iteration limit is taken again from its start as
    /// two halves, each of which may be halved again, `MAX_HALVINGS` times at most. A shorter
    /// step makes Φ more convex (drag/h and m/h² grow against a buckling mode's negative
    /// stiffness) and asks Newton for a shorter way, so it converges where the full step
    /// crawled (beam-turnover: 4 of 1000 steps stay unconverged at dt = 0.1 s with 400
    /// iterations, none at 0.05 s; docs/VALIDATION.md). The step's end is then the same equilibrium, to the same
    /// tolerance, as any converged step; the adsorption's rest lengths of the whole step apply
    /// to both halves (the caller set them).
    pub fn step(&mut self, h: f64, world: &World) -> Result<StepStats, StepError> {
        self.step_halving(h, world, MAX_HALVINGS)
    }

    /// `step` with at most `halvings` halvings left.
    fn step_halving(
        &mut self,
        h: f64,
        world: &World,
        halvings: usize,
    ) -> Result<StepStats, StepError> {
        let start = (halvings > 0).then(|| (self.x.clone(), self.v.clone()));
        let whole = self.step_once(h, world)?;
        let Some((x, v)) = start.filter(|_| !whole.converged) else {
            return Ok(whole);
        };
        self.x = x;
        self.v = v;
        let mut stats = StepStats {
            halvings: whole.halvings + 1,
            ..StepStats::default()
        };
        stats.absorb(&whole);
        let first = self.step_halving(0.5 * h, world, halvings - 1)?;
        let second = self.step_halving(0.5 * h, world, halvings - 1)?;
        stats.absorb(&first);
        stats.absorb(&second);
        stats.converged = first.converged && second.converged;
        stats.last_correction = [&first, &second]
            .iter()
            .filter(|s| !s.converged)
            .map(|s| s.last_correction)
            .fold(0.0, f64::max);
        Ok(stats)
    }

    /// One step of `h` without halving (`step`).
    fn step_once(&mut self, h: f64, world: &World) -> Result<StepStats, StepError> {
        let n = self.x.len();
        let x0 = self.x.clone();
        let margin = |i: usize| self.contact_margin + 2.0 * h * self.v[i].norm();
        let mut planes = world.contact_planes(&x0, &self.surface, margin);
        // Friction is lagged from the step's start: the planes there and their normal forces.
        let lagged = lagged_friction(&planes, &x0, world.contact_stiffness);
        let mut stats = StepStats::default();
        let mut round = 0;
        let mut last: Option<Vec<Vector3<f64>>> = None;
        let x = loop {
            round += 1;
            let contacts = Contacts {
                planes: &planes,
                lagged: &lagged,
                stiffness: world.contact_stiffness,
            };
            let (x, s) = self.solve(h, &x0, &contacts, last.as_deref())?;
            stats.newton_iterations += s.newton_iterations;
            stats.factorizations += s.factorizations;
            stats.krylov_iterations += s.krylov_iterations;
            stats.converged = s.converged;
            stats.last_correction = s.last_correction;
            for p in &x {
                if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
                    return Err(StepError::NotFinite(p.x + p.y + p.z));
                }
            }
            let inside = world.penetrations(&x, &self.free);
            let held = |c: &ContactPlane| {
                planes
                    .binary_search_by_key(&(c.node, c.collider.into_raw_parts()), |q| {
                        (q.node, q.collider.into_raw_parts())
                    })
                    .is_ok()
            };
            let missed: Vec<ContactPlane> = inside
                .iter()
                .map(|p| p.plane)
                .filter(|c| !held(c))
                .collect();
            let mut moved = false;
            if round < CONTACT_ROUNDS {
                for c in planes.iter_mut() {
                    let p = &x[c.node];
                    let d = c.distance(p);
                    if d < 0.0 {
                        let now = world.plane(c.collider, c.node, p);
                        if (now.distance(p) - d).abs() > PLANE_TOLERANCE {
                            *c = now;
                            moved = true;
                        }
                    }
                }
            }
            if (missed.is_empty() && !moved) || round == CONTACT_ROUNDS {
                // Penalty contact lets a particle sink by load / stiffness; deeper than half a
                // cell it no longer describes touching (a body that sinks through the floor, or
                // one whose top layer is pushed through its bottom). The depth is rapier's.
                if let Some(p) = inside
                    .iter()
                    .filter(|p| p.depth > self.penetration_limit)
                    .max_by(|a, b| a.depth.total_cmp(&b.depth))
                {
                    return Err(StepError::Penetration {
                        node: p.plane.node,
                        depth: p.depth,
                        limit: self.penetration_limit,
                        dt_hint: h * 0.5,
                    });
                }
                break x;
            }
            stats.contact_rounds += 1;
            planes.extend(missed);
            planes.sort_by_key(|c| (c.node, c.collider.into_raw_parts()));
            last = Some(x);
        };
        // Velocities, and the checks that stop a run going bad.
        let mut fastest: f64 = 0.0;
        for i in 0..n {
            self.v[i] = (x[i] - x0[i]) / h;
            fastest = fastest.max(self.v[i].norm());
        }
        if fastest > SPEED_LIMIT {
            return Err(StepError::Runaway {
                speed: fastest,
                limit: SPEED_LIMIT,
                dt_hint: h * 0.1,
            });
        }
        self.x = x;
        for (c, cell) in self.cells.iter().enumerate() {
            let pts: Vec<Point3<f64>> = cell.iter().map(|&k| Point3::from(self.x[k])).collect();
            let vol = crate::geometry::mesh::hex_volume(&pts, &[0, 1, 2, 3, 4, 5, 6, 7]);
            if vol.is_nan() || vol <= 0.0 {
                return Err(StepError::Inverted {
                    cell: c,
                    volume: vol,
                    dt_hint: h * 0.5,
                });
            }
        }
        Ok(stats)
    }

    /// One implicit Euler step from `x0` with the contacts held fixed: the minimiser of Φ by
    /// Newton, and what it took (the caller checks the result). `warm`: the solution of an
    /// earlier solve of the same step, a start to try.
    fn solve(
        &mut self,
        h: f64,
        x0: &[Vector3<f64>],
        contacts: &Contacts,
        warm: Option<&[Vector3<f64>]>,
    ) -> Result<(Vec<Vector3<f64>>, StepStats), StepError> {
        let n = self.x.len();
        self.refresh_self_contact(x0);
        // Inertial target.
        let target: Vec<Vector3<f64>> = (0..n).map(|i| x0[i] + h * self.v[i]).collect();
        let mut x = x0.to_vec();
        let mut trial = x0.to_vec();
        let mut stats = StepStats::default();
        let m = self.unknowns();
        let mut rhs = vec![0.0; m];
        let mut energy = self.energy(&x, x0, &target, h, contacts);
        // Predictor: start from the previous step's velocity continued (the inertial target)
        // when that lowers Φ. A curling body moves steadily, so this start is already close to
        // the solution and the kept factor converges from it; from x⁰ the first iteration
        // overshot and cost a fresh factorisation most steps (starfish-turnover: 1.3k instead
        // of 2.4k factorisations, docs/PERFORMANCE.md).
        // With self-contact the jump must be one the line search could take: a pair could
        // otherwise tunnel through the barrier, or a node leave the broad phase's reach.
        let admissible = self.self_contact.as_ref().is_none_or(|c| {
            let moves: Vec<Vector3<f64>> = (0..n).map(|i| target[i] - x0[i]).collect();
            c.max_step(x0, &moves) >= 1.0
        });
        let predicted = if admissible {
            self.energy(&target, x0, &target, h, contacts)
        } else {
            f64::INFINITY
        };
        if predicted < energy {
            x.copy_from_slice(&target);
            trial.copy_from_slice(&target);
            energy = predicted;
        }
        if let Some(w) = warm {
            let admissible = self.self_contact.as_ref().is_none_or(|c| {
                let moves: Vec<Vector3<f64>> = (0..n).map(|i| w[i] - x0[i]).collect();
                c.max_step(x0, &moves) >= 1.0
            });
            let e = if admissible {
                self.energy(w, x0, &target, h, contacts)
            } else {
                f64::INFINITY
            };
            if e < energy {
                x.copy_from_slice(w);
                trial.copy_from_slice(w);
                energy = e;
            }
        }
        let mut gradient = vec![0.0; m];
        // Inexact Newton on a kept factor: the factor of an earlier Hessian (of this step or
        // an earlier one) preconditions conjugate gradients on the current Hessian
        // (`krylov_direction`), and is rebuilt at the current x only when they miss their
        // tolerance within `krylov_iterations` products or the line search cuts the step. In
        // the quasi-static scenes the Hessian hardly changes from step to step (rest lengths
        // move by ~1e-4 per step), so most steps need no factorisation at all. A slowly
        // contracting Newton (contact or friction switching, a snap-through) is then no
        // reason to refactor: the direction is already the current Hessian's. With
        // `krylov_iterations` 0 the kept factor's own direction is taken, and a step that
        // contracts by less than `refactor_ratio` refactors.
        let mut fresh_needed = self.factored_for != Some(h);
        let mut previous_step = f64::INFINITY;
        let mut iteration = 0;
        while iteration < self.max_iterations {
            iteration += 1;
            stats.newton_iterations = iteration;
            let fresh = fresh_needed;
            let krylov = !fresh && self.krylov_iterations > 0;
            let kind = if fresh {
                Hessian::Exact
            } else if krylov {
                Hessian::Product
            } else {
                Hessian::None
            };
            self.assemble(&x, x0, &target, h, contacts, &mut rhs, kind);
            if fresh {
                self.factored_for = None;
                // The exact Hessian keeps Newton quadratic where springs are compressed (a
                // plate resting on its tips converged in 30 iterations with the clamped one);
                // where compression makes it indefinite, the clamped one (positive definite by
                // construction) takes over for this factorisation.
                if self.matrix.factor().is_err() {
                    self.assemble(&x, x0, &target, h, contacts, &mut rhs, Hessian::Clamped);
                    self.matrix
                        .factor()
                        .map_err(|e| StepError::Indefinite(e.pivot))?;
                }
                self.factored_for = Some(h);
                stats.factorizations += 1;
                fresh_needed = false;
            }
            // rhs holds −∇Φ; solve H Δ = −∇Φ (H possibly an earlier Hessian: still positive
            // definite, so Δ is a descent direction).
            gradient.copy_from_slice(&rhs);
            let mut krylov_short = false;
            if krylov {
                // The direction overwrites rhs; `gradient` keeps −∇Φ.
                let k = krylov_direction(
                    &mut self.matrix,
                    &self.products,
                    &self.spring_products,
                    &gradient,
                    self.krylov_iterations,
                    &mut rhs,
                );
                stats.krylov_iterations += k.iterations;
                krylov_short = !k.converged;
            } else {
                self.matrix.solve(&mut rhs);
            }
            let directional: f64 = -gradient.iter().zip(&rhs).map(|(g, d)| g * d).sum::<f64>();
            // Self-contact caps the step: no pair may cross, no node leave the broad phase's
            // reach (`contact::SelfContact::max_step`).
            let alpha_max = self.self_contact_step(&x, &mut rhs, &mut fresh_needed);
            let mut alpha = alpha_max;
            let mut accepted = false;
            for _ in 0..30 {
                for v in 0..n {
                    let d = self.dof[v];
                    if d != usize::MAX {
                        trial[v] =
                            x[v] + alpha * Vector3::new(rhs[3 * d], rhs[3 * d + 1], rhs[3 * d + 2]);
                    }
                }
                let e = self.energy(&trial, x0, &target, h, contacts);
                // Armijo, with slack for round-off once Φ has converged to machine precision.
                if e <= energy + 1e-4 * alpha * directional + 1e-13 * energy.abs() {
                    energy = e;
                    accepted = true;
                    break;
                }
                alpha *= 0.5;
            }
            let step_max = rhs.iter().fold(0.0f64, |a, &d| a.max(d.abs())) * alpha;
            if !step_max.is_finite() {
                return Err(StepError::NotFinite(step_max));
            }
            stats.last_correction = step_max;
            if accepted {
                std::mem::swap(&mut x, &mut trial);
                trial.copy_from_slice(&x);
            }
            // A step cut short by self-contact has not shown that Newton is done.
            let full_step = step_max / alpha.max(f64::MIN_POSITIVE);
            if step_max < self.tolerance && (alpha_max >= 1.0 || full_step < self.tolerance) {
                stats.converged = true;
                break;
            }
            if !accepted {
                if fresh {
                    // Even the exact Newton direction found no decrease: Φ is flat to round-off.
                    stats.converged = step_max < 10.0 * self.tolerance;
                    break;
                }
                fresh_needed = true;
                continue;
            }
            // A stale factor that shortens the step (line search) or contracts slowly is
            // replaced; a fresh one always gets its next iteration.
            if !fresh
                && (alpha < alpha_max
                    || (!krylov && step_max > self.refactor_ratio * previous_step)
                    || krylov_short)
            {
                fresh_needed = true;
            }
            previous_step = step_max;
        }
        Ok((x, stats))
    }

    /// Rebuilds the self-contact candidates if the body has moved far enough, and widens or
    /// narrows the matrix's envelope to the couplings they may need.
    fn refresh_self_contact(&mut self, x: &[Vector3<f64>]) -> bool {
        let Some(contact) = self.self_contact.as_mut() else {
            return false;
        };
        if !contact.refresh(x) {
            return false;
        }
        self.restructure()
    }

    /// Gives the body self-contact (see `contact`) and fits the matrix to its couplings.
    pub fn enable_self_contact(&mut self, contact: SelfContact) {
        self.self_contact = Some(contact);
        self.restructure();
    }

    /// Sets the matrix's envelope to the springs' (and volume term's) plus the self-contact
    /// candidates' couplings;
    /// returns whether it changed (the factor is then void).
    fn restructure(&mut self) -> bool {
        if self.self_contact.is_none() {
            return false;
        }
        // The contact couplings join the spring graph and the unknowns are renumbered for the
        // whole: with reverse Cuthill–McKee a hairpin's two legs then sit side by side in the
        // ordering instead of widening the rows between its ends to the full matrix.
        let graph = self.graph();
        let Some(structure) =
            Structure::choose(&graph, &self.pinned, self.solver_choice, Some(self))
        else {
            return false;
        };
        self.install(structure);
        true
    }

    /// The largest fraction of the Newton step `dx` (per unknown) self-contact allows from `x`;
    /// sets `fresh_needed` when the matrix structure had to change.
    fn self_contact_step(
        &mut self,
        x: &[Vector3<f64>],
        dx: &mut [f64],
        fresh_needed: &mut bool,
    ) -> f64 {
        if self.self_contact.is_none() {
            return 1.0;
        }
        let moves: Vec<Vector3<f64>> = self
            .dof
            .iter()
            .map(|&d| {
                if d == usize::MAX {
                    Vector3::zeros()
                } else {
                    Vector3::new(dx[3 * d], dx[3 * d + 1], dx[3 * d + 2])
                }
            })
            .collect();
        // Candidates are rebuilt around x (where every touching pair is already a candidate,
        // so the energy at x is unchanged) once a node has used half the reach.
        if self.refresh_self_contact(x) {
            *fresh_needed = true;
            // The unknowns were renumbered: put the step back in the new order.
            for (v, m) in moves.iter().enumerate() {
                let d = self.dof[v];
                if d != usize::MAX {
                    dx[3 * d..3 * d + 3].copy_from_slice(m.as_slice());
                }
            }
        }
        self.self_contact
            .as_ref()
            .map_or(1.0, |c| c.max_step(x, &moves))
    }

    /// Φ(x) of the module comment.
    fn energy(
        &self,
        x: &[Vector3<f64>],
        x0: &[Vector3<f64>],
        target: &[Vector3<f64>],
        h: f64,
        contacts: &Contacts,
    ) -> f64 {
        let mut e = 0.0;
        for i in 0..x.len() {
            if self.pinned[i] {
                continue;
            }
            e += 0.5 * self.mass[i] / (h * h) * (x[i] - target[i]).norm_squared();
            e += 0.5 * self.drag[i] / h * (x[i] - x0[i]).norm_squared();
            e -= self.force[i].dot(&x[i]);
        }
        let k = contacts.stiffness;
        for c in contacts.planes {
            let d = c.distance(&x[c.node]);
            if d < 0.0 {
                e += 0.5 * k * d * d;
            }
        }
        for s in &self.springs {
            let l = (x[s.a] - x[s.b]).norm();
            e += 0.5 * s.k * (l - s.rest) * (l - s.rest);
        }
        for c in contacts.lagged {
            let u = x[c.node] - x0[c.node];
            let ut = u - c.normal * c.normal.dot(&u);
            e += c.friction * c.force * friction_potential(ut.norm(), friction_eps(h));
        }
        if let Some(contact) = &self.self_contact {
            e += contact.energy(x);
        }
        if let Some(volume) = &self.volume {
            e += volume.energy(x, &self.springs);
        }
        e
    }

    /// Fills `rhs` with −∇Φ and, if `hessian`, the matrix with ∇²Φ.
    #[allow(clippy::too_many_arguments)]
    fn assemble(
        &mut self,
        x: &[Vector3<f64>],
        x0: &[Vector3<f64>],
        target: &[Vector3<f64>],
        h: f64,
        contacts: &Contacts,
        rhs: &mut [f64],
        hessian: Hessian,
    ) {
        let with_hessian = hessian != Hessian::None;
        rhs.iter_mut().for_each(|r| *r = 0.0);
        let dof = &self.dof;
        // Where the Hessian's blocks go: the matrix to factor, or the list the conjugate
        // gradients multiply by (the same terms either way).
        let mut matrix = match hessian {
            Hessian::None => Blocks::Dropped,
            Hessian::Product => {
                self.products.clear();
                self.spring_products.clear();
                Blocks::Listed {
                    blocks: &mut self.products,
                    springs: &mut self.spring_products,
                }
            }
            Hessian::Exact | Hessian::Clamped => {
                self.matrix.clear();
                Blocks::Matrix(&mut self.matrix)
            }
        };
        let matrix = &mut matrix;
        let add_block = |i: usize, j: usize, b: &Matrix3<f64>, matrix: &mut Blocks| {
            let (di, dj) = (dof[i], dof[j]);
            if di == usize::MAX || dj == usize::MAX {
                return;
            }
            match matrix {
                Blocks::Dropped => {}
                Blocks::Matrix(m) => m.add_block(di, dj, b),
                Blocks::Listed { blocks, .. } => blocks.push((di, dj, *b)),
            }
        };
        let add_grad = |i: usize, g: &Vector3<f64>, rhs: &mut [f64]| {
            let d = dof[i];
            if d != usize::MAX {
                for c in 0..3 {
                    rhs[3 * d + c] -= g[c];
                }
            }
        };
        for i in 0..x.len() {
            if self.pinned[i] {
                continue;
            }
            let a = self.mass[i] / (h * h) + self.drag[i] / h;
            let g = self.mass[i] / (h * h) * (x[i] - target[i]) + self.drag[i] / h * (x[i] - x0[i])
                - self.force[i];
            add_grad(i, &g, rhs);
            add_block(i, i, &(Matrix3::identity() * a), matrix);
        }
        // Penalty contact with each plane: gradient k d n, Hessian k n nᵀ. The curvature is
        // also given to particles exactly on the plane: without it a gel placed at z = 0 sees
        // no floor in the Newton model and gravity sends the whole step through the floor
        // (g h² below it), which the line search can only halve away. Particles in front of it
        // get none: a stiffness they do not have slows Newton to a crawl as they lift off.
        let k = contacts.stiffness;
        for c in contacts.planes {
            let d = c.distance(&x[c.node]);
            if d <= CONTACT_BAND {
                if d < 0.0 {
                    add_grad(c.node, &(k * d * c.normal), rhs);
                }
                add_block(
                    c.node,
                    c.node,
                    &(k * c.normal * c.normal.transpose()),
                    matrix,
                );
            }
        }
        for s in &self.springs {
            let d = x[s.a] - x[s.b];
            let l = d.norm().max(1e-12);
            let nrm = d / l;
            let g = s.k * (l - s.rest) * nrm;
            add_grad(s.a, &g, rhs);
            add_grad(s.b, &(-g), rhs);
            if !with_hessian {
                continue;
            }
            let nn = nrm * nrm.transpose();
            let geometric = match hessian {
                Hessian::Clamped => (1.0 - s.rest / l).max(0.0),
                _ => 1.0 - s.rest / l,
            };
            let block = s.k * (nn + geometric * (Matrix3::identity() - nn));
            if let Blocks::Listed { springs, .. } = matrix {
                // A spring's four blocks are ±one: multiplied once (`krylov_direction`).
                springs.push((dof[s.a], dof[s.b], block));
                continue;
            }
            add_block(s.a, s.a, &block, matrix);
            add_block(s.b, s.b, &block, matrix);
            add_block(s.a, s.b, &(-block), matrix);
            add_block(s.b, s.a, &(-block), matrix);
        }
        let eps = friction_eps(h);
        for c in contacts.lagged {
            let u = x[c.node] - x0[c.node];
            let proj = Matrix3::identity() - c.normal * c.normal.transpose();
            let ut = proj * u;
            let r = ut.norm();
            let scale = c.friction * c.force * friction_slope(r, eps);
            // ∇ of μN f0(|u_t|) is μN f1(r) u_t/r; its Hessian is μN [f1'(r) t tᵀ +
            // f1(r)/r (P − t tᵀ)] with t = u_t/r, positive semi-definite since f1' ≥ 0. The
            // bound μN f1(r)/r P used before overstated the stiffness along the slip of a
            // sliding particle, so Newton crept along it (starfish-turnover: 4.3k → 2.4k
            // factorisations, docs/PERFORMANCE.md).
            let w = if r > 1e-15 {
                scale / r
            } else {
                c.friction * c.force * 2.0 / eps
            };
            add_grad(c.node, &(w * ut), rhs);
            let block = if r > 1e-15 {
                let t = ut / r;
                let tt = t * t.transpose();
                let along = c.friction * c.force * friction_curvature(r, eps);
                w * (proj - tt) + along * tt
            } else {
                w * proj
            };
            add_block(c.node, c.node, &block, matrix);
        }
        if let Some(volume) = &self.volume {
            volume.for_each(
                x,
                &self.springs,
                with_hessian,
                |i, g| add_grad(i, g, rhs),
                |i, j, b| add_block(i, j, b, matrix),
            );
        }
        // Self-contact: gradient κ b'(d) ∇d, and the Gauss–Newton Hessian κ b''(d) ∇d ∇dᵀ
        // (b'' > 0, so it is positive; the dropped b'(d) ∇²d is negative where it matters).
        if let Some(contact) = &self.self_contact {
            contact.for_each_touch(x, |t| {
                let nn = t.normal * t.normal.transpose();
                for i in 0..4 {
                    add_grad(t.nodes[i], &(t.slope * t.coefficients[i] * t.normal), rhs);
                    for j in 0..4 {
                        let block = t.curvature * t.coefficients[i] * t.coefficients[j] * nn;
                        add_block(t.nodes[i], t.nodes[j], &block, matrix);
                    }
                }
            });
        }
    }
}

/// Unknown index of each free particle in `solver`'s order of `adjacency` (`usize::MAX` for
/// pinned ones), and the envelope's first column of each unknown's row.
fn layout(
    adjacency: &[Vec<usize>],
    pinned: &[bool],
    solver: LinearSolver,
) -> (Vec<usize>, Vec<usize>) {
    let n = adjacency.len();
    let order = solver.order(adjacency);
    let mut dof = vec![usize::MAX; n];
    let mut next = 0;
    for &v in &order {
        if !pinned[v] {
            dof[v] = next;
            next += 1;
        }
    }
    let mut first = vec![0; 3 * next];
    for v in 0..n {
        if pinned[v] {
            continue;
        }
        let lo = adjacency[v]
            .iter()
            .filter(|&&w| !pinned[w])
            .map(|&w| dof[w])
            .chain(std::iter::once(dof[v]))
            .min()
            .unwrap_or(dof[v]);
        for c in 0..3 {
            first[3 * dof[v] + c] = 3 * lo;
        }
    }
    (dof, first)
}

/// A linear system's structure: the solver, the unknowns' numbering and the empty matrix.
struct Structure {
    solver: LinearSolver,
    dof: Vec<usize>,
    first: Vec<usize>,
    neighbours: Vec<Vec<usize>>,
    matrix: SpdMatrix,
}

impl Structure {
    /// The structure for `graph` with `choice` (`LinearSolverChoice::Auto`: the solver whose
    /// factor costs less, entries weighed by `LinearSolver::cost_per_entry`, the envelope on a
    /// tie), or None when `current` already serves the graph with a solver `choice` allows
    /// (same numbering, and an envelope that holds every coupling or the same sparse pattern),
    /// so its factor stays valid.
    fn choose(
        graph: &[Vec<usize>],
        pinned: &[bool],
        choice: LinearSolverChoice,
        current: Option<&Body>,
    ) -> Option<Structure> {
        let solvers: &[LinearSolver] = match choice {
            LinearSolverChoice::Envelope => &[LinearSolver::Envelope],
            LinearSolverChoice::Sparse => &[LinearSolver::Sparse],
            LinearSolverChoice::Auto => &[LinearSolver::Envelope, LinearSolver::Sparse],
        };
        type Candidate = (f64, LinearSolver, Vec<usize>, Vec<usize>, Vec<Vec<usize>>);
        let mut best: Option<(Candidate, Option<SpdMatrix>)> = None;
        for &solver in solvers {
            let (dof, first) = layout(graph, pinned, solver);
            let neighbours = block_neighbours(graph, &dof);
            let serves = |b: &Body| {
                b.solver == solver
                    && b.dof == dof
                    && match solver {
                        LinearSolver::Envelope => b.first == first,
                        LinearSolver::Sparse => b.neighbours == neighbours,
                    }
            };
            if current.is_some_and(serves) {
                return None;
            }
            // The envelope's size follows from its rows; the sparse factor's needs its
            // symbolic factorisation, which the matrix keeps if it wins.
            let (entries, matrix) = match solver {
                LinearSolver::Envelope => (envelope_entries(&first), None),
                LinearSolver::Sparse => {
                    let m = SpdMatrix::new(solver, &first, &neighbours);
                    (m.stored(), Some(m))
                }
            };
            let cost = entries as f64 * solver.cost_per_entry();
            if best.as_ref().is_none_or(|(b, _)| cost < b.0) {
                best = Some(((cost, solver, dof, first, neighbours), matrix));
            }
        }
        let ((_, solver, dof, first, neighbours), matrix) = best?;
        let matrix = matrix.unwrap_or_else(|| SpdMatrix::new(solver, &first, &neighbours));
        Some(Structure {
            solver,
            dof,
            first,
            neighbours,
            matrix,
        })
    }
}

/// Entries an envelope with rows starting at `first` stores (`Envelope::stored` before it is
/// allocated).
fn envelope_entries(first: &[usize]) -> usize {
    first.iter().enumerate().map(|(i, &f)| i - f + 1).sum()
}

/// Each unknown block's neighbouring unknown blocks in `graph` (particles numbered by `dof`,
/// pinned ones `usize::MAX` and left out), sorted: the sparse solver's pattern.
fn block_neighbours(graph: &[Vec<usize>], dof: &[usize]) -> Vec<Vec<usize>> {
    let blocks = dof.iter().filter(|&&d| d != usize::MAX).count();
    let mut neighbours = vec![Vec::new(); blocks];
    for (v, list) in graph.iter().enumerate() {
        if dof[v] == usize::MAX {
            continue;
        }
        let mine = &mut neighbours[dof[v]];
        mine.extend(list.iter().map(|&w| dof[w]).filter(|&d| d != usize::MAX));
        mine.sort_unstable();
        mine.dedup();
    }
    neighbours
}

/// Which Hessian `Body::assemble` builds along with the gradient.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Hessian {
    /// Gradient only (the stored factor is reused).
    None,
    /// The springs' full geometric stiffness, as a list of blocks to multiply by (the stored
    /// factor is reused as the conjugate gradients' preconditioner).
    Product,
    /// The springs' full geometric stiffness.
    Exact,
    /// Geometric stiffness of compressed springs dropped: positive definite.
    Clamped,
}

/// Where `Body::assemble` puts the Hessian's blocks.
enum Blocks<'a> {
    Dropped,
    Matrix(&'a mut SpdMatrix),
    /// (row block, column block, block), both triangles, and each spring's block once (its
    /// two unknowns, `usize::MAX` where pinned): y = H v by one pass.
    Listed {
        blocks: &'a mut Vec<(usize, usize, Matrix3<f64>)>,
        springs: &'a mut Vec<(usize, usize, Matrix3<f64>)>,
    },
}

/// What the conjugate gradients did (`krylov_direction`).
struct Krylov {
    iterations: usize,
    /// The relative residual reached `KRYLOV_TOLERANCE`.
    converged: bool,
}

/// An inexact Newton direction: conjugate gradients on H d = r with H the listed blocks, from
/// d = 0, preconditioned by the kept factor of an earlier Hessian. Its first iterate is the
/// kept factor's own direction, optimally scaled, so a factor close to H converges in one or
/// two products and a stale one still gives a descent direction while it lasts; the
/// factorisation, not the products, is what a step costs (docs/PERFORMANCE.md). Stops at
/// negative curvature (H indefinite past a buckling): the iterate so far, or the kept factor's
/// direction if that is the first, is still a descent direction. Written by hand: faer's
/// iterative solvers take a dense or sparse matrix, not a factor of another one as
/// preconditioner together with block products.
fn krylov_direction(
    factor: &mut SpdMatrix,
    blocks: &[(usize, usize, Matrix3<f64>)],
    springs: &[(usize, usize, Matrix3<f64>)],
    r0: &[f64],
    most: usize,
    d: &mut [f64],
) -> Krylov {
    let m = r0.len();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let product = |v: &[f64], out: &mut [f64]| {
        out.iter_mut().for_each(|o| *o = 0.0);
        let at = |i: usize| {
            if i == usize::MAX {
                Vector3::zeros()
            } else {
                Vector3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2])
            }
        };
        let mut add = |i: usize, w: Vector3<f64>| {
            if i != usize::MAX {
                for c in 0..3 {
                    out[3 * i + c] += w[c];
                }
            }
        };
        for &(i, j, b) in blocks {
            add(i, b * at(j));
        }
        for &(a, b, k) in springs {
            let w = k * (at(a) - at(b));
            add(a, w);
            add(b, -w);
        }
    };
    d.iter_mut().for_each(|x| *x = 0.0);
    let mut r = r0.to_vec();
    let mut z = r.clone();
    factor.solve(&mut z);
    let mut p = z.clone();
    let mut q = vec![0.0; m];
    let mut rz = dot(&r, &z);
    let norm0 = dot(r0, r0).sqrt();
    let mut done = Krylov {
        iterations: 0,
        converged: false,
    };
    if norm0 == 0.0 {
        done.converged = true;
        return done;
    }
    for k in 0..most {
        product(&p, &mut q);
        done.iterations = k + 1;
        let curvature = dot(&p, &q);
        // Not positive, or NaN: no step along p to take.
        if curvature.is_nan() || curvature <= 0.0 {
            if k == 0 {
                d.copy_from_slice(&z);
            }
            return done;
        }
        let a = rz / curvature;
        for i in 0..m {
            d[i] += a * p[i];
            r[i] -= a * q[i];
        }
        if dot(&r, &r).sqrt() <= KRYLOV_TOLERANCE * norm0 {
            done.converged = true;
            return done;
        }
        z.copy_from_slice(&r);
        factor.solve(&mut z);
        let rz_next = dot(&r, &z);
        let beta = rz_next / rz;
        rz = rz_next;
        for i in 0..m {
            p[i] = z[i] + beta * p[i];
        }
    }
    done
}

/// Distance at or below which a particle counts as touching for the Hessian, mm.
const CONTACT_BAND: f64 = 0.0;

/// Slip below which friction acts as a stiff spring rather than Coulomb sliding, mm:
/// 10 µm/s of slip velocity over the step — slow against the gel's motion (0.1 mm/s and up),
/// and loose enough for Newton to converge in a few iterations.
fn friction_eps(h: f64) -> f64 {
    1e-2 * h
}

/// f0 of IPC's smoothed Coulomb friction: C¹, f0' = f1 (0 at rest, 1 when sliding).
fn friction_potential(r: f64, eps: f64) -> f64 {
    if r >= eps {
        r
    } else {
        r * r / eps - r * r * r / (3.0 * eps * eps) + eps / 3.0
    }
}

/// f1' (the slope's derivative): 0 when sliding.
fn friction_curvature(r: f64, eps: f64) -> f64 {
    if r >= eps {
        0.0
    } else {
        2.0 / eps - 2.0 * r / (eps * eps)
    }
}

fn friction_slope(r: f64, eps: f64) -> f64 {
    if r >= eps {
        1.0
    } else {
        2.0 * r / eps - r * r / (eps * eps)
    }
}

/// Scales on a cell's in-plane springs (module comment): `edge[0]` on its edges along its first
/// axis (corner 0 → 1), `edge[1]` along its second (0 → 3), `diagonal` on the diagonals of its
/// layer faces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateScales {
    pub edge: [f64; 2],
    pub diagonal: f64,
}

/// Smallest scale given to a spring family: flat cells (more layers than cubic cells need) can
/// ask for less than nothing from the in-plane edges.
const MIN_SCALE: f64 = 0.05;

/// The plate bending stiffness per unit area, in units of E, of a column of `n` cells shaped like
/// one of sides `ex`, `ey`, `ez`, with the given scales on its in-plane springs: `[D11, D22, D12]`.
///
/// Homogeneous bending (κx, κy) strains a spring at height z by −z (cₓ² κx + c_y² κy) (cₓ the
/// cosine of its angle to x); in-plane springs sit on the layers, side-face diagonals at each
/// cell's mid-height. Each cell's through-thickness strain is free and minimises the energy — the
/// plate's σ_zz = 0, which the cell's through edges and side diagonals allow only as far as they
/// have nodes inside the thickness (none with two layers).
fn column_bending(ex: f64, ey: f64, ez: f64, n: usize, scales: PlateScales) -> [f64; 3] {
    let h = n as f64 * ez;
    let c2 = ex * ex / (ex * ex + ey * ey);
    let cxz = ex * ex / (ex * ex + ez * ez);
    let cyz = ey * ey / (ey * ey + ez * ez);
    let mut d = [0.0; 3];
    for j in 0..n {
        let z0 = -0.5 * h + j as f64 * ez;
        let z1 = z0 + ez;
        let zm = 0.5 * (z0 + z1);
        // Two springs of each in-plane family on each of the cell's two layers.
        let layer = 2.0 * ez * (z0 * z0 + z1 * z1);
        let mut k = Matrix3::zeros(); // energy ½ vᵀ k v in v = (κx, κy, ε_zz)
        k[(0, 0)] += layer * BETA_EDGE * scales.edge[0];
        k[(1, 1)] += layer * BETA_EDGE * scales.edge[1];
        let diagonal = Vector3::new(c2, 1.0 - c2, 0.0);
        k += layer * BETA_DIAGONAL * scales.diagonal * diagonal * diagonal.transpose();
        k[(2, 2)] += 4.0 * ez * BETA_EDGE;
        let xz = Vector3::new(-zm * cxz, 0.0, 1.0 - cxz);
        let yz = Vector3::new(0.0, -zm * cyz, 1.0 - cyz);
        k += 4.0 * ez * BETA_DIAGONAL * (xz * xz.transpose() + yz * yz.transpose());
        let relax = |a: usize, b: usize| k[(a, b)] - k[(a, 2)] * k[(2, b)] / k[(2, 2)];
        d[0] += relax(0, 0);
        d[1] += relax(1, 1);
        d[2] += relax(0, 1);
    }
    d
}

/// The scales that give the column of `cell` (`layers − 1` cells like it through the
/// thickness) the plate bending stiffness of a continuum of Poisson ratio `nu`: D₁₁ = D₂₂ =
/// E h³ / (12 (1 − ν²)) and D₁₂ = ν D₁₁ (the body passes the springs' own 1/4; two layers
/// reach up to the faces' own 1/2). Each D is linear in the scales, so they follow in
/// closed form: the diagonals from D₁₂ (the edges carry none), then each axis's edges from its
/// D. Where an axis's edges would fall below [`MIN_SCALE`] (cells flatter than about 2 : 1), they
/// stay there and the diagonals make up the bending stiffness instead of the Poisson ratio, as
/// far as they can: beyond about 3 : 1 the side diagonals alone are stiffer than the plate.
pub fn plate_scales(
    nodes: &[Point3<f64>],
    cell: &[usize; 8],
    layers: usize,
    nu: f64,
) -> PlateScales {
    let ex = (nodes[cell[1]] - nodes[cell[0]]).norm();
    let ey = (nodes[cell[3]] - nodes[cell[0]]).norm();
    let ez = (nodes[cell[4]] - nodes[cell[0]]).norm();
    let n = layers - 1;
    let h = n as f64 * ez;
    let d11 = h.powi(3) / (12.0 * (1.0 - nu * nu));
    let target = [d11, d11, nu * d11];
    let at = |edge: [f64; 2], diagonal: f64| {
        column_bending(ex, ey, ez, n, PlateScales { edge, diagonal })
    };
    let base = at([0.0, 0.0], 0.0);
    let per_edge = [
        at([1.0, 0.0], 0.0)[0] - base[0],
        at([0.0, 1.0], 0.0)[1] - base[1],
    ];
    let unit = at([0.0, 0.0], 1.0);
    let per_diagonal = [unit[0] - base[0], unit[1] - base[1], unit[2] - base[2]];
    let diagonal = ((target[2] - base[2]) / per_diagonal[2]).max(MIN_SCALE);
    let edge = [0, 1].map(|i| (target[i] - base[i] - diagonal * per_diagonal[i]) / per_edge[i]);
    if edge.iter().all(|&f| f >= MIN_SCALE) {
        return PlateScales { edge, diagonal };
    }
    let edge = edge.map(|f| f.max(MIN_SCALE));
    let needed = [0, 1].map(|i| (target[i] - base[i] - edge[i] * per_edge[i]) / per_diagonal[i]);
    PlateScales {
        edge,
        diagonal: (0.5 * (needed[0] + needed[1])).max(MIN_SCALE),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of `n` particles joined by springs of block `k · (e eᵀ + 0.3 I)` along x,
    /// plus a mass term `m I` on each: the current Hessian's lists, and the same matrix
    /// assembled for a factor.
    #[allow(clippy::type_complexity)]
    fn chain(
        n: usize,
        k: f64,
        m: f64,
    ) -> (
        Vec<(usize, usize, Matrix3<f64>)>,
        Vec<(usize, usize, Matrix3<f64>)>,
        SpdMatrix,
    ) {
        let e = Vector3::new(1.0, 0.2, -0.1).normalize();
        let spring =
            |s: usize| k * (1.0 + 0.1 * s as f64) * (e * e.transpose() + 0.3 * Matrix3::identity());
        let diagonal: Vec<_> = (0..n).map(|i| (i, i, m * Matrix3::identity())).collect();
        let springs: Vec<_> = (0..n - 1).map(|s| (s, s + 1, spring(s))).collect();
        let neighbours: Vec<Vec<usize>> = (0..n)
            .map(|b| {
                [b.checked_sub(1), (b + 1 < n).then_some(b + 1)]
                    .into_iter()
                    .flatten()
                    .collect()
            })
            .collect();
        let mut matrix = SpdMatrix::new(LinearSolver::Sparse, &[], &neighbours);
        for (i, _, d) in &diagonal {
            matrix.add_block(*i, *i, d);
        }
        for (a, b, kb) in &springs {
            matrix.add_block(*a, *a, kb);
            matrix.add_block(*b, *b, kb);
            matrix.add_block(*b, *a, &(-kb));
        }
        (diagonal, springs, matrix)
    }

    /// H v from the lists, written out block by block (not through `krylov_direction`).
    fn times(
        diagonal: &[(usize, usize, Matrix3<f64>)],
        springs: &[(usize, usize, Matrix3<f64>)],
        v: &[f64],
    ) -> Vec<f64> {
        let mut out = vec![0.0; v.len()];
        let at = |i: usize| Vector3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
        for (i, _, d) in diagonal {
            let w = d * at(*i);
            (0..3).for_each(|c| out[3 * i + c] += w[c]);
        }
        for (a, b, k) in springs {
            let w = k * (at(*a) - at(*b));
            (0..3).for_each(|c| {
                out[3 * a + c] += w[c];
                out[3 * b + c] -= w[c];
            });
        }
        out
    }

    #[test]
    fn conjugate_gradients_with_a_kept_factor_solve_the_current_hessian() {
        let n = 12;
        let r: Vec<f64> = (0..3 * n).map(|i| (0.9 * i as f64).cos()).collect();
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let residual = |d: &[f64], diag: &[_], springs: &[_]| {
            let hd = times(diag, springs, d);
            norm(&hd.iter().zip(&r).map(|(a, b)| a - b).collect::<Vec<_>>()) / norm(&r)
        };
        // The factor of the matrix itself: one product, the exact solution.
        let (diag, springs, mut matrix) = chain(n, 5.0, 1.0);
        matrix.factor().unwrap();
        let mut d = vec![0.0; 3 * n];
        let k = krylov_direction(&mut matrix, &diag, &springs, &r, 8, &mut d);
        assert!(
            k.converged && k.iterations == 1,
            "{} iterations",
            k.iterations
        );
        assert!(residual(&d, &diag, &springs) < 1e-12);
        // A factor of springs 3× softer (a stale Hessian): a few more products, the current
        // Hessian's solution to the stated relative residual; the kept factor's own direction
        // alone is far off.
        let (_, _, mut stale) = chain(n, 5.0 / 3.0, 1.0);
        stale.factor().unwrap();
        let mut own = r.clone();
        stale.solve(&mut own);
        assert!(residual(&own, &diag, &springs) > 0.3);
        let k = krylov_direction(&mut stale, &diag, &springs, &r, 20, &mut d);
        assert!(
            k.converged && k.iterations > 1,
            "{} iterations",
            k.iterations
        );
        assert!(residual(&d, &diag, &springs) <= KRYLOV_TOLERANCE);
        // A budget too small to converge says so.
        let k = krylov_direction(&mut stale, &diag, &springs, &r, 1, &mut d);
        assert!(!k.converged && k.iterations == 1);
        // Negative curvature on the first product (H indefinite: negative masses): the kept
        // factor's direction, a descent direction of the factored model.
        let neg: Vec<_> = diag.iter().map(|(i, j, b)| (*i, *j, -30.0 * b)).collect();
        let k = krylov_direction(&mut matrix, &neg, &springs, &r, 8, &mut d);
        let mut exact = r.clone();
        matrix.solve(&mut exact);
        assert!(!k.converged && k.iterations == 1);
        assert_eq!(d, exact);
    }

    fn cell_of(ex: f64, ey: f64, ez: f64) -> Vec<Point3<f64>> {
        [
            [0., 0., 0.],
            [ex, 0., 0.],
            [ex, ey, 0.],
            [0., ey, 0.],
            [0., 0., ez],
            [ex, 0., ez],
            [ex, ey, ez],
            [0., ey, ez],
        ]
        .iter()
        .map(|p| Point3::from(*p))
        .collect()
    }

    const CELL: [usize; 8] = [0, 1, 2, 3, 4, 5, 6, 7];

    /// Plate theory (Timoshenko, *Theory of Plates and Shells*, §1–2): D₁₁ = E h³ / (12 (1 − ν²)),
    /// D₁₂ = ν D₁₁, here with the springs' ν = 1/4.
    fn plate_theory(h: f64) -> [f64; 3] {
        plate_theory_nu(h, 0.25)
    }

    fn plate_theory_nu(h: f64, nu: f64) -> [f64; 3] {
        let d = h.powi(3) / (12.0 * (1.0 - nu * nu));
        [d, d, nu * d]
    }

    #[test]
    fn unscaled_cubic_columns_tend_to_plate_theory_and_two_layers_have_poisson_one_half() {
        let one = PlateScales {
            edge: [1.0, 1.0],
            diagonal: 1.0,
        };
        // Two layers: the faces' springs alone, 3× the second moment and D₁₂/D₁₁ = 1/2.
        let d = column_bending(1.0, 1.0, 1.0, 1, one);
        assert!((d[0] / plate_theory(1.0)[0] - 2.25).abs() < 1e-12);
        assert!((d[2] / d[0] - 0.5).abs() < 1e-12);
        // 128 cells through: the continuum lattice, within 0.1 %.
        let n = 128;
        let d = column_bending(1.0 / n as f64, 1.0 / n as f64, 1.0 / n as f64, n, one);
        let t = plate_theory(1.0);
        for i in 0..3 {
            assert!(
                (d[i] / t[i] - 1.0).abs() < 1e-3,
                "{i}: {} vs {}",
                d[i],
                t[i]
            );
        }
    }

    #[test]
    fn plate_scales_give_the_plate_its_bending_stiffness_and_poisson_ratio() {
        // Cubic two-layer cells: edges 2/3, diagonals 2/9.
        let s = plate_scales(&cell_of(1.0, 1.0, 1.0), &CELL, 2, LATTICE_POISSON);
        assert!((s.edge[0] - 2.0 / 3.0).abs() < 1e-12 && (s.edge[1] - 2.0 / 3.0).abs() < 1e-12);
        assert!((s.diagonal - 2.0 / 9.0).abs() < 1e-12);
        // Oblong cells, three layers: all three stiffnesses exact.
        for (ex, ey, ez, layers) in [(0.6, 0.5, 0.5, 3), (0.5, 0.5, 0.5, 3), (0.3, 0.3, 0.25, 5)] {
            let s = plate_scales(&cell_of(ex, ey, ez), &CELL, layers, LATTICE_POISSON);
            let n = layers - 1;
            let d = column_bending(ex, ey, ez, n, s);
            let t = plate_theory(n as f64 * ez);
            for i in 0..3 {
                assert!(
                    (d[i] / t[i] - 1.0).abs() < 1e-9,
                    "{ex} {ey} {ez} {layers} {i}"
                );
            }
        }
        // Other ratios at two layers, up to the faces' own 1/2.
        for nu in [0.3, 0.45, 0.49] {
            let s = plate_scales(&cell_of(1.0, 1.0, 1.0), &CELL, 2, nu);
            let d = column_bending(1.0, 1.0, 1.0, 1, s);
            let t = plate_theory_nu(1.0, nu);
            for i in 0..3 {
                assert!((d[i] / t[i] - 1.0).abs() < 1e-9, "ν {nu}, {i}");
            }
        }
        // Many cubic layers: hardly scaled.
        let s = plate_scales(&cell_of(0.025, 0.025, 0.025), &CELL, 41, LATTICE_POISSON);
        assert!(
            s.edge
                .iter()
                .chain([&s.diagonal])
                .all(|f| (f - 1.0).abs() < 0.02),
            "{s:?}"
        );
    }

    #[test]
    fn flat_cells_keep_the_floor_and_their_bending_stiffness() {
        // 1.1 × 1.1 × 0.5 mm cells, three layers: the edges would need less than nothing, the
        // diagonals make up D₁₁.
        let s = plate_scales(&cell_of(1.1, 1.1, 0.5), &CELL, 3, LATTICE_POISSON);
        assert_eq!(s.edge, [MIN_SCALE, MIN_SCALE]);
        let d = column_bending(1.1, 1.1, 0.5, 2, s);
        assert!((d[0] / plate_theory(1.0)[0] - 1.0).abs() < 1e-9);
        // Four cells through a 1 mm plate of 1 mm cells: the side diagonals alone are stiffer
        // than the plate, and every family stays at the floor.
        let s = plate_scales(&cell_of(1.0, 1.0, 0.25), &CELL, 5, LATTICE_POISSON);
        assert_eq!((s.edge, s.diagonal), ([MIN_SCALE, MIN_SCALE], MIN_SCALE));
        assert!(column_bending(1.0, 1.0, 0.25, 4, s)[0] > plate_theory(1.0)[0]);
    }
}
