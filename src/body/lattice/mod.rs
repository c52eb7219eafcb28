//! The 3-D mass-spring gel body (docs/physics.md §3.2): a particle lattice following the real faces,
//! springs from E and density, adsorption on every surface element, gravity less buoyancy,
//! viscous drag, the tank floor, obstacles and the electrode plates with friction, and a clamp.
//!
//! Pieces: `geometry::mesh` builds the lattice; [`elastic`] carries its elasticity and motion
//! (implicit Euler, Newton on a sparse Cholesky — why not rapier's own mechanisms is said
//! there and in docs/PERFORMANCE.md); [`world`] is the rapier world the body lives in: the
//! floor, the design's obstacles and the electrode plates as fixed rigid bodies with colliders,
//! and the contacts between them and the particles (f64 planes taken from rapier once per
//! step); [`active`] turns the field into α and rest lengths; [`contact`] keeps the body's
//! surface off itself (a barrier in the same Newton solve). [`Lattice`] is the model `sim`'s
//! time loop steps.
//!
//! Fields: the ideal uniform one, or the charge simulation of `crate::field` for electrode
//! arrays and matrices, sampled at the surface faces (`active::FaceCurrents`).
//!
//! Not here: rigid objects that move (the world's bodies are fixed; a moving one would be
//! stepped by rapier between gel steps).

pub mod active;
pub mod contact;
pub mod elastic;
pub mod envelope;
pub mod solver;
pub mod sparse;
pub mod volume;
pub mod world;

use nalgebra::{Point3, Vector3};

use super::{BodyError, Closing, Excitation, Model, Snapshot};
use crate::chem::AdsorptionLaw;
use crate::control::Drive;
use crate::design::{End, Fixture, LoadedDesign, Placement, Shape};
use crate::geometry::mesh::{self, FaceTag, Mesh};
use crate::geometry::{Frame, GelShape};
use active::{FaceCurrents, HeldCurrent, SolvedField, Surface};
use elastic::{Body, StepError};
use world::World;

/// A design's body, built and placed: the mesh (gel frame), its frame and the body (world).
pub struct Scene {
    pub shape: GelShape,
    pub mesh: Mesh,
    pub frame: Frame,
    pub body: Body,
    /// The rapier world: floor, obstacles and electrode plates as fixed rigid bodies.
    pub world: World,
    pub surface: Surface,
    probe: Probe,
}

/// 1 Pa in mg/(mm·s²).
const PASCAL: f64 = 1.0e3;

impl Scene {
    /// Builds the lattice scene of a design: mesh, placement, clamp, gravity less buoyancy,
    /// drag and contacts.
    pub fn new(loaded: &LoadedDesign) -> Result<Scene, BodyError> {
        Scene::with_layer_factor(loaded, None)
    }

    /// [`Scene::new`] with p_l / p_dv given (None: 1 for two layers, else measured on a unit
    /// strip of the same cells, [`unit_strip_layer_factor`]).
    fn with_layer_factor(
        loaded: &LoadedDesign,
        layer_factor: Option<f64>,
    ) -> Result<Scene, BodyError> {
        let design = &loaded.design;
        let material = &loaded.material;
        let shape = GelShape::from_gel(&design.gel)?;
        let mut mesh = Mesh::for_design(&shape, &design.simulate)?;
        let scatter = design.simulate.scatter.map(Imperfections::new);
        if let Some(sc) = &scatter {
            let factors = sc.thickness_factors(mesh.columns.len());
            mesh = mesh.with_thickness_factors(&factors);
        }
        let frame = Frame::of(&design.gel.placement, &shape)?;
        let pinned = pinned_nodes(&mesh, &shape, &design.gel.fixture);
        let mut body = Body::new(
            &mesh,
            |p| frame.to_world(p),
            material.youngs_modulus * PASCAL,
            material.density,
            material.poisson_ratio,
            pinned,
            design.simulate.linear_solver,
        );
        body.krylov_iterations = design.simulate.krylov_iterations as usize;
        if let Some(sc) = &scatter {
            let factors = sc.modulus_factors(body.springs.len());
            for (s, f) in body.springs.iter_mut().zip(factors) {
                s.k *= f;
            }
        }
        let env = &design.environment;
        let g = env.gravity * env.gravity_scale;
        let net = material.density - design.solution.density;
        for (f, v) in body.force.iter_mut().zip(&mesh.node_volumes) {
            *f = Vector3::new(0.0, 0.0, -g * net * v);
        }
        body.drag = drag_coefficients(&mesh, &body, design.solution.viscosity * PASCAL);
        let self_contact = contact::SelfContact::new(
            &mesh,
            body.springs.iter().map(|s| (s.a, s.b)),
            &body.x,
            material.youngs_modulus * PASCAL,
        );
        body.enable_self_contact(self_contact);
        // The floor is the tank's, at z = 0; a held gel that reaches below it is in a scene
        // without one (e.g. a strip between plates described about the world origin).
        let lowest = body.x.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
        let floor = matches!(design.gel.placement, Placement::Floor(_)) || lowest >= -1e-9;
        let world = World::of_design(
            design,
            &frame,
            &shape,
            floor,
            material.youngs_modulus * PASCAL * mesh.spacing[0].min(mesh.spacing[1]),
        );
        let factor = match layer_factor {
            Some(f) => f,
            None if mesh.layers <= 2 => 1.0,
            None => unit_strip_layer_factor(
                mesh.spacing[0].min(mesh.spacing[1]),
                shape.min_thickness(design.simulate.resolution.max(1e-3)),
                mesh.layers as u32,
            )?,
        };
        // One-sided occupancy puts a strip's whole strain on the face the current enters, where
        // the signed law splits it ±p_l α over both: twice the strain per α keeps the
        // curvature of a strip in a held current (docs/physics.md §3.2).
        let faces_factor = if material.desorption_ratio.is_some() {
            2.0
        } else {
            1.0
        };
        let surface = Surface::new(
            &mesh,
            &body.springs,
            material.active_gain() * factor * faces_factor,
            material.absorption_capacity.is_some(),
        );
        let probe = Probe::new(
            &mesh,
            &shape,
            &design.gel.outline,
            &design.gel.fixture,
            &frame,
        );
        Ok(Scene {
            shape,
            mesh,
            frame,
            body,
            world,
            surface,
            probe,
        })
    }

    /// The observables of the result contract at the body's current shape.
    pub fn observables(&self, previous_angle: Option<f64>) -> Observables {
        let mut obs = self
            .probe
            .measure(&self.body.x, &self.world, previous_angle);
        if let Some(c) = &self.body.self_contact {
            obs.self_contacts = c.touching_nodes(&self.body.x) as f64;
        }
        obs
    }

    /// Holds α = +`alpha` on every top face and −`alpha` on every bottom face (no field) and
    /// returns the body's |tip angle| at rest under it (four 10 s steps: the scenes this is for
    /// have no gravity and no load, so the first step already lands at equilibrium). The unit
    /// problem of [`unit_strip_layer_factor`] and of the lattice's validation.
    pub fn bend_by_surface_strain(&mut self, alpha: f64) -> Result<f64, StepError> {
        for (f, face) in self.mesh.faces.iter().enumerate() {
            self.surface.alpha[f] = match face.tag {
                FaceTag::Top => alpha,
                FaceTag::Bottom => -alpha,
                FaceTag::Side => 0.0,
            };
        }
        self.surface.apply(&mut self.body.springs);
        for _ in 0..4 {
            self.body.step(10.0, &self.world)?;
        }
        Ok(self.observables(None).tip_angle.abs())
    }
}

/// p_l / p_dv for a lattice of more than two layers, measured on the lattice itself: a clamped
/// strip 16 cells long and 2 wide of cells `spacing` mm across, `h` mm thick in `layers`
/// layers, in air without gravity, whose top faces hold α = +1e-3 and bottom faces −1e-3,
/// turns its tip by θ at p_l = 1; the factor makes it 2 α L / h, the multi-link model's
/// (docs/physics.md §3.2). The lumped-moment formula this replaces overstated p_l by 26–64 %
/// above two layers (docs/VALIDATION.md "Stable ranges").
pub fn unit_strip_layer_factor(spacing: f64, h: f64, layers: u32) -> Result<f64, BodyError> {
    const ALPHA: f64 = 1e-3;
    let cells = 16.0;
    let length = cells * spacing;
    let text = format!(
        r#"name = "unit-strip"
[material]
density = 1.0
[solution]
density = 1.2e-3
viscosity = 1.8e-5
[environment]
gravity_scale = 0.0
[gel]
outline = {{ kind = "rectangle", length = {total}, width = {width} }}
thickness = {{ kind = "uniform", value = {h} }}
fixture = {{ kind = "clamp", end = "-x", length = {spacing} }}
placement = {{ on = "held", origin = [0.0, 0.0, 20.0], x_axis = "+x", normal = "+z" }}
[electrodes]
kind = "uniform"
[[program.step]]
current_density = 0.0
duration = 1.0
[simulate]
model = "lattice"
resolution = {spacing}
layers = {layers}
"#,
        total = length + spacing,
        width = 2.0 * spacing,
    );
    let failed =
        |why: String| BodyError::Numerical(format!("the unit strip of the layer factor: {why}"));
    let loaded = crate::design::load_bytes("unit-strip.toml", text.as_bytes(), &[])
        .map_err(|e| failed(e.to_string()))?;
    let mut scene = Scene::with_layer_factor(&loaded, Some(1.0))?;
    let theta = scene
        .bend_by_surface_strain(ALPHA)
        .map_err(|e| failed(e.to_string()))?;
    Ok(2.0 * ALPHA * length / h / theta)
}

/// Named observables of one instant (see docs/result-format.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observables {
    pub tip: Vector3<f64>,
    pub tip_angle: f64,
    pub center_height: f64,
    /// The centre particle's position in plan, mm: where an operator that follows the gel is
    /// placed (docs/physics.md §6.3, the lumped point of the book's turning over).
    pub center_xy: [f64; 2],
    pub end_to_end: f64,
    pub floor_contacts: f64,
    /// Surface nodes within the self-contact margin of another part of the body.
    pub self_contacts: f64,
    /// Curvature of the body's mid-surface along the gel's own x and y axes, 1/mm, positive
    /// when it bulges toward the gel's top normal (on the floor: a dome, the book's convex).
    pub curvature: [f64; 2],
    /// Principal curvatures of the same fit, largest first, 1/mm.
    pub principal_curvatures: [f64; 2],
    /// Mean over the body's columns of the cosine between the column's thickness direction
    /// (bottom → top particle) and the gel's initial top normal: 1 as placed, ~0 for a closed
    /// hairpin or a body on its side, −1 upside down (docs/physics.md §6.3's turning over).
    pub orientation: f64,
    /// Particles touching a design obstacle (within [`TOUCH_DISTANCE`] of its surface).
    pub obstacle_contacts: f64,
    /// Angle spanned about the first cylinder obstacle's axis by the particles touching it,
    /// rad: the arc of a strip curled around a spacer (docs/physics.md §6.3).
    pub wrap_angle: f64,
    /// Extremities (ends, rays, tentacles) with a particle on the floor, and facing it.
    pub tips_on_floor: f64,
    pub tips_facing_down: f64,
    /// The largest angle of an extremity's tip above its outward rest direction, rad: π/2
    /// when a ray tip has turned vertical (the book's starfish switching rule, §6.3).
    pub ray_tip_angle: f64,
    /// The book's turning-over criterion (`Probe::extremities`): 0 not turned; a strip ±1 by
    /// the direction it turned (toward its +x or −x end); a star or cross 1.
    pub turned_over: f64,
}

/// A particle this close to a design obstacle's surface (or inside it) touches it, mm: a tenth
/// of the 1 mm lattice cell (the book's resolution). A pressed particle sits ~1e-3 mm inside;
/// 0.02 mm was tried first and made the contact arc of curl-m2 flicker by a whole lattice row
/// (~30°) between steps as rows lifted by a few hundredths of a millimetre.
pub const TOUCH_DISTANCE: f64 = 0.1;

impl Observables {
    pub fn named(&self) -> [(&'static str, f64); 21] {
        [
            ("tip_x", self.tip.x),
            ("tip_y", self.tip.y),
            ("tip_z", self.tip.z),
            ("tip_angle", self.tip_angle),
            ("center_height", self.center_height),
            ("end_to_end", self.end_to_end),
            ("floor_contacts", self.floor_contacts),
            ("self_contacts", self.self_contacts),
            ("curvature_x", self.curvature[0]),
            ("curvature_y", self.curvature[1]),
            ("curvature_max", self.principal_curvatures[0]),
            ("curvature_min", self.principal_curvatures[1]),
            ("orientation", self.orientation),
            ("obstacle_contacts", self.obstacle_contacts),
            ("wrap_angle", self.wrap_angle),
            ("tips_on_floor", self.tips_on_floor),
            ("tips_facing_down", self.tips_facing_down),
            ("ray_tip_angle", self.ray_tip_angle),
            ("turned_over", self.turned_over),
            ("center_x", self.center_xy[0]),
            ("center_y", self.center_xy[1]),
        ]
    }
}

/// Curvatures of a surface given as points (world frame), measured in the frame whose in-plane
/// axes are `u`, `v` and normal `w` (unit, orthogonal): the least-squares quadric
/// `w = c0 + c1 u + c2 v + c3 u² + c4 u v + c5 v²` through the points, centred on their mean.
/// Its second derivatives are the curvatures where the surface is nearly flat in that frame
/// (slopes small), and a body-wide average of them where it is not: a plate bent into an arch
/// of radius R over its length gives ~1/R along the arch. Returns ([κ_u, κ_v], [κ_1, κ_2]),
/// signed positive toward −w·(second derivative), i.e. bulging toward +w; zeros when the
/// points do not span a quadric (fewer than 6, or all on a line).
pub fn quadric_curvatures(
    points: &[Vector3<f64>],
    u: &Vector3<f64>,
    v: &Vector3<f64>,
    w: &Vector3<f64>,
) -> ([f64; 2], [f64; 2]) {
    if points.len() < 6 {
        return ([0.0; 2], [0.0; 2]);
    }
    let mean = points.iter().sum::<Vector3<f64>>() / points.len() as f64;
    let mut ata = nalgebra::Matrix6::<f64>::zeros();
    let mut atb = nalgebra::Vector6::<f64>::zeros();
    for p in points {
        let d = p - mean;
        let (a, b, h) = (d.dot(u), d.dot(v), d.dot(w));
        let row = nalgebra::Vector6::new(1.0, a, b, a * a, a * b, b * b);
        ata += row * row.transpose();
        atb += row * h;
    }
    let Some(c) = ata.cholesky().map(|f| f.solve(&atb)) else {
        return ([0.0; 2], [0.0; 2]);
    };
    // Bulging toward +w is a negative second derivative: κ = −∂²w.
    let (huu, huv, hvv) = (-2.0 * c[3], -c[4], -2.0 * c[5]);
    let mean_k = 0.5 * (huu + hvv);
    let radius = (0.25 * (huu - hvv).powi(2) + huv * huv).sqrt();
    ([huu, hvv], [mean_k + radius, mean_k - radius])
}

/// Seeded imperfections of the cast gel (`simulate.scatter`): a factor per lattice column on
/// its thickness and one per spring on its stiffness, each 1 + σ·g with g a standard normal
/// cut at ±3 (Box–Muller on ChaCha8, so the same seed gives the same gel on every machine).
/// The two streams are separate, so changing one size leaves the other's draws as they were.
struct Imperfections {
    scatter: crate::design::Scatter,
}

impl Imperfections {
    fn new(scatter: crate::design::Scatter) -> Imperfections {
        Imperfections { scatter }
    }

    fn factors(&self, stream: u64, sigma: f64, n: usize) -> Vec<f64> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.scatter.seed);
        rng.set_stream(stream);
        (0..n)
            .map(|_| {
                let (u, v): (f64, f64) = (rng.random(), rng.random());
                let g = (-2.0 * (1.0 - u).ln()).sqrt() * (std::f64::consts::TAU * v).cos();
                1.0 + sigma * g.clamp(-3.0, 3.0)
            })
            .collect()
    }

    fn thickness_factors(&self, columns: usize) -> Vec<f64> {
        self.factors(1, self.scatter.thickness, columns)
    }

    fn modulus_factors(&self, springs: usize) -> Vec<f64> {
        self.factors(2, self.scatter.modulus, springs)
    }
}

/// Where observables are read on the lattice.
#[derive(Debug, Clone)]
struct Probe {
    /// Nodes of the free end (tip) and of the end before it (one cell back).
    tip: Vec<usize>,
    before_tip: Vec<usize>,
    /// Nodes of the opposite end.
    other_end: Vec<usize>,
    /// Bottom node of the column nearest the region's centre.
    centre: usize,
    /// World directions of the tip's rest tangent and of the bending normal (the top face).
    along: Vector3<f64>,
    normal: Vector3<f64>,
    /// World directions of the gel's own x and y axes (curvatures are measured along them).
    axes: [Vector3<f64>; 2],
    /// Particle layers per column (node `column * layers + k`).
    layers: usize,
    /// The gel's extremities: its two ends, or its rays and tentacles (`Extremity::of`).
    extremities: Vec<Extremity>,
}

/// One end of a strip, ray of a starfish or tentacle of a cross: the columns at its tip and
/// the cell behind them, and its outward direction at rest (world, horizontal as laid). The
/// book judges turning over by them (docs/physics.md §6.3): the beam's ends, the starfish's
/// rays on the floor, and the starfish's switching rule, a ray tip turning vertical.
#[derive(Debug, Clone)]
struct Extremity {
    tip: Vec<usize>,
    inner: Vec<usize>,
    /// Bottom-to-top node pairs of the tip's columns.
    columns: Vec<(usize, usize)>,
    outward: Vector3<f64>,
}

impl Extremity {
    /// A star's rays, a cross's tentacles, or else the two ends along the gel's x. Each takes
    /// the columns in its angular sector about the outline's centre (a half-turn split evenly
    /// between the extremities): the tip is the outermost half cell of the sector, the inner
    /// set the cell behind it.
    fn of(mesh: &Mesh, outline: &Shape, shape: &GelShape, frame: &Frame) -> Vec<Extremity> {
        let (centre, directions): ([f64; 2], Vec<f64>) = match outline {
            Shape::Star(s) => (
                s.center,
                (0..s.rays)
                    .map(|k| (s.angle + 360.0 * k as f64 / s.rays as f64).to_radians())
                    .collect(),
            ),
            Shape::Cross(c) => (
                c.center,
                (0..4)
                    .map(|k| (c.angle + 90.0 * k as f64).to_radians())
                    .collect(),
            ),
            _ => {
                let (lo, hi) = shape.bounds();
                (
                    [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])],
                    vec![0.0, std::f64::consts::PI],
                )
            }
        };
        let half_sector = std::f64::consts::PI / directions.len() as f64;
        let cell = mesh.spacing[0].max(mesh.spacing[1]);
        directions
            .iter()
            .map(|&dir| {
                let out = [dir.cos(), dir.sin()];
                let along = |c: usize| {
                    let p = mesh.columns[c];
                    (p[0] - centre[0]) * out[0] + (p[1] - centre[1]) * out[1]
                };
                let sector: Vec<usize> = (0..mesh.columns.len())
                    .filter(|&c| {
                        let p = mesh.columns[c];
                        let lateral = (p[1] - centre[1]) * out[0] - (p[0] - centre[0]) * out[1];
                        lateral.atan2(along(c)).abs() < half_sector
                    })
                    .collect();
                let far = sector
                    .iter()
                    .map(|&c| along(c))
                    .fold(f64::NEG_INFINITY, f64::max);
                let nodes = |cols: &[usize]| -> Vec<usize> {
                    cols.iter()
                        .flat_map(|&c| (0..mesh.layers).map(move |k| c * mesh.layers + k))
                        .collect()
                };
                let tip_cols: Vec<usize> = sector
                    .iter()
                    .copied()
                    .filter(|&c| along(c) > far - 0.5 * cell)
                    .collect();
                let inner_cols: Vec<usize> = sector
                    .iter()
                    .copied()
                    .filter(|&c| (far - 1.5 * cell..=far - 0.5 * cell).contains(&along(c)))
                    .collect();
                Extremity {
                    tip: nodes(&tip_cols),
                    inner: nodes(&inner_cols),
                    columns: tip_cols
                        .iter()
                        .map(|&c| (c * mesh.layers, c * mesh.layers + mesh.layers - 1))
                        .collect(),
                    outward: frame.dir_to_world(Vector3::new(out[0], out[1], 0.0)),
                }
            })
            .collect()
    }
}

impl Probe {
    fn new(
        mesh: &Mesh,
        shape: &GelShape,
        outline: &Shape,
        fixture: &Fixture,
        frame: &Frame,
    ) -> Probe {
        // The tip is the end away from the clamp; a free gel's tip is its +x end.
        let tip_end = match fixture {
            Fixture::Clamp(c) => match c.end {
                End::MinusX => End::PlusX,
                End::PlusX => End::MinusX,
                End::MinusY => End::PlusY,
                End::PlusY => End::MinusY,
            },
            Fixture::Free => End::PlusX,
        };
        let (axis, sign) = end_axis(tip_end);
        let coord = |c: usize| sign * mesh.columns[c][axis];
        let cols = 0..mesh.columns.len();
        let far = cols.clone().map(coord).fold(f64::NEG_INFINITY, f64::max);
        let near = cols.clone().map(coord).fold(f64::INFINITY, f64::min);
        let spacing = mesh.spacing[axis];
        let nodes_where = |pred: &dyn Fn(f64) -> bool| -> Vec<usize> {
            cols.clone()
                .filter(|&c| pred(coord(c)))
                .flat_map(|c| (0..mesh.layers).map(move |k| c * mesh.layers + k))
                .collect()
        };
        let tip = nodes_where(&|s| s > far - 0.25 * spacing);
        let before_tip = nodes_where(&|s| (s - (far - spacing)).abs() < 0.25 * spacing);
        let other_end = nodes_where(&|s| s < near + 0.25 * spacing);
        let (lo, hi) = shape.bounds();
        let mid = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
        let centre_col = cols
            .min_by(|&a, &b| {
                let da = (mesh.columns[a][0] - mid[0]).hypot(mesh.columns[a][1] - mid[1]);
                let db = (mesh.columns[b][0] - mid[0]).hypot(mesh.columns[b][1] - mid[1]);
                da.total_cmp(&db)
            })
            .unwrap_or(0);
        let mut along = Vector3::zeros();
        along[axis] = sign;
        Probe {
            tip,
            before_tip,
            other_end,
            centre: centre_col * mesh.layers,
            along: frame.dir_to_world(along),
            normal: frame.dir_to_world(Vector3::z()),
            axes: [
                frame.dir_to_world(Vector3::x()),
                frame.dir_to_world(Vector3::y()),
            ],
            layers: mesh.layers,
            extremities: Extremity::of(mesh, outline, shape, frame),
        }
    }

    fn measure(
        &self,
        x: &[Vector3<f64>],
        world: &World,
        previous_angle: Option<f64>,
    ) -> Observables {
        let mean = |nodes: &[usize]| {
            nodes.iter().map(|&n| x[n]).sum::<Vector3<f64>>() / nodes.len().max(1) as f64
        };
        let tip = mean(&self.tip);
        let tangent = tip - mean(&self.before_tip);
        let mut angle = tangent.dot(&self.normal).atan2(tangent.dot(&self.along));
        // Unwrap: the tip may turn through more than half a turn.
        if let Some(prev) = previous_angle {
            let tau = std::f64::consts::TAU;
            angle += tau * ((prev - angle) / tau).round();
        }
        let floor_contacts = if world.floor {
            x.iter().filter(|p| p.z < 1e-3).count() as f64
        } else {
            0.0
        };
        // The mid-surface: the mean of each column's particles (the column's mid-thickness
        // point, wave faces included), fitted by a quadric in the gel's frame.
        let mid: Vec<Vector3<f64>> = x
            .chunks(self.layers)
            .map(|c| c.iter().sum::<Vector3<f64>>() / c.len() as f64)
            .collect();
        let (curvature, principal_curvatures) =
            quadric_curvatures(&mid, &self.axes[0], &self.axes[1], &self.normal);
        let columns = x.len() / self.layers.max(1);
        let cosines: f64 = x
            .chunks(self.layers)
            .map(|c| {
                let d = c[c.len() - 1] - c[0];
                d.dot(&self.normal) / d.norm().max(f64::MIN_POSITIVE)
            })
            .sum();
        let touch = world.obstacle_touch(x, TOUCH_DISTANCE);
        let ends = self.extremities(x, world.floor);
        Observables {
            tip,
            tip_angle: angle,
            center_height: x[self.centre].z,
            center_xy: [x[self.centre].x, x[self.centre].y],
            end_to_end: (tip - mean(&self.other_end)).norm(),
            floor_contacts,
            self_contacts: 0.0,
            curvature,
            principal_curvatures,
            orientation: cosines / columns.max(1) as f64,
            obstacle_contacts: touch.touching as f64,
            wrap_angle: touch.wrap_angle,
            tips_on_floor: ends.on_floor,
            tips_facing_down: ends.facing_down,
            ray_tip_angle: ends.tip_angle,
            turned_over: ends.turned_over,
        }
    }

    /// The extremities' state (docs/physics.md §6.3). A tip is on the floor when one of its
    /// particles touches it, faces down when its columns' bottom → top direction points below
    /// the horizontal on average. Turned over: for a strip (two ends), one end on the floor
    /// facing it and the other off it — the book's beam criterion, signed by the direction
    /// (+1 toward the gel's +x: its +x end facing the floor; −1 toward −x); for three or more
    /// (rays, tentacles), 1 with the centre column upside down and at least three tips on the
    /// floor — the book's starfish, "three or four rays on the floor".
    fn extremities(&self, x: &[Vector3<f64>], floor: bool) -> Ends {
        let touching = |e: &Extremity| floor && e.tip.iter().any(|&n| x[n].z < 1e-3);
        let facing = |e: &Extremity| {
            let c: f64 = e
                .columns
                .iter()
                .map(|&(b, t)| (x[t] - x[b]).normalize().z)
                .sum();
            c / e.columns.len().max(1) as f64
        };
        let mean = |nodes: &[usize]| {
            nodes.iter().map(|&n| x[n]).sum::<Vector3<f64>>() / nodes.len().max(1) as f64
        };
        let tip_angle = self
            .extremities
            .iter()
            .filter(|e| !e.inner.is_empty())
            .map(|e| {
                let t = mean(&e.tip) - mean(&e.inner);
                t.z.atan2(t.dot(&e.outward))
            })
            .fold(f64::NEG_INFINITY, f64::max);
        let on: Vec<bool> = self.extremities.iter().map(touching).collect();
        let down: Vec<bool> = self.extremities.iter().map(|e| facing(e) < 0.0).collect();
        // A strip's extremities are its +x end, then its −x end (`Extremity::of`).
        let turned = match self.extremities.len() {
            2 if down[0] && on[0] && !on[1] => 1.0,
            2 if down[1] && on[1] && !on[0] => -1.0,
            n if n >= 3 => {
                let centre = x[self.centre + self.layers - 1] - x[self.centre];
                let on_floor = on.iter().filter(|&&o| o).count();
                if centre.normalize().z < 0.0 && on_floor >= 3 {
                    1.0
                } else {
                    0.0
                }
            }
            _ => 0.0,
        };
        Ends {
            on_floor: on.iter().filter(|&&o| o).count() as f64,
            facing_down: down.iter().filter(|&&d| d).count() as f64,
            tip_angle: if tip_angle.is_finite() {
                tip_angle
            } else {
                0.0
            },
            turned_over: if floor { turned } else { 0.0 },
        }
    }
}

/// What [`Probe::extremities`] measures.
struct Ends {
    on_floor: f64,
    facing_down: f64,
    tip_angle: f64,
    turned_over: f64,
}

fn end_axis(end: End) -> (usize, f64) {
    match end {
        End::MinusX => (0, -1.0),
        End::PlusX => (0, 1.0),
        End::MinusY => (1, -1.0),
        End::PlusY => (1, 1.0),
    }
}

/// Particles inside the clamp: every layer of the columns within `length` of the clamped end.
fn pinned_nodes(mesh: &Mesh, shape: &GelShape, fixture: &Fixture) -> Vec<bool> {
    let mut pinned = vec![false; mesh.nodes.len()];
    if let Fixture::Clamp(c) = fixture {
        let (axis, sign) = end_axis(c.end);
        let (lo, hi) = shape.bounds();
        let edge = if sign > 0.0 { hi[axis] } else { lo[axis] };
        for (col, p) in mesh.columns.iter().enumerate() {
            if (edge - p[axis]).abs() <= c.length + 1e-9 {
                for k in 0..mesh.layers {
                    pinned[col * mesh.layers + k] = true;
                }
            }
        }
    }
    pinned
}

/// Viscous drag of the solution, spread over the surface particles by area. The body's total
/// is that of a disc of the same top area moving broadside in Stokes flow (16 μ a) — a rough,
/// stated model: the book's scenes are quasi-static, where drag only damps.
fn drag_coefficients(mesh: &Mesh, body: &Body, viscosity: f64) -> Vec<f64> {
    let pts: Vec<Point3<f64>> = body.x.iter().map(|v| Point3::from(*v)).collect();
    let mut area = vec![0.0; mesh.nodes.len()];
    let mut top = 0.0;
    let mut total = 0.0;
    for f in &mesh.faces {
        let (_, a) = Mesh::face_normal(&pts, f);
        for &n in &f.nodes {
            area[n] += a / 4.0;
        }
        total += a;
        if f.tag == mesh::FaceTag::Top {
            top += a;
        }
    }
    let radius = (top / std::f64::consts::PI).sqrt();
    let c_body = 16.0 * viscosity * radius;
    area.iter()
        .map(|a| if total > 0.0 { c_body * a / total } else { 0.0 })
        .collect()
}

/// Default time step of the lattice model, s: the scenes are quasi-static and implicit Euler is
/// stable at any step; 0.1 s resolves the adsorption's time scale (α changes by ~1e-3 per
/// step at the book's currents). Stable range: docs/VALIDATION.md.
pub const DEFAULT_DT: f64 = 0.1;

/// The lattice as `sim`'s time loop runs it: the scene, the adsorption law it applies, the
/// field at its faces, and what the run has seen (solver effort, surface strain).
pub struct Lattice {
    pub scene: Scene,
    law: AdsorptionLaw,
    integrator: crate::design::Integrator,
    faces: FaceCurrents,
    /// The observables after the last step (the tip angle is unwrapped from the previous one).
    obs: Observables,
    strain: SurfaceStrain,
    effort: Effort,
}

/// Solver effort over a run, for `final` (deterministic like the rest of it).
#[derive(Debug, Clone, Copy, Default)]
struct Effort {
    taken: u64,
    unconverged: u64,
    /// The first unconverged step's time and the largest correction left.
    first_unconverged: Option<f64>,
    lag: f64,
    iterations: u64,
    factorizations: u64,
    krylov_iterations: u64,
    contact_rounds: u64,
    halvings: u64,
}

impl Lattice {
    /// The design's body at rest in its world.
    pub fn new(loaded: &LoadedDesign) -> Result<Lattice, BodyError> {
        let material = loaded.material;
        let scene = Scene::new(loaded)?;
        let obs = scene.observables(None);
        Ok(Lattice {
            faces: FaceCurrents::new(scene.mesh.faces.len(), FIELD_REFRESH_DISTANCE),
            scene,
            law: AdsorptionLaw::new(material.adsorption, material.dissociation)
                .saturating(material.saturation)
                .absorbing(material.absorption_capacity)
                .one_sided(material.desorption_ratio),
            integrator: loaded.design.simulate.integrator,
            obs,
            strain: SurfaceStrain::default(),
            effort: Effort::default(),
        })
    }
}

impl Model for Lattice {
    fn name(&self) -> &'static str {
        "lattice"
    }

    fn step(&mut self, t: f64, h: f64, excitation: &Excitation<'_>) -> Result<(), BodyError> {
        let scene = &mut self.scene;
        match excitation {
            Excitation::Uniform(c) => {
                self.faces.invalidate();
                self.faces
                    .refresh(&scene.mesh, &scene.body.x, &HeldCurrent(*c));
            }
            Excitation::Field { solver, changed } => {
                if *changed {
                    self.faces.invalidate();
                }
                self.faces
                    .refresh(&scene.mesh, &scene.body.x, &SolvedField(*solver));
            }
        }
        scene.surface.update(
            &scene.mesh,
            &scene.body.x,
            &self.faces,
            &self.law.step(self.integrator, h),
        );
        scene.surface.apply(&mut scene.body.springs);
        self.strain.observe(&scene.surface, t);
        let stats = scene
            .body
            .step(h, &scene.world)
            .map_err(|e| BodyError::Numerical(self.strain.explain(&e)))?;
        let e = &mut self.effort;
        e.taken += 1;
        if !stats.converged {
            e.unconverged += 1;
            e.first_unconverged.get_or_insert(t);
            e.lag = e.lag.max(stats.last_correction);
        }
        e.iterations += stats.newton_iterations as u64;
        e.factorizations += stats.factorizations as u64;
        e.krylov_iterations += stats.krylov_iterations as u64;
        e.contact_rounds += stats.contact_rounds as u64;
        e.halvings += stats.halvings as u64;
        self.obs = scene.observables(Some(self.obs.tip_angle));
        Ok(())
    }

    fn observables(&self, _drive: &Drive) -> Vec<(&'static str, f64)> {
        self.obs.named().to_vec()
    }

    fn snapshot(&self, time: f64) -> Snapshot {
        let scene = &self.scene;
        let mut values = std::collections::BTreeMap::new();
        let alpha = scene.surface.node_alpha(&scene.mesh);
        // The active surface strain p_l·α the law is read at (docs/physics.md §2.2).
        let strain = alpha.iter().map(|a| a * scene.surface.p_l).collect();
        values.insert("alpha".to_string(), alpha);
        values.insert("surface_strain".to_string(), strain);
        Snapshot {
            time,
            points: scene.body.x.iter().map(|p| [p.x, p.y, p.z]).collect(),
            values,
        }
    }

    fn surface(&self) -> Option<&[mesh::SurfaceFace]> {
        Some(&self.scene.mesh.faces)
    }

    fn closing_snapshot(&self) -> bool {
        false
    }

    fn finish(&mut self) -> Closing {
        let e = self.effort;
        let mut warnings = Vec::new();
        if let Some(first) = e.first_unconverged {
            warnings.push(newton_warning(
                e.unconverged,
                e.taken,
                first,
                e.lag,
                &self.scene.body,
            ));
        }
        if let Some(w) = self.strain.warning() {
            warnings.push(w);
        }
        Closing {
            warnings,
            totals: vec![
                // The layers `simulate.layers` or the resolution chose (`mesh::layers_for`).
                ("layers", (self.scene.mesh.layers as u64).into()),
                ("newton_iterations", e.iterations.into()),
                ("factorizations", e.factorizations.into()),
                // Hessian products of the conjugate gradients with a kept factor.
                ("krylov_iterations", e.krylov_iterations.into()),
                ("field_evaluations", self.faces.evaluations.into()),
                ("contact_resolves", e.contact_rounds.into()),
                ("step_halvings", e.halvings.into()),
                // The largest surface strain p_l·|α| of the run, warned about above
                // SMALL_ALPHA_STRAIN: a program that holds a shape by switching (curl-m2/m3)
                // is judged by it.
                ("surface_strain_peak", self.strain.peak.into()),
            ],
        }
    }
}

/// The warning for steps where Newton stopped at its iteration limit even in the step's
/// shortest parts (`elastic::Body::step` halves it `MAX_HALVINGS` times). It states the lag and
/// what the failures are, and advises no smaller simulate.dt: the step was already split
/// 2^`MAX_HALVINGS` times there, and with 40 iterations the shipped scenes' failures recurred
/// at every dt (beam-turnover: 15, 10, 4 steps at dt = 0.1, 0.05, 0.025 s; docs/VALIDATION.md
/// "Stable ranges").
fn newton_warning(unconverged: u64, taken: u64, first: f64, lag: f64, body: &Body) -> String {
    format!(
        "Newton stopped at its iteration limit ({}) in {unconverged} of {taken} steps even with \
         the step split into {} parts, first at t = {first:.2} s, with its last correction up \
         to {lag:.1e} mm (tolerance {:.0e} mm): the shapes at those steps lag the equilibrium \
         by about that much. Such steps are events Newton converges slowly on (buckling, \
         snap-through, a particle resting on a contact with almost no load)",
        body.max_iterations,
        1 << elastic::MAX_HALVINGS,
        body.tolerance
    )
}

/// Largest surface strain p_l·|α| the scenes are read at: the adsorption law is the book's for
/// small α (docs/physics.md §2.2), and a face whose rest lengths change by more than ~30 % bends a 1 mm
/// cell to a radius near its own thickness, where the lattice's cells turn inside out (free-c-*
/// at 5 mm below the array: inverted at strains 0.5–1.0, whatever simulate.dt).
pub const SMALL_ALPHA_STRAIN: f64 = 0.3;

/// The largest surface strain a run reached, and when it first left the small-α range.
#[derive(Debug, Clone, Copy, Default)]
struct SurfaceStrain {
    peak: f64,
    exceeded_at: Option<f64>,
}

impl SurfaceStrain {
    fn observe(&mut self, surface: &Surface, t: f64) {
        let largest = surface.alpha.iter().fold(0.0f64, |m, a| m.max(a.abs())) * surface.p_l;
        self.peak = self.peak.max(largest);
        if self.exceeded_at.is_none() && largest > SMALL_ALPHA_STRAIN {
            self.exceeded_at = Some(t);
        }
    }

    fn beyond(&self) -> String {
        format!(
            "the surface strain p_l·|α| reached {:.2} (above {SMALL_ALPHA_STRAIN} from t = {:.1} s): \
             adsorption beyond the small-α range of the law (docs/physics.md §2.2); lower the voltages or \
             current, move the electrodes further from the gel, or shorten the program",
            self.peak,
            self.exceeded_at.unwrap_or(f64::NAN)
        )
    }

    /// The step error's message, with the cause when it is the adsorption, not the step: an
    /// inversion under out-of-range strain happens at the same time whatever simulate.dt.
    fn explain(&self, e: &elastic::StepError) -> String {
        match e {
            elastic::StepError::Inverted { cell, volume, .. } if self.exceeded_at.is_some() => {
                format!(
                    "cell {cell} turned inside out (volume {volume:.3e} mm³) because {}; a \
                     smaller simulate.dt does not help",
                    self.beyond()
                )
            }
            _ => e.to_string(),
        }
    }

    fn warning(&self) -> Option<String> {
        self.exceeded_at.map(|_| {
            format!(
                "{}; the shapes after that time go beyond the book's model",
                self.beyond()
            )
        })
    }
}

/// How far a face centre may move before the field is evaluated there again, mm (see
/// `active::FaceCurrents`).
pub const FIELD_REFRESH_DISTANCE: f64 = 0.1;

#[cfg(test)]
mod tests {
    use super::*;

    /// Points of the surface w = f(u, v) on a grid of half-width `half`, in the world frame
    /// (u = x, v = y, w = z).
    fn grid(half: f64, f: impl Fn(f64, f64) -> f64) -> Vec<Vector3<f64>> {
        let n = 9;
        let mut out = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let u = -half + 2.0 * half * i as f64 / (n - 1) as f64;
                let v = -half + 2.0 * half * j as f64 / (n - 1) as f64;
                out.push(Vector3::new(u, v, f(u, v)));
            }
        }
        out
    }

    /// The shipped free-a-minus strip's scene.
    fn free_a_minus() -> Scene {
        let loaded = crate::design::load_bytes(
            "free-a-minus",
            include_str!("../../../designs/free-a-minus.toml").as_bytes(),
            &[],
        )
        .unwrap();
        Scene::new(&loaded).unwrap()
    }

    /// `orientation` by construction: 1 for the strip as placed, −1 turned upside down about its
    /// length (a rigid half turn), 0 for a strip stood on its side (a quarter turn).
    #[test]
    fn orientation_follows_rigid_turns() {
        let mut scene = free_a_minus();
        assert!((scene.observables(None).orientation - 1.0).abs() < 1e-12);
        let x0 = scene.body.x.clone();
        for (angle, expected) in [
            (std::f64::consts::PI, -1.0),
            (std::f64::consts::FRAC_PI_2, 0.0),
        ] {
            let turn = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), angle);
            scene.body.x = x0.iter().map(|p| turn * p).collect();
            let o = scene.observables(None).orientation;
            assert!((o - expected).abs() < 1e-9, "turned by {angle}: {o}");
        }
    }

    /// The names a step's `until` may watch (the design format's list) are exactly the
    /// lattice's observables, in its order; the kinematic model has the first six.
    #[test]
    fn until_observables_are_the_lattices() {
        let scene = free_a_minus();
        let names: Vec<&str> = scene.observables(None).named().map(|(n, _)| n).to_vec();
        assert_eq!(names, crate::design::validate::UNTIL_OBSERVABLES);
        assert_eq!(
            crate::body::kinematic::OBSERVABLES,
            &crate::design::validate::UNTIL_OBSERVABLES[..6]
        );
    }

    #[test]
    fn quadric_curvatures_of_analytic_surfaces() {
        let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
        // A cylinder arch of radius 20 mm along x (a dome's section), exact circle, over ±4 mm:
        // the quadric's second derivative is 1/R to the circle's quartic term, (4/20)² / 2 ≈ 2 %.
        let r = 20.0;
        let arch = grid(4.0, |u, _| (r * r - u * u).sqrt() - r);
        let ([arch_kx, ky], [k1, k2]) = quadric_curvatures(&arch, &x, &y, &z);
        assert!((arch_kx * r - 1.0).abs() < 0.03, "κx {arch_kx}");
        assert!(ky.abs() < 1e-9 && (k1 - arch_kx).abs() < 1e-9 && k2.abs() < 1e-9);
        // The same paraboloid saddle turned by 30° about z: principal values are invariant, the
        // component along x is κ1 cos² + κ2 sin².
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let saddle = grid(3.0, |u, v| {
            let (a, b) = (c * u + s * v, -s * u + c * v);
            -0.5 * (0.2 * a * a - 0.1 * b * b)
        });
        let ([kx, _], [k1, k2]) = quadric_curvatures(&saddle, &x, &y, &z);
        assert!(
            (k1 - 0.2).abs() < 1e-9 && (k2 + 0.1).abs() < 1e-9,
            "{k1} {k2}"
        );
        assert!((kx - (0.2 * c * c - 0.1 * s * s)).abs() < 1e-9);
        // Upside down (w = −z) the sign flips; collinear points give zeros, not NaN.
        let ([kx_down, _], _) = quadric_curvatures(&arch, &x, &y, &(-z));
        assert!((kx_down + arch_kx).abs() < 1e-12, "{kx_down} vs {arch_kx}");
        let line: Vec<Vector3<f64>> = (0..10).map(|i| Vector3::new(i as f64, 0.0, 0.0)).collect();
        assert_eq!(quadric_curvatures(&line, &x, &y, &z), ([0.0; 2], [0.0; 2]));
    }
}
