//! The design file, as data: what a researcher writes to describe a gel robot and its scene.
//!
//! Every field is documented with its unit in `docs/design-format.md`; keep the two in step.
//! Units: mm, s, V, mA/mm², Pa (Young's modulus), mg/mm³ (densities), S/m (conductivity),
//! degrees for angles in the file. Structs here are plain data; checks live in `validate`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::material::MaterialSpec;
use super::tagged::tagged_enum;

pub type Vec2 = [f64; 2];
pub type Vec3 = [f64; 3];

/// A whole design: one gel body, its electrodes, a voltage program and how to simulate it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Design {
    /// Short identifier, used for output folder names.
    pub name: String,
    /// One line saying what the design is and where it comes from.
    #[serde(default)]
    pub about: String,
    #[serde(default)]
    pub material: MaterialSpec,
    #[serde(default)]
    pub solution: Solution,
    pub gel: Gel,
    pub electrodes: Electrodes,
    pub program: Program,
    #[serde(default)]
    pub field: FieldOptions,
    #[serde(default)]
    pub environment: Environment,
    #[serde(default)]
    pub simulate: Simulate,
    #[serde(default)]
    pub outputs: Outputs,
    #[serde(default)]
    pub mold: MoldOptions,
}

/// The surfactant solution the gel sits in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Solution {
    /// Electrical conductivity, S/m. 0.6 S/m is typical of 0.03 M Na2SO4 (docs/physics.md §2.1; to be calibrated).
    pub conductivity: f64,
    /// Density, mg/mm³ (= g/cm³).
    pub density: f64,
    /// Dynamic viscosity, Pa·s (water at 298 K).
    pub viscosity: f64,
}

impl Default for Solution {
    fn default() -> Self {
        Solution {
            conductivity: 0.6,
            density: 1.0,
            viscosity: 8.9e-4,
        }
    }
}

/// The gel body in its own frame: x along its length, y across, z through the thickness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gel {
    /// The body's outline in the gel frame, as it is in the solution (swollen), mm.
    pub outline: Shape,
    /// Shapes joined to the outline (tentacles on a base, wings on a body).
    #[serde(default)]
    pub add: Vec<Shape>,
    /// Shapes removed from the body.
    #[serde(default)]
    pub cuts: Vec<Shape>,
    /// Allow cuts that split the body into separate pieces.
    #[serde(default)]
    pub allow_pieces: bool,
    /// Thickness along the body, mm.
    pub thickness: Thickness,
    #[serde(default)]
    pub fixture: Fixture,
    pub placement: Placement,
}

/// A planar shape in the gel frame. `center` and `angle` (degrees, counter-clockwise) place it.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Shape {
    Rectangle(Rectangle),
    Square(Square),
    Circle(Circle),
    Cross(Cross),
    Star(Star),
    RegularPolygon(RegularPolygon),
    Polygon(PolygonShape),
}
tagged_enum!(Shape, "kind", {
    "rectangle" => Rectangle(Rectangle),
    "beam" => Rectangle(Rectangle),
    "square" => Square(Square),
    "circle" => Circle(Circle),
    "cross" => Cross(Cross),
    "star" => Star(Star),
    "regular-polygon" => RegularPolygon(RegularPolygon),
    "polygon" => Polygon(PolygonShape),
});

/// A rectangle `length` (along x) by `width` (along y), centred on `center`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rectangle {
    pub length: f64,
    pub width: f64,
    #[serde(default)]
    pub center: Vec2,
    #[serde(default)]
    pub angle: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Square {
    pub side: f64,
    #[serde(default)]
    pub center: Vec2,
    #[serde(default)]
    pub angle: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Circle {
    pub radius: f64,
    #[serde(default)]
    pub center: Vec2,
    /// Number of polygon segments approximating the circle.
    #[serde(default = "default_segments")]
    pub segments: u32,
}

fn default_segments() -> u32 {
    64
}

/// A plus sign: a central square `tentacle_width` wide with four tentacles `tentacle_length` long.
/// Overall span = 2 · tentacle_length + tentacle_width.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cross {
    pub tentacle_length: f64,
    pub tentacle_width: f64,
    #[serde(default)]
    pub center: Vec2,
    #[serde(default)]
    pub angle: f64,
}

/// A starfish: `rays` rays from a central body. Each ray is `root_width` wide out to
/// `inner_radius` and tapers to `tip_width` at `outer_radius`; the first ray points along
/// `angle` (degrees from +x).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Star {
    pub rays: u32,
    pub outer_radius: f64,
    pub inner_radius: f64,
    pub root_width: f64,
    #[serde(default)]
    pub tip_width: f64,
    #[serde(default)]
    pub center: Vec2,
    #[serde(default)]
    pub angle: f64,
}

/// A regular polygon with `sides` sides and circumradius `radius`; the first vertex at `angle`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegularPolygon {
    pub sides: u32,
    pub radius: f64,
    #[serde(default)]
    pub center: Vec2,
    #[serde(default)]
    pub angle: f64,
}

/// An arbitrary simple polygon, vertices in order (either orientation), mm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolygonShape {
    pub points: Vec<Vec2>,
}

/// An axis of the gel frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Axis {
    X,
    Y,
    /// Distance from the gel-frame origin (for rays and tentacles).
    Radial,
}

/// Thickness over the body, mm.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Thickness {
    Uniform(UniformThickness),
    Taper(TaperThickness),
    Table(TableThickness),
    Wave(WaveThickness),
}
tagged_enum!(Thickness, "kind", {
    "uniform" => Uniform(UniformThickness),
    "taper" => Taper(TaperThickness),
    "table" => Table(TableThickness),
    "wave" => Wave(WaveThickness),
});

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UniformThickness {
    pub value: f64,
}

/// Linear from `from` at the body's lowest coordinate along `axis` (or its centre, radially)
/// to `to` at the highest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaperThickness {
    pub axis: Axis,
    pub from: f64,
    pub to: f64,
}

/// Piecewise linear through `points = [[coordinate, thickness], ...]` along `axis`,
/// held constant beyond the first and last point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableThickness {
    pub axis: Axis,
    pub points: Vec<Vec2>,
}

/// A plate of mean thickness `mean` with wave-shaped top and/or bottom faces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaveThickness {
    pub mean: f64,
    #[serde(default)]
    pub top: Option<WaveFace>,
    #[serde(default)]
    pub bottom: Option<WaveFace>,
}

/// Ditches and ridges on one face (docs/physics.md §5.1). The cross-section varies along `axis`, so the
/// ditches run perpendicular to it. Ridges stand at both ends; `ditches` ditches lie between.
/// Depth and height are measured from the face's mean plane; arcs of the given radii are
/// joined by their common tangent lines, as the book's milled molds were.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaveFace {
    pub axis: Axis,
    pub ditches: u32,
    pub ditch_depth: f64,
    pub ridge_height: f64,
    pub ditch_radius: f64,
    pub ridge_radius: f64,
}

/// How the gel is held.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Fixture {
    #[default]
    Free,
    Clamp(Clamp),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Empty {}

impl<'de> Deserialize<'de> for Fixture {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        match toml::Value::deserialize(d)? {
            toml::Value::String(s) if s == "free" => Ok(Fixture::Free),
            toml::Value::String(s) => Err(D::Error::custom(format!(
                "unknown variant `{s}`, expected \"free\" or a table such as {{ kind = \"clamp\", end = \"-x\", length = 5.0 }}"
            ))),
            other => match FixtureTagged::deserialize(other) {
                Ok(FixtureTagged::Free(_)) => Ok(Fixture::Free),
                Ok(FixtureTagged::Clamp(c)) => Ok(Fixture::Clamp(c)),
                Err(e) => Err(D::Error::custom(e.message())),
            },
        }
    }
}

/// Tagged form of [`Fixture`] as written in a table.
#[derive(Debug, Clone)]
enum FixtureTagged {
    Free(Empty),
    Clamp(Clamp),
}
tagged_enum!(FixtureTagged, "kind", {
    "free" => Free(Empty),
    "clamp" => Clamp(Clamp),
});

/// The body is clamped over `length` mm from one end (`end` = "-x", "+x", "-y" or "+y").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Clamp {
    #[serde(default = "default_clamp_end")]
    pub end: End,
    pub length: f64,
}

fn default_clamp_end() -> End {
    End::MinusX
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum End {
    #[serde(rename = "-x")]
    MinusX,
    #[serde(rename = "+x")]
    PlusX,
    #[serde(rename = "-y")]
    MinusY,
    #[serde(rename = "+y")]
    PlusY,
}

/// Where the gel is in the world (mm, z up, tank floor at z = 0).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "on", rename_all = "kebab-case")]
pub enum Placement {
    /// Lying flat on the tank floor, bottom face down.
    Floor(FloorPlacement),
    /// Held in the solution (typically by its clamp).
    Held(HeldPlacement),
}
tagged_enum!(Placement, "on", {
    "floor" => Floor(FloorPlacement),
    "held" => Held(HeldPlacement),
});

/// `center` is where the gel-frame origin lies on the floor; `angle` rotates the gel about z.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloorPlacement {
    #[serde(default)]
    pub center: Vec2,
    #[serde(default)]
    pub angle: f64,
}

/// `origin` is the world position of the gel-frame origin; `x_axis` is where the gel's length
/// axis points and `normal` where its top face (+z) points. Both accept "+x", "-y", … or a vector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeldPlacement {
    #[serde(default)]
    pub origin: Vec3,
    #[serde(default = "default_x_axis")]
    pub x_axis: Direction,
    #[serde(default = "default_normal")]
    pub normal: Direction,
}

fn default_x_axis() -> Direction {
    Direction([1.0, 0.0, 0.0])
}
fn default_normal() -> Direction {
    Direction([0.0, 0.0, 1.0])
}

/// A direction in the world: a signed axis name ("+x", "-z") or a vector (normalised on use).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Direction(pub Vec3);

impl<'de> Deserialize<'de> for Direction {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let v = toml::Value::deserialize(d)?;
        let bad = || {
            D::Error::custom(
                "invalid direction, expected one of \"+x\", \"-x\", \"+y\", \"-y\", \"+z\", \"-z\" or a vector [x, y, z]",
            )
        };
        match v {
            toml::Value::String(s) => {
                let axis = match s.trim_start_matches(['+', '-']) {
                    "x" => [1.0, 0.0, 0.0],
                    "y" => [0.0, 1.0, 0.0],
                    "z" => [0.0, 0.0, 1.0],
                    _ => return Err(bad()),
                };
                let sign = if s.starts_with('-') { -1.0 } else { 1.0 };
                Ok(Direction(axis.map(|c| c * sign)))
            }
            toml::Value::Array(_) => Vec3::deserialize(v).map(Direction).map_err(|_| bad()),
            _ => Err(bad()),
        }
    }
}

/// A world axis, for plate normals and uniform fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WorldAxis {
    X,
    Y,
    Z,
}

impl WorldAxis {
    pub fn unit(self) -> Vec3 {
        match self {
            WorldAxis::X => [1.0, 0.0, 0.0],
            WorldAxis::Y => [0.0, 1.0, 0.0],
            WorldAxis::Z => [0.0, 0.0, 1.0],
        }
    }
}

/// The electrode layout, in world coordinates (mm). Electrodes are numbered from 1, as in the book.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Electrodes {
    Uniform(UniformElectrodes),
    Parallel(ParallelElectrodes),
    Array(ArrayElectrodes),
    Matrix(MatrixElectrodes),
    Custom(CustomElectrodes),
}
tagged_enum!(Electrodes, "kind", {
    "uniform" => Uniform(UniformElectrodes),
    "parallel" => Parallel(ParallelElectrodes),
    "array" => Array(ArrayElectrodes),
    "matrix" => Matrix(MatrixElectrodes),
    "custom" => Custom(CustomElectrodes),
});

/// An ideal uniform field between two infinite plates normal to `axis`, `gap` mm apart.
/// A step sets either `current_density` (galvanostat) or `voltage` (needs `gap`); positive means
/// the plate on the +axis side is the anode, so the current flows toward −axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UniformElectrodes {
    #[serde(default = "default_field_axis")]
    pub axis: WorldAxis,
    #[serde(default)]
    pub gap: Option<f64>,
}

fn default_field_axis() -> WorldAxis {
    WorldAxis::Y
}

/// Two finite plates facing each other across `gap`, normal to `axis`, centred on `center`.
/// Electrode 1 is the plate on the +axis side, electrode 2 the one on the −axis side.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParallelElectrodes {
    #[serde(default = "default_field_axis")]
    pub axis: WorldAxis,
    pub gap: f64,
    /// Plate size, mm: the two in-plane extents in the order of the remaining world axes (x, y, z).
    #[serde(default = "default_plate_size")]
    pub size: Vec2,
    #[serde(default)]
    pub center: Vec3,
    #[serde(default = "default_plate_thickness")]
    pub thickness: f64,
}

fn default_plate_size() -> Vec2 {
    [25.0, 40.0]
}
fn default_plate_thickness() -> f64 {
    0.2
}

/// `count` strips side by side along x in the horizontal plane z = `height`, each `strip` =
/// [width along x, length along y], `gap` apart; numbered 1..count from −x to +x.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArrayElectrodes {
    pub count: u32,
    pub strip: Vec2,
    pub gap: f64,
    pub height: f64,
    #[serde(default)]
    pub center: Vec2,
    #[serde(default = "default_plate_thickness")]
    pub thickness: f64,
}

/// `rows` × `cols` squares of side `size`, `gap` apart, in the plane z = `height`.
/// E_ij: row i counted from north (+y) to south, column j from west (−x) to east.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MatrixElectrodes {
    pub rows: u32,
    pub cols: u32,
    pub size: f64,
    pub gap: f64,
    pub height: f64,
    #[serde(default)]
    pub center: Vec2,
    #[serde(default = "default_plate_thickness")]
    pub thickness: f64,
}

/// Plates and upright cylinders anywhere, numbered 1.. in the order given: plates first,
/// then cylinders.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CustomElectrodes {
    #[serde(default)]
    pub plate: Vec<Plate>,
    #[serde(default)]
    pub cylinder: Vec<CylinderElectrode>,
    #[serde(default = "default_plate_thickness")]
    pub thickness: f64,
}

/// A plate centred on `center` with normal along `normal` and in-plane extents `size`
/// (in the order of the remaining world axes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plate {
    pub center: Vec3,
    pub size: Vec2,
    #[serde(default = "default_plate_normal")]
    pub normal: WorldAxis,
}

/// An upright (z-axis) cylinder electrode standing on `base` (centre of its bottom face).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderElectrode {
    pub base: Vec3,
    pub radius: f64,
    pub height: f64,
}

fn default_plate_normal() -> WorldAxis {
    WorldAxis::Z
}

/// A sequence of steps, run `repeat` times.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Program {
    #[serde(default)]
    pub step: Vec<Step>,
    #[serde(default = "one")]
    pub repeat: u32,
    /// A polarity string instead of steps (uniform fields; docs/physics.md §6.2): `0` puts the
    /// anode on the +axis plate (the upper one of the book's letters), `1` on the −axis plate,
    /// each for `interval` s at `current_density` or `voltage` (its magnitude).
    #[serde(default)]
    pub symbols: Option<String>,
    /// Seconds per symbol.
    #[serde(default)]
    pub interval: Option<f64>,
    /// The symbols' current density, mA/mm² (its magnitude; the symbol gives the sign).
    #[serde(default)]
    pub current_density: Option<f64>,
    /// The symbols' voltage of the +axis plate against the −axis plate, V (its magnitude).
    #[serde(default)]
    pub voltage: Option<f64>,
}

impl Program {
    /// The steps of `symbols` (one per symbol, `interval` s each; `0` positive, `1` negative),
    /// replacing `step`. Call on a program whose symbols passed `validate::check_symbols`.
    pub fn expand_symbols(&mut self) {
        let (Some(symbols), Some(interval)) = (&self.symbols, self.interval) else {
            return;
        };
        self.step = symbols
            .chars()
            .enumerate()
            .map(|(k, c)| {
                let sign = if c == '1' { -1.0 } else { 1.0 };
                Step {
                    duration: interval,
                    voltages: BTreeMap::new(),
                    default: Level::default(),
                    current_density: self.current_density.map(|i| sign * i.abs()),
                    voltage: self.voltage.map(|v| sign * v.abs()),
                    until: None,
                    waveform: None,
                    label: Some(format!("symbol {} = {c}", k + 1)),
                    operator: None,
                    controller: None,
                }
            })
            .collect();
    }
}

fn one() -> u32 {
    1
}

/// One held voltage pattern.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Step {
    /// How long the pattern is held, s (the most, when `until` may end it earlier).
    pub duration: f64,
    /// Electrode voltages, V, keyed by electrode number ("7") or matrix position ("E23", "E2,3").
    #[serde(default)]
    pub voltages: BTreeMap<String, f64>,
    /// Voltage of every electrode not listed: a number (V) or "float" (insulated, no net current).
    #[serde(default)]
    pub default: Level,
    /// Uniform fields only: the current density, mA/mm² (positive: +axis plate is the anode).
    #[serde(default)]
    pub current_density: Option<f64>,
    /// Uniform fields only: the voltage of the +axis plate against the −axis plate, V.
    #[serde(default)]
    pub voltage: Option<f64>,
    /// Ends the step early when an observable crosses a threshold.
    #[serde(default)]
    pub until: Option<Until>,
    /// Modulates the step's voltages in time; constant when absent.
    #[serde(default)]
    pub waveform: Option<Waveform>,
    /// A name for the step, shown in reports.
    #[serde(default)]
    pub label: Option<String>,
    /// One of the book's operators instead of `voltages` and `default` (array or matrix
    /// electrodes; docs/physics.md §6.3).
    #[serde(default)]
    pub operator: Option<Operator>,
    /// A controller that chooses the step's polarity from observations: the step's pattern
    /// (its voltages, operator, voltage or current density) or its reverse, switched by the
    /// controller, until its goal is reached or `duration` is over (docs/physics.md §6.1).
    #[serde(default)]
    pub controller: Option<Controller>,
}

/// The book's tip position control (docs/physics.md §6.1): of the first `crossings` crossings
/// of the goal height along the path either polarity drives, the one from which the goal is
/// reached in the least total time J, then polarity reversals chosen on the observed tip
/// position. Both phases are predicted on copies of the running model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Controller {
    pub kind: ControllerKind,
    /// The goal tip position [tip_x, tip_y], mm (world coordinates).
    pub goal: [f64; 2],
    /// The step ends once the tip is this close to the goal, mm.
    pub tolerance: f64,
    /// How many crossings of the goal height each polarity's path offers, at most (the book's 3).
    #[serde(default = "three")]
    pub crossings: u32,
    /// How far ahead each reversal looks, s: the polarity chosen is the one whose path comes
    /// closest to the goal within it.
    #[serde(default = "ten")]
    pub lookahead: f64,
}

fn three() -> u32 {
    3
}

fn ten() -> f64 {
    10.0
}

/// The controllers a step can name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// Tip position control of a fixed-ended strip (docs/physics.md §6.1).
    TipPosition,
}

/// A named voltage pattern of ±`magnitude` (docs/physics.md §6.3). The direction names where the
/// current points, which is where the cathodes are: `left` puts −E on the electrodes from `at`
/// leftward and +E on the rest; `north` −E on the rows from `at`'s northward. `up` is a central
/// region of cathodes (`width` electrodes of an array centred on `at`; on a matrix a `width` ×
/// `width` square, or with `along` a band one electrode wide through `at`), `down` the same
/// region anodic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Operator {
    pub kind: OperatorKind,
    /// The electrode the operator is placed at (`8`, `"E32"`), or `"gel"`: the electrode
    /// nearest above the gel's centre when the step starts.
    pub at: ElectrodeRef,
    /// `up`/`down` only: electrodes across the central region (array: default 3, the book's;
    /// matrix square: default 1).
    #[serde(default)]
    pub width: Option<u32>,
    /// Matrix `up`/`down` only: a band one electrode wide through `at` instead of a square.
    #[serde(default)]
    pub along: Option<Along>,
    /// Moves the operator from `at` by [east, north] electrodes (an array has east only): the
    /// book's "the same operator shifted one electrode toward the turning direction",
    /// e.g. `at = "gel", offset = [1, 0]`.
    #[serde(default)]
    pub offset: [i32; 2],
    /// E, V: the cathodes are at −E, the anodes at +E.
    pub magnitude: f64,
}

/// The operators of docs/physics.md §6.3: `left`, `right`, `up`, `down` on an array; `north` …
/// `southwest`, `up`, `down` on a matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OperatorKind {
    Left,
    Right,
    Up,
    Down,
    North,
    South,
    East,
    West,
    Northeast,
    Northwest,
    Southeast,
    Southwest,
}

impl OperatorKind {
    pub fn name(self) -> &'static str {
        match self {
            OperatorKind::Left => "left",
            OperatorKind::Right => "right",
            OperatorKind::Up => "up",
            OperatorKind::Down => "down",
            OperatorKind::North => "north",
            OperatorKind::South => "south",
            OperatorKind::East => "east",
            OperatorKind::West => "west",
            OperatorKind::Northeast => "northeast",
            OperatorKind::Northwest => "northwest",
            OperatorKind::Southeast => "southeast",
            OperatorKind::Southwest => "southwest",
        }
    }
}

/// Where an operator is placed: an electrode (number or matrix position) or `"gel"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ElectrodeRef {
    Number(u32),
    Key(String),
}

impl ElectrodeRef {
    /// Whether the operator follows the gel.
    pub fn is_gel(&self) -> bool {
        matches!(self, ElectrodeRef::Key(k) if k == "gel")
    }
}

/// The direction of a matrix `up`/`down` band through its electrode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Along {
    EastWest,
    NorthSouth,
    NorthwestSoutheast,
    NortheastSouthwest,
}

/// The potential of an electrode not listed in a step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Level {
    Volts(f64),
    Float,
}

impl Default for Level {
    fn default() -> Self {
        Level::Volts(0.0)
    }
}

impl<'de> Deserialize<'de> for Level {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        match toml::Value::deserialize(d)? {
            toml::Value::Float(v) => Ok(Level::Volts(v)),
            toml::Value::Integer(v) => Ok(Level::Volts(v as f64)),
            toml::Value::String(s) if s == "float" => Ok(Level::Float),
            other => Err(D::Error::custom(format!(
                "invalid value {other}, expected a voltage in V or \"float\""
            ))),
        }
    }
}

/// `observable` (e.g. "tip_y") crossing `above` or `below` ends the step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Until {
    pub observable: String,
    #[serde(default)]
    pub above: Option<f64>,
    #[serde(default)]
    pub below: Option<f64>,
}

/// A periodic factor multiplying the step's voltages (or current density).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waveform {
    pub shape: WaveShape,
    /// Hz.
    pub frequency: f64,
    /// Square waves: fraction of the period at +1 (the rest at −1). Saw waves: fraction of the
    /// period rising from 0 to 1 (the rest falling back).
    #[serde(default = "half")]
    pub duty: f64,
}

fn half() -> f64 {
    0.5
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WaveShape {
    Square,
    Sine,
    Saw,
}

/// Field-solver fidelity options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FieldOptions {
    pub solver: FieldSolverChoice,
    /// 2-D: contour point spacing on the strips' cross-sections, mm (solver default when absent).
    pub spacing: Option<f64>,
    /// Charge set-back from the contour, as a fraction of the spacing (solver default when absent).
    pub setback: Option<f64>,
    /// 3-D: largest patch side on the plates, mm (solver default when absent).
    pub patch_size: Option<f64>,
    /// 3-D: the patch size halves this many times toward every plate edge.
    pub edge_levels: Option<u32>,
    /// 3-D: layers of patches across each plate's thickness (its side faces); 0 = none.
    pub rim_layers: Option<u32>,
    /// 3-D: the charge basis on the plates (when absent: the macro basis for plates, the
    /// edge-wrap patches with a cylinder electrode or a patch option).
    pub basis: Option<FieldBasis>,
    /// 3-D cylinder electrodes: contour points round the circumference (24 when absent).
    pub cylinder_points: Option<u32>,
    /// 3-D cylinder electrodes: charge set-back, × the cell's width (0.6 when absent).
    pub cylinder_setback: Option<f64>,
    /// 3-D cylinder electrodes: how many times rows and cap rings halve toward the rims
    /// (2 when absent).
    pub cylinder_levels: Option<u32>,
    /// Treat the tank floor (z = 0) as an insulating plane (image charges).
    pub insulating_floor: bool,
    /// Height of the insulating water surface, mm (none: unbounded solution).
    pub surface_height: Option<f64>,
}

impl Default for FieldOptions {
    fn default() -> Self {
        FieldOptions {
            solver: FieldSolverChoice::Auto,
            spacing: None,
            setback: None,
            patch_size: None,
            edge_levels: None,
            rim_layers: None,
            basis: None,
            cylinder_points: None,
            cylinder_setback: None,
            cylinder_levels: None,
            insulating_floor: false,
            surface_height: None,
        }
    }
}

impl FieldOptions {
    /// The first option set that shapes the 3-D patches (its key), if any: setting one
    /// selects a patch basis, and the macro basis refuses them.
    pub fn patch_option(&self) -> Option<&'static str> {
        [
            ("patch_size", self.patch_size.is_some()),
            ("edge_levels", self.edge_levels.is_some()),
            ("rim_layers", self.rim_layers.is_some()),
        ]
        .into_iter()
        .find_map(|(key, set)| set.then_some(key))
    }
}

/// The 3-D solver's charge basis on the plates (`field::layout::PlateBasis`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FieldBasis {
    /// Plates only: each plate's charge is a combination of one finely meshed isolated
    /// plate's responses to polynomial excitations (`field::macro_basis`); the default for
    /// 3-D layouts of plates.
    Macro,
    /// Patches along the plate edges take their shape from a 2-D cross-section of the plate,
    /// plate corners a corner factor (the default with a cylinder electrode or a patch
    /// option).
    EdgeWrap,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FieldSolverChoice {
    Auto,
    Uniform,
    Csm2d,
    Csm3d,
}

/// The world around the gel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Environment {
    /// Multiplies gravity (1 = Earth).
    pub gravity_scale: f64,
    /// Gravitational acceleration, mm/s².
    pub gravity: f64,
    /// Coulomb friction coefficient between gel and floor (and obstacles).
    pub friction: f64,
    /// Rigid objects on the floor.
    pub obstacles: Vec<Obstacle>,
}

impl Default for Environment {
    fn default() -> Self {
        Environment {
            gravity_scale: 1.0,
            gravity: 9810.0,
            friction: 0.5,
            obstacles: Vec::new(),
        }
    }
}

/// A rigid object in the tank.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Obstacle {
    Cylinder(CylinderObstacle),
    Box(BoxObstacle),
    Sphere(SphereObstacle),
}
tagged_enum!(Obstacle, "kind", {
    "cylinder" => Cylinder(CylinderObstacle),
    "box" => Box(BoxObstacle),
    "sphere" => Sphere(SphereObstacle),
});

/// A cylinder (e.g. a bolt spacer) lying on the floor with its axis along `axis`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderObstacle {
    /// Centre of the cylinder, mm (its height above the floor follows from `radius` when
    /// `center` has two components).
    pub center: Vec<f64>,
    pub radius: f64,
    pub length: f64,
    #[serde(default = "default_field_axis")]
    pub axis: WorldAxis,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxObstacle {
    pub center: Vec3,
    pub size: Vec3,
}

/// A ball (e.g. a bead the gel walks over), a rapier collider like the others.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereObstacle {
    /// Centre, mm (resting on the floor, at height `radius`, when it has two components).
    pub center: Vec<f64>,
    pub radius: f64,
}

/// Which mechanical model, and its resolution in space and time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Simulate {
    pub model: ModelChoice,
    /// Time step, s (absent: the model's default, 1 s for kinematic).
    pub dt: Option<f64>,
    /// Simulated time, s (absent: the program's total duration).
    pub duration: Option<f64>,
    /// Kinematic model: link length, mm.
    pub link_length: f64,
    /// Lattice model: particle spacing in the plane, mm.
    pub resolution: f64,
    /// Lattice model: particle layers through the thickness (at least 2); absent, as many as
    /// keep the cells near-cubic at the thickest point (`geometry::mesh::layers_for`).
    pub layers: Option<u32>,
    /// Adsorption update: "exact" (exact for the linear decay, stable at any dt) or
    /// "explicit" (the book's map [2.23]).
    pub integrator: Integrator,
    /// Interval between shape snapshots in the result, s.
    pub snapshot_interval: f64,
    /// Lattice model: seeded imperfections of the cast gel (absent: a perfect gel).
    pub scatter: Option<Scatter>,
    /// Lattice model: the Newton solver's factorisation, "auto" (the cheaper for the body's
    /// pattern, by entries stored), "envelope" or "sparse".
    pub linear_solver: LinearSolverChoice,
    /// Lattice model: most conjugate-gradient products per Newton iteration between
    /// factorisations, the kept factor preconditioning them; 0: the kept factor's own
    /// direction (modified Newton).
    pub krylov_iterations: u32,
}

/// `simulate.krylov_iterations` when absent. Against 0 (the kept factor's direction alone,
/// refactored when it contracts slowly): starfish-turnover 632 → 211 factorisations,
/// width-10 4,942 → 937 (docs/PERFORMANCE.md "Linear solver"). 2 and 6 run within the spread
/// of 4, and 8 is slower: its products cost more than the factorisations it saves (CHANGELOG.md).
pub const KRYLOV_ITERATIONS: u32 = 4;

/// Seeded imperfections (`simulate.scatter`): relative standard deviations of the thickness
/// (per lattice column) and of the stiffness (per spring), drawn from a normal law cut at
/// ±3σ with `seed`. The book's plates and squares scatter from one casting to the next
/// (docs/physics.md §5.1, §5.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Scatter {
    #[serde(default)]
    pub thickness: f64,
    #[serde(default)]
    pub modulus: f64,
    #[serde(default)]
    pub seed: u64,
}

impl Default for Simulate {
    fn default() -> Self {
        Simulate {
            model: ModelChoice::Auto,
            dt: None,
            duration: None,
            link_length: 1.0,
            resolution: 1.0,
            layers: None,
            integrator: Integrator::Exact,
            snapshot_interval: 10.0,
            scatter: None,
            linear_solver: LinearSolverChoice::Auto,
            krylov_iterations: KRYLOV_ITERATIONS,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelChoice {
    Auto,
    Kinematic,
    Lattice,
}

/// `simulate.linear_solver`: the factorisation the lattice's Newton iterations use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinearSolverChoice {
    /// Whichever factor costs less by its entries (the supernodal one's weighed 0.8), re-decided
    /// when self-contact changes the pattern.
    Auto,
    /// Skyline Cholesky after reverse Cuthill–McKee (hand-written).
    Envelope,
    /// faer's sparse Cholesky after approximate minimum degree.
    Sparse,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    Exact,
    Explicit,
}

/// Which files `run` writes besides `result.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Outputs {
    /// PNG plots of the observables and shape snapshots.
    pub plots: bool,
    /// CSV of the time series.
    pub csv: bool,
    /// VTK files of the body for ParaView (3-D models).
    pub vtk: bool,
    /// Mold STL files.
    pub molds: bool,
    /// The views of the 3-D body's pictures (`snapshots.png`, `.svg`), one row each.
    pub views: Vec<PictureView>,
    /// What the body's colour shows in them.
    pub colour: PictureColour,
}

impl Default for Outputs {
    fn default() -> Self {
        Outputs {
            plots: true,
            csv: true,
            vtk: false,
            molds: true,
            views: vec![PictureView::Iso, PictureView::Side, PictureView::Top],
            colour: PictureColour::Height,
        }
    }
}

/// A view of the body's pictures (docs/result-format.md "Plots").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PictureView {
    /// From (+x, −y, +z).
    Iso,
    /// Along the horizontal axis the body spans least.
    Side,
    /// From above.
    Top,
}

/// What the body's colour shows in its pictures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PictureColour {
    /// z, mm.
    Height,
    /// The adsorption α.
    Alpha,
    /// The active surface strain p_l·α.
    Strain,
}

/// How the mold is made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MoldOptions {
    pub kind: MoldKind,
    /// Frame wall thickness, mm.
    pub wall: f64,
    /// Radius of the ball end mill, mm (concave mold radii must be at least this).
    pub tool_radius: f64,
    /// Smallest feature a 3-D printer resolves, mm (absent: no printer check).
    pub printer_resolution: Option<f64>,
    /// Surface sampling of curved faces, mm.
    pub surface_resolution: f64,
}

impl Default for MoldOptions {
    fn default() -> Self {
        MoldOptions {
            kind: MoldKind::Auto,
            wall: 3.0,
            tool_radius: 0.5,
            printer_resolution: None,
            surface_resolution: 0.1,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MoldKind {
    Auto,
    Open,
    TwoPart,
    Spacer,
}
