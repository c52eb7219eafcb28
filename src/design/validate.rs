//! Semantic checks of a typed design: ranges, physical possibility and consistency between
//! sections. Each problem carries the key path it is about, so the caller can point at it.

use super::schema::*;
use crate::geometry::{Frame, GelShape, GeometryError};
use crate::num::num;

/// Observables a step's `until` may watch: every one either model computes (the kinematic
/// model has the first six; a scene that resolves to it and watches another is refused in
/// `check_model`).
pub const UNTIL_OBSERVABLES: &[&str] = &[
    "tip_x",
    "tip_y",
    "tip_z",
    "tip_angle",
    "center_height",
    "end_to_end",
    "floor_contacts",
    "self_contacts",
    "curvature_x",
    "curvature_y",
    "curvature_max",
    "curvature_min",
    "orientation",
    "obstacle_contacts",
    "wrap_angle",
];

/// Largest length accepted anywhere in a design, mm (a 10 m tank).
pub const MAX_LENGTH: f64 = 1.0e4;

/// Longest simulated time accepted, s (a month).
pub const MAX_DURATION: f64 = 2.6e6;
/// Plausibility bounds of the scene's physics, each far beyond the book's experiments (and
/// beyond the 32× a calibration's wide map reaches from them).
/// |voltage| of an electrode or a uniform field's step, V.
pub const MAX_VOLTAGE: f64 = 1000.0;
const VOLTAGE_WHY: &str = "100 times the book's 10 V; water electrolyses from 1.23 V and gel \
                           robots run at 20 V at most";
/// |current density| of a uniform field's step, mA/mm².
pub const MAX_CURRENT_DENSITY: f64 = 10.0;
/// Gravity, mm/s², and its multiplier.
pub const MAX_GRAVITY: f64 = 1.0e6;
pub const MAX_GRAVITY_SCALE: f64 = 100.0;
/// The solution's dynamic viscosity, Pa·s.
pub const MAX_VISCOSITY: f64 = 1.0e3;

/// Swelling factors accepted (gel length over mold length, per axis).
pub const MIN_SWELLING: f64 = 0.1;
pub const MAX_SWELLING: f64 = 10.0;
/// Most links the kinematic model cuts a strip into.
pub const MAX_LINKS: f64 = 1e5;

/// One problem: the key path (segments) and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub path: Vec<String>,
    pub message: String,
}

/// " mm" for "mm", "" for a unitless value (no stray space before the comma).
fn spaced(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

#[derive(Default)]
struct Checker {
    problems: Vec<Problem>,
}

fn p(parts: &[&str]) -> Vec<String> {
    parts
        .iter()
        .flat_map(|s| s.split('.'))
        .map(str::to_string)
        .collect()
}

impl Checker {
    fn fail(&mut self, path: Vec<String>, message: impl Into<String>) {
        self.problems.push(Problem {
            path,
            message: message.into(),
        });
    }

    fn finite(&mut self, path: &[&str], v: f64) -> bool {
        if v.is_finite() {
            true
        } else {
            self.fail(p(path), format!("must be a finite number, got {}", num(v)));
            false
        }
    }

    /// v > 0.
    fn positive(&mut self, path: &[&str], v: f64, unit: &str) {
        if self.finite(path, v) && v <= 0.0 {
            self.fail(
                p(path),
                format!("must be > 0{}, got {}", spaced(unit), num(v)),
            );
        }
    }

    /// 0 < v ≤ MAX_LENGTH: a length in mm of something that fits in a tank.
    fn length(&mut self, path: &[&str], v: f64) {
        self.positive(path, v, "mm");
        if v.is_finite() && v > MAX_LENGTH {
            self.fail(
                p(path),
                format!(
                    "{} mm is larger than any tank gelcad models (at most {MAX_LENGTH} mm)",
                    num(v)
                ),
            );
        }
    }

    /// 1 ≤ n ≤ max for counts that set the amount of work.
    fn count(&mut self, path: &[&str], n: u32, min: u32, max: u32, what: &str) {
        if n < min || n > max {
            self.fail(
                p(path),
                format!("{what} must be between {min} and {max}, got {n}"),
            );
        }
    }

    /// v ≥ 0.
    fn non_negative(&mut self, path: &[&str], v: f64, unit: &str) {
        if self.finite(path, v) && v < 0.0 {
            self.fail(
                p(path),
                format!("must be ≥ 0{}, got {}", spaced(unit), num(v)),
            );
        }
    }

    /// 0 < v ≤ MAX_DURATION, in s.
    fn duration(&mut self, path: &[&str], v: f64) {
        self.positive(path, v, "s");
        if v.is_finite() && v > MAX_DURATION {
            self.fail(
                p(path),
                format!(
                    "{} s is longer than the {MAX_DURATION} s gelcad simulates",
                    num(v)
                ),
            );
        }
    }

    fn within(&mut self, path: &[&str], v: f64, lo: f64, hi: f64, why: &str) {
        if self.finite(path, v) && !(lo..=hi).contains(&v) {
            self.fail(
                p(path),
                format!(
                    "must be between {} and {} ({why}), got {}",
                    num(lo),
                    num(hi),
                    num(v)
                ),
            );
        }
    }

    /// v ≤ hi: a plausibility bound (`why` says what lies beyond it). Non-finite values are
    /// reported by the lower-bound check that comes first.
    fn at_most(&mut self, path: &[&str], v: f64, hi: f64, unit: &str, why: &str) {
        if v.is_finite() && v > hi {
            self.fail(
                p(path),
                format!(
                    "must be at most {}{} ({why}), got {}",
                    num(hi),
                    spaced(unit),
                    num(v)
                ),
            );
        }
    }

    /// |v| ≤ hi for a signed value, as [`at_most`](Self::at_most).
    fn magnitude_at_most(&mut self, path: &[&str], v: f64, hi: f64, unit: &str, why: &str) {
        if v.is_finite() && v.abs() > hi {
            self.fail(
                p(path),
                format!(
                    "must be within ±{}{} ({why}), got {}",
                    num(hi),
                    spaced(unit),
                    num(v)
                ),
            );
        }
    }

    /// A position: finite and inside the largest tank.
    fn vec(&mut self, path: &[&str], v: &[f64]) {
        for (k, x) in v.iter().enumerate() {
            let idx = k.to_string();
            let mut full = path.to_vec();
            full.push(&idx);
            if self.finite(&full, *x) && x.abs() > MAX_LENGTH {
                self.fail(
                    p(&full),
                    format!(
                        "{} mm is outside any tank (|coordinate| ≤ {MAX_LENGTH} mm)",
                        num(*x)
                    ),
                );
            }
        }
    }
}

/// Every problem with `design`; empty when it can be simulated and molded.
pub fn check(design: &Design) -> Vec<Problem> {
    let mut c = Checker::default();
    check_name(&mut c, &design.name);
    check_material(&mut c, &design.material);
    let s = &design.solution;
    c.positive(&["solution.conductivity"], s.conductivity, "S/m");
    c.positive(&["solution.density"], s.density, "mg/mm³");
    c.non_negative(&["solution.viscosity"], s.viscosity, "Pa·s");
    c.at_most(
        &["solution.viscosity"],
        s.viscosity,
        MAX_VISCOSITY,
        "Pa·s",
        "a million times water's 8.9e-4 Pa·s; glycerol is 1.4, honey about 10",
    );
    let shape = check_gel(&mut c, &design.gel);
    check_electrodes(&mut c, &design.electrodes);
    if let Some(shape) = &shape {
        check_clearance(&mut c, design, shape);
    }
    check_program(&mut c, design);
    check_field(&mut c, design);
    check_environment(&mut c, &design.environment);
    check_simulate(&mut c, design, shape.as_ref());
    let m = &design.mold;
    c.positive(&["mold.wall"], m.wall, "mm");
    c.positive(&["mold.tool_radius"], m.tool_radius, "mm");
    c.positive(&["mold.surface_resolution"], m.surface_resolution, "mm");
    if let Some(r) = m.printer_resolution {
        c.positive(&["mold.printer_resolution"], r, "mm");
    }
    // What the model and the mold stage would refuse of a design whose values are each fine:
    // found here, so that `gelcad run` fails before it simulates, not at its end.
    if let (Some(shape), true) = (&shape, c.problems.is_empty()) {
        check_model(&mut c, design, shape);
        check_mold(&mut c, design);
    }
    c.problems
}

/// What the model the scene resolves to refuses: a kinematic run's `until` on an observable
/// only the lattice computes, and an unstable explicit adsorption step; a lattice run's mesh.
fn check_model(c: &mut Checker, design: &Design, shape: &GelShape) {
    use crate::body::kinematic;
    use crate::geometry::mesh::{Mesh, MeshError};
    let (model, reason) = crate::sim::choose_model(design);
    match model {
        crate::sim::Model::Kinematic => {
            for (k, step) in design.program.step.iter().enumerate() {
                let Some(u) = &step.until else { continue };
                if !kinematic::OBSERVABLES.contains(&u.observable.as_str()) {
                    c.fail(
                        p(&["program", "step", &k.to_string(), "until", "observable"]),
                        format!(
                            "`{}` is computed by the lattice model only, and this scene runs the \
                             kinematic model ({reason}); watch one of {} or set simulate.model = \
                             \"lattice\"",
                            u.observable,
                            kinematic::OBSERVABLES.join(", ")
                        ),
                    );
                }
            }
            let material = design.material.resolve();
            let dt = design
                .simulate
                .dt
                .unwrap_or(crate::sim::Model::Kinematic.default_dt());
            if let Some(message) =
                kinematic::unstable_step(&material, dt, design.simulate.integrator)
            {
                c.fail(p(&["simulate.dt"]), message);
            }
        }
        crate::sim::Model::Lattice => {
            let s = &design.simulate;
            if let Err(e) = Mesh::build(shape, s.resolution, s.layers) {
                let key = match e {
                    MeshError::Layers(_) => "simulate.layers",
                    // The layers are at fault when the plan alone is a quarter of the limit.
                    MeshError::TooLarge {
                        cells,
                        limit,
                        layers,
                        ..
                    } if cells / (layers - 1).max(1) as f64 <= limit as f64 / 4.0 => {
                        "simulate.layers"
                    }
                    MeshError::Inverted { .. } => "gel.thickness",
                    _ => "simulate.resolution",
                };
                c.fail(p(&[key]), e.to_string());
            }
        }
    }
}

/// What the mold stage refuses ([`crate::mold::preflight`]), at the key to change.
fn check_mold(c: &mut Checker, design: &Design) {
    if let Err(e) = crate::mold::preflight(design, design.material.resolve().swelling) {
        let key = match &e {
            crate::mold::MoldError::Design { key, .. } => key,
            _ => "mold",
        };
        c.fail(p(&[key]), e.to_string());
    }
}

fn check_name(c: &mut Checker, name: &str) {
    let ok = !name.is_empty()
        && name
            .chars()
            .all(|ch| ch.is_ascii_alphanumeric() || "-_.".contains(ch))
        && !name.starts_with('.');
    if !ok {
        c.fail(
            p(&["name"]),
            format!("`{name}` cannot name an output folder: use letters, digits, '-', '_' and '.'"),
        );
    }
}

fn check_material(c: &mut Checker, m: &super::MaterialSpec) {
    let r = m.resolve();
    let path = |k: &'static str| ["material", k];
    if m.youngs_modulus.is_some() {
        c.positive(&path("youngs_modulus"), r.youngs_modulus, "Pa");
    }
    if m.poisson_ratio.is_some() && c.finite(&path("poisson_ratio"), r.poisson_ratio) {
        let v = r.poisson_ratio;
        if v <= -1.0 || v > 0.5 {
            c.fail(
                p(&path("poisson_ratio")),
                format!("must be in (-1, 0.5] (0.5: incompressible), got {}", num(v)),
            );
        }
    }
    if m.density.is_some() {
        c.positive(&path("density"), r.density, "mg/mm³");
    }
    if m.adsorption.is_some() {
        c.within(
            &path("adsorption"),
            r.adsorption,
            0.0,
            10.0,
            "per s per mA/mm²; the model is erratic from 1 and untested beyond 10",
        );
    }
    if m.dissociation.is_some() {
        c.within(&path("dissociation"), r.dissociation, 0.0, 1.0, "1/s");
    }
    if m.curvature_normalisation.is_some() {
        c.positive(
            &path("curvature_normalisation"),
            r.curvature_normalisation,
            "",
        );
    }
    if m.swelling.is_some() {
        // One number stands for all three axes: check it once, not three times.
        let per_axis = matches!(m.swelling, Some(super::Swelling::PerAxis(_)));
        let axes = if per_axis { 3 } else { 1 };
        for (k, f) in r.swelling.iter().enumerate().take(axes) {
            let idx = k.to_string();
            let full: Vec<&str> = if per_axis {
                vec!["material", "swelling", &idx]
            } else {
                vec!["material", "swelling"]
            };
            if c.finite(&full, *f) && *f <= 0.0 {
                c.fail(
                    p(&full),
                    format!(
                        "swelling factor must be > 0 (the gel is 1.4× its mold by default), got {}",
                        num(*f)
                    ),
                );
            } else if f.is_finite() && !(MIN_SWELLING..=MAX_SWELLING).contains(f) {
                c.fail(
                    p(&full),
                    format!(
                        "swelling factor must be between {MIN_SWELLING} and {MAX_SWELLING} (the \
                         gel's length over its mold's along one axis: 1.4 by default; a gel \
                         swelling tenfold per axis takes up a thousand times its volume of \
                         water), got {}",
                        num(*f)
                    ),
                );
            }
        }
    }
}

fn check_shape(c: &mut Checker, path: &str, shape: &Shape) {
    let at = |k: &str| format!("{path}.{k}");
    let placed = match shape {
        Shape::Rectangle(r) => Some((r.center, r.angle)),
        Shape::Square(s) => Some((s.center, s.angle)),
        Shape::Circle(ci) => Some((ci.center, 0.0)),
        Shape::Cross(x) => Some((x.center, x.angle)),
        Shape::Star(s) => Some((s.center, s.angle)),
        Shape::RegularPolygon(r) => Some((r.center, r.angle)),
        Shape::Polygon(_) => None,
    };
    if let Some((center, angle)) = placed {
        c.vec(&[&at("center")], &center);
        c.finite(&[&at("angle")], angle);
    }
    match shape {
        Shape::Rectangle(r) => {
            c.length(&[&at("length")], r.length);
            c.length(&[&at("width")], r.width);
        }
        Shape::Square(s) => c.length(&[&at("side")], s.side),
        Shape::Circle(ci) => {
            c.length(&[&at("radius")], ci.radius);
            c.count(&[&at("segments")], ci.segments, 8, 4096, "segments");
        }
        Shape::Cross(x) => {
            c.length(&[&at("tentacle_length")], x.tentacle_length);
            c.length(&[&at("tentacle_width")], x.tentacle_width);
        }
        Shape::Star(s) => {
            if s.rays < 3 {
                c.fail(
                    p(&[&at("rays")]),
                    format!("a star needs at least 3 rays, got {}", s.rays),
                );
            }
            c.count(&[&at("rays")], s.rays, 3, 64, "rays");
            c.length(&[&at("inner_radius")], s.inner_radius);
            c.length(&[&at("outer_radius")], s.outer_radius);
            c.length(&[&at("root_width")], s.root_width);
            c.non_negative(&[&at("tip_width")], s.tip_width, "mm");
            if s.outer_radius <= s.inner_radius {
                c.fail(
                    p(&[&at("outer_radius")]),
                    format!(
                        "must be larger than inner_radius = {} mm (the rays reach from inner to outer), got {}",
                        num(s.inner_radius),
                        num(s.outer_radius)
                    ),
                );
            }
            if s.tip_width > s.root_width {
                c.fail(
                    p(&[&at("tip_width")]),
                    format!(
                        "must not exceed root_width = {} mm, got {}",
                        num(s.root_width),
                        num(s.tip_width)
                    ),
                );
            }
        }
        Shape::RegularPolygon(r) => {
            if r.sides < 3 {
                c.fail(
                    p(&[&at("sides")]),
                    format!("must be at least 3, got {}", r.sides),
                );
            }
            c.count(&[&at("sides")], r.sides, 3, 4096, "sides");
            c.length(&[&at("radius")], r.radius);
        }
        Shape::Polygon(poly) => {
            for (k, pt) in poly.points.iter().enumerate() {
                for (a, v) in pt.iter().enumerate() {
                    if v.abs() > MAX_LENGTH {
                        c.fail(
                            p(&[&at("points"), &k.to_string(), &a.to_string()]),
                            format!(
                                "{} mm is outside any tank (|coordinate| ≤ {MAX_LENGTH} mm)",
                                num(*v)
                            ),
                        );
                    }
                }
            }
            if poly.points.len() > 10_000 {
                c.fail(p(&[&at("points")]), "at most 10000 points");
            }
            if poly.points.len() < 3 {
                c.fail(
                    p(&[&at("points")]),
                    format!(
                        "a polygon needs at least 3 points, got {}",
                        poly.points.len()
                    ),
                );
            }
            for (k, pt) in poly.points.iter().enumerate() {
                c.vec(&[&at("points"), &k.to_string()], pt);
            }
            if poly.points.len() >= 3 && self_intersects(&poly.points) {
                c.fail(p(&[&at("points")]), "the polygon's edges cross each other");
            }
        }
    }
}

/// Whether two non-adjacent edges of the closed polygon cross.
fn self_intersects(pts: &[[f64; 2]]) -> bool {
    let n = pts.len();
    let cross = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    };
    for i in 0..n {
        for j in i + 1..n {
            if j == i + 1 || (i == 0 && j == n - 1) {
                continue;
            }
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            let (c2, d) = (pts[j], pts[(j + 1) % n]);
            let d1 = cross(a, b, c2);
            let d2 = cross(a, b, d);
            let d3 = cross(c2, d, a);
            let d4 = cross(c2, d, b);
            if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
                return true;
            }
        }
    }
    false
}

fn check_gel(c: &mut Checker, gel: &Gel) -> Option<GelShape> {
    let before = c.problems.len();
    check_shape(c, "gel.outline", &gel.outline);
    for (k, s) in gel.add.iter().enumerate() {
        check_shape(c, &format!("gel.add.{k}"), s);
    }
    for (k, s) in gel.cuts.iter().enumerate() {
        check_shape(c, &format!("gel.cuts.{k}"), s);
    }
    match &gel.thickness {
        Thickness::Uniform(u) => c.length(&["gel.thickness.value"], u.value),
        Thickness::Taper(t) => {
            c.length(&["gel.thickness.from"], t.from);
            c.length(&["gel.thickness.to"], t.to);
        }
        Thickness::Table(t) => {
            if t.points.is_empty() {
                c.fail(
                    p(&["gel.thickness.points"]),
                    "needs at least one [coordinate, thickness] point",
                );
            }
            for (k, pt) in t.points.iter().enumerate() {
                let idx = k.to_string();
                c.vec(&["gel.thickness.points", &idx], pt);
                if pt[1] <= 0.0 {
                    c.fail(
                        p(&["gel.thickness.points", &idx, "1"]),
                        format!("thickness must be > 0 mm, got {}", num(pt[1])),
                    );
                }
                if k > 0 && pt[0] <= t.points[k - 1][0] {
                    c.fail(
                        p(&["gel.thickness.points", &idx, "0"]),
                        "coordinates must increase from one point to the next",
                    );
                }
            }
        }
        Thickness::Wave(w) => {
            c.length(&["gel.thickness.mean"], w.mean);
            let mut inward = 0.0;
            for (side, face) in [("top", &w.top), ("bottom", &w.bottom)] {
                let Some(f) = face else { continue };
                let at = |k: &str| format!("gel.thickness.{side}.{k}");
                c.count(&[&at("ditches")], f.ditches, 1, 1000, "ditches");
                c.non_negative(&[&at("ditch_depth")], f.ditch_depth, "mm");
                c.non_negative(&[&at("ridge_height")], f.ridge_height, "mm");
                c.positive(&[&at("ditch_radius")], f.ditch_radius, "mm");
                c.positive(&[&at("ridge_radius")], f.ridge_radius, "mm");
                if f.axis == Axis::Radial {
                    c.fail(p(&[&at("axis")]), "a wave face varies along \"x\" or \"y\"");
                }
                inward += f.ditch_depth;
            }
            if w.mean.is_finite() && inward >= w.mean {
                c.fail(
                    p(&["gel.thickness"]),
                    format!(
                        "the ditches ({} mm deep in all) cut through the {} mm plate: thickness must stay > 0",
                        num(inward),
                        num(w.mean)
                    ),
                );
            }
        }
    }
    if c.problems.len() > before {
        return None;
    }
    let shape = match GelShape::from_gel(gel) {
        Ok(s) => s,
        Err(e) => {
            let path = match e {
                GeometryError::Empty | GeometryError::Pieces(_) => p(&["gel.cuts"]),
                GeometryError::Wave(_) => p(&["gel.thickness"]),
                GeometryError::Shape(_) => p(&["gel.outline"]),
            };
            c.fail(path, e.to_string());
            return None;
        }
    };
    if let Fixture::Clamp(cl) = &gel.fixture {
        c.positive(&["gel.fixture.length"], cl.length, "mm");
        let (lo, hi) = shape.bounds();
        let extent = match cl.end {
            End::MinusX | End::PlusX => hi[0] - lo[0],
            End::MinusY | End::PlusY => hi[1] - lo[1],
        };
        if cl.length >= extent {
            c.fail(
                p(&["gel.fixture.length"]),
                format!(
                    "the clamp ({} mm) is as long as or longer than the gel ({:.3} mm along that axis): nothing would be free",
                    num(cl.length),
                    num(extent)
                ),
            );
        }
    }
    if let Err(e) = Frame::of(&gel.placement, &shape) {
        c.fail(p(&["gel.placement"]), e);
        return None;
    }
    match &gel.placement {
        Placement::Floor(f) => c.vec(&["gel.placement.center"], &f.center),
        Placement::Held(h) => c.vec(&["gel.placement.origin"], &h.origin),
    }
    Some(shape)
}

fn check_electrodes(c: &mut Checker, e: &Electrodes) {
    let th = |c: &mut Checker, t: f64| c.positive(&["electrodes.thickness"], t, "mm");
    match e {
        Electrodes::Uniform(u) => {
            if let Some(g) = u.gap {
                c.length(&["electrodes.gap"], g);
            }
        }
        Electrodes::Parallel(pp) => {
            c.length(&["electrodes.gap"], pp.gap);
            c.length(&["electrodes.size.0"], pp.size[0]);
            c.vec(&["electrodes.center"], &pp.center);
            c.length(&["electrodes.size.1"], pp.size[1]);
            th(c, pp.thickness);
            if pp.gap <= pp.thickness {
                c.fail(
                    p(&["electrodes.gap"]),
                    format!(
                        "the plates ({} mm thick) touch across a {} mm gap",
                        num(pp.thickness),
                        num(pp.gap)
                    ),
                );
            }
        }
        Electrodes::Array(a) => {
            c.count(&["electrodes.count"], a.count, 1, 256, "count");
            c.length(&["electrodes.strip.0"], a.strip[0]);
            c.vec(&["electrodes.center"], &a.center);
            c.length(&["electrodes.strip.1"], a.strip[1]);
            c.positive(&["electrodes.gap"], a.gap, "mm (strips must not touch)");
            c.vec(&["electrodes.height"], &[a.height]);
            th(c, a.thickness);
        }
        Electrodes::Matrix(m) => {
            c.count(&["electrodes.rows"], m.rows, 1, 64, "rows");
            c.count(&["electrodes.cols"], m.cols, 1, 64, "cols");
            c.length(&["electrodes.size"], m.size);
            c.vec(&["electrodes.center"], &m.center);
            c.positive(&["electrodes.gap"], m.gap, "mm (squares must not touch)");
            c.vec(&["electrodes.height"], &[m.height]);
            th(c, m.thickness);
        }
        Electrodes::Custom(cu) => {
            if cu.plate.is_empty() && cu.cylinder.is_empty() {
                c.fail(
                    p(&["electrodes"]),
                    "custom electrodes need at least one [[electrodes.plate]] or [[electrodes.cylinder]]",
                );
            }
            for (k, cy) in cu.cylinder.iter().enumerate() {
                let idx = k.to_string();
                c.length(&["electrodes.cylinder", &idx, "radius"], cy.radius);
                c.length(&["electrodes.cylinder", &idx, "height"], cy.height);
                c.vec(&["electrodes.cylinder", &idx, "base"], &cy.base);
                // The rod stands in the tank: on the floor (z = 0) or above it, never through it.
                if cy.base[2].is_finite() && cy.base[2] < 0.0 {
                    c.fail(
                        p(&["electrodes.cylinder", &idx, "base", "2"]),
                        format!(
                            "the cylinder's base must be at or above the floor (z = 0), got z = {} mm",
                            num(cy.base[2])
                        ),
                    );
                }
            }
            for (k, pl) in cu.plate.iter().enumerate() {
                let idx = k.to_string();
                c.length(&["electrodes.plate", &idx, "size.0"], pl.size[0]);
                c.length(&["electrodes.plate", &idx, "size.1"], pl.size[1]);
                c.vec(&["electrodes.plate", &idx, "center"], &pl.center);
            }
            th(c, cu.thickness);
            if c.problems.is_empty() {
                let plates = e.plates();
                for i in 0..plates.len() {
                    for j in i + 1..plates.len() {
                        if plates[i].overlaps(&plates[j]) {
                            let path = if j < cu.plate.len() {
                                p(&["electrodes.plate", &j.to_string()])
                            } else {
                                p(&["electrodes.cylinder", &(j - cu.plate.len()).to_string()])
                            };
                            c.fail(
                                path,
                                format!(
                                    "electrode {} overlaps electrode {}",
                                    plates[j].label, plates[i].label
                                ),
                            );
                        }
                    }
                }
            }
        }
    }
}

fn boxes_overlap(a: ([f64; 3], [f64; 3]), b: ([f64; 3], [f64; 3])) -> bool {
    (0..3).all(|k| a.0[k] < b.1[k] && b.0[k] < a.1[k])
}

/// Electrodes must not cut through the gel: its bounding box first, then points of the body
/// (a grid over the region at the bottom, middle and top faces) for boxes that touch it.
fn check_clearance(c: &mut Checker, design: &Design, shape: &GelShape) {
    let Ok(frame) = Frame::of(&design.gel.placement, shape) else {
        return;
    };
    let gel_box = frame.world_bounds(shape);
    let near: Vec<_> = design
        .electrodes
        .plates()
        .into_iter()
        .filter(|pl| boxes_overlap(gel_box, (pl.min(), pl.max())))
        .collect();
    if near.is_empty() {
        return;
    }
    let (lo, hi) = shape.bounds();
    // 0.25 mm, coarser for bodies over 100 mm so the check stays cheap.
    let step = 0.25f64.max((hi[0] - lo[0]).max(hi[1] - lo[1]) / 400.0);
    let nx = ((hi[0] - lo[0]) / step).ceil() as usize + 1;
    let ny = ((hi[1] - lo[1]) / step).ceil() as usize + 1;
    for i in 0..nx {
        for j in 0..ny {
            let (x, y) = (lo[0] + i as f64 * step, lo[1] + j as f64 * step);
            if !shape.contains(x, y) {
                continue;
            }
            let (zb, zt) = (shape.z_bottom(x, y), shape.z_top(x, y));
            for z in [zb, 0.5 * (zb + zt), zt] {
                let w = frame.to_world(nalgebra::Point3::new(x, y, z));
                if let Some(pl) = near.iter().find(|pl| pl.contains([w.x, w.y, w.z])) {
                    c.fail(
                        p(&["electrodes"]),
                        format!(
                            "electrode {} overlaps the gel at ({:.2}, {:.2}, {:.2}) mm: move the electrodes or the gel",
                            pl.label, w.x, w.y, w.z
                        ),
                    );
                    return;
                }
            }
        }
    }
}

fn check_program(c: &mut Checker, design: &Design) {
    let prog = &design.program;
    if prog.step.is_empty() {
        c.fail(
            p(&["program.step"]),
            "the program needs at least one [[program.step]]",
        );
    }
    c.count(&["program.repeat"], prog.repeat, 1, 1_000_000, "repeat");
    let total: f64 = prog.step.iter().map(|s| s.duration).sum::<f64>() * prog.repeat as f64;
    if total.is_finite() && total > MAX_DURATION {
        c.fail(
            p(&["program.repeat"]),
            format!(
                "the program lasts {} s, more than the {MAX_DURATION} s gelcad simulates",
                num(total)
            ),
        );
    }
    let uniform = matches!(design.electrodes, Electrodes::Uniform(_));
    for (k, step) in prog.step.iter().enumerate() {
        let idx = k.to_string();
        let at = |key: &'static str| vec!["program", "step", idx.as_str(), key];
        c.duration(&at("duration"), step.duration);
        for (key, v) in &step.voltages {
            let mut path = at("voltages");
            path.push(key);
            if c.finite(&path, *v) {
                c.magnitude_at_most(&path, *v, MAX_VOLTAGE, "V", VOLTAGE_WHY);
            }
            if let Err(e) = design.electrodes.index_of(key) {
                c.fail(p(&path), e);
            }
        }
        if let Level::Volts(v) = step.default {
            if c.finite(&at("default"), v) {
                c.magnitude_at_most(&at("default"), v, MAX_VOLTAGE, "V", VOLTAGE_WHY);
            }
        }
        if uniform {
            match (step.current_density, step.voltage) {
                (Some(i), None) => {
                    if c.finite(&at("current_density"), i) {
                        c.magnitude_at_most(
                            &at("current_density"),
                            i,
                            MAX_CURRENT_DENSITY,
                            "mA/mm²",
                            "100 times the book's 0.1 mA/mm²; at 10 mA/mm² the solution heats by \
                             about 40 K/s and electrolyses",
                        );
                    }
                }
                (None, Some(v)) => {
                    if c.finite(&at("voltage"), v) {
                        c.magnitude_at_most(&at("voltage"), v, MAX_VOLTAGE, "V", VOLTAGE_WHY);
                    }
                    if let Electrodes::Uniform(UniformElectrodes { gap: None, .. }) =
                        design.electrodes
                    {
                        c.fail(
                            p(&at("voltage")),
                            "a voltage needs the plate distance: set electrodes.gap (mm), or give current_density instead",
                        );
                    }
                }
                (Some(_), Some(_)) => c.fail(
                    p(&at("voltage")),
                    "give either current_density (galvanostat) or voltage, not both",
                ),
                (None, None) => c.fail(
                    p(&["program", "step", idx.as_str()]),
                    "a step in a uniform field needs current_density (mA/mm²) or voltage (V)",
                ),
            }
        } else {
            if step.current_density.is_some() {
                c.fail(
                    p(&at("current_density")),
                    "current_density applies to kind = \"uniform\" electrodes only; set voltages",
                );
            }
            if step.voltage.is_some() {
                c.fail(
                    p(&at("voltage")),
                    "voltage applies to kind = \"uniform\" electrodes only; set voltages = { 1 = 10.0, ... }",
                );
            }
        }
        if let Some(u) = &step.until {
            if !UNTIL_OBSERVABLES.contains(&u.observable.as_str()) {
                c.fail(
                    p(&[&at("until").join("."), "observable"]),
                    format!(
                        "unknown observable `{}`; expected one of {}",
                        u.observable,
                        UNTIL_OBSERVABLES.join(", ")
                    ),
                );
            }
            match (u.above, u.below) {
                // A NaN threshold is never crossed: the step would silently run to its end.
                (Some(v), None) => {
                    c.finite(&[&at("until").join("."), "above"], v);
                }
                (None, Some(v)) => {
                    c.finite(&[&at("until").join("."), "below"], v);
                }
                _ => c.fail(p(&at("until")), "give exactly one of `above` or `below`"),
            }
        }
        if let Some(w) = &step.waveform {
            c.positive(&[&at("waveform").join("."), "frequency"], w.frequency, "Hz");
            if !(w.duty > 0.0 && w.duty < 1.0) {
                c.fail(
                    p(&[&at("waveform").join("."), "duty"]),
                    format!("must be strictly between 0 and 1, got {}", num(w.duty)),
                );
            }
        }
    }
}

fn check_field(c: &mut Checker, design: &Design) {
    let f = &design.field;
    if let Some(s) = f.spacing {
        c.positive(&["field.spacing"], s, "mm");
        let two_d = match f.solver {
            FieldSolverChoice::Csm2d => true,
            FieldSolverChoice::Auto => matches!(design.electrodes, Electrodes::Array(_)),
            _ => false,
        };
        // Each strip's cross-section has at least (its two shorter extents) × 2 / spacing
        // contour points; at spacing = 1e-9 mm the solver aborted allocating them.
        if two_d && s.is_finite() && s > 0.0 {
            let lower: f64 = design
                .electrodes
                .plates()
                .iter()
                .map(|b| {
                    let e = [2.0 * b.half[0], 2.0 * b.half[1], 2.0 * b.half[2]];
                    let longest = e.iter().copied().fold(0.0, f64::max);
                    2.0 * (e.iter().sum::<f64>() - longest) / s
                })
                .sum();
            if lower > MAX_UNKNOWNS_2D as f64 {
                c.fail(
                    p(&["field.spacing"]),
                    format!(
                        "a {} mm spacing gives at least {lower:.1e} contour points on the \
                         strips, more than the 2-D solver accepts ({MAX_UNKNOWNS_2D}); use a \
                         larger spacing",
                        num(s)
                    ),
                );
            }
        }
    }
    if let Some(s) = f.setback {
        c.positive(&["field.setback"], s, "");
    }
    check_field_3d(c, design);
    if let Some(h) = f.surface_height {
        c.positive(&["field.surface_height"], h, "mm");
    }
    let uniform = matches!(design.electrodes, Electrodes::Uniform(_));
    match f.solver {
        FieldSolverChoice::Uniform if !uniform => c.fail(
            p(&["field.solver"]),
            "solver = \"uniform\" needs electrodes.kind = \"uniform\"; use \"auto\", \"csm2d\" or \"csm3d\"",
        ),
        FieldSolverChoice::Csm2d | FieldSolverChoice::Csm3d if uniform => c.fail(
            p(&["field.solver"]),
            "an ideal uniform field has no electrodes to simulate charges on; use \"auto\" or \"uniform\"",
        ),
        _ => {}
    }
}

/// Largest `field.edge_levels` and `field.rim_layers` accepted: each edge level adds a ring of
/// patches along every plate edge, and beyond 4 the unknowns outgrow any useful set-up time.
pub const MAX_EDGE_LEVELS: u32 = 4;
pub const MAX_RIM_LAYERS: u32 = 4;
/// Most 3-D unknowns a design may ask for (a dense LU of 6,000 takes seconds; the default
/// 4 × 4 matrix has 256).
pub const MAX_UNKNOWNS_3D: usize = 6000;
/// Most 2-D contour points (the dense matrix of 20,000 is 3.2 GB; the default 16-strip array
/// has ~1,600).
pub const MAX_UNKNOWNS_2D: usize = 20000;
/// The same with least-squares collocation: five rows per unknown, so the dense 5n × n matrix
/// and its normal equations cost what 6,000 square unknowns do at about 2,000.
pub const MAX_UNKNOWNS_3D_LEAST_SQUARES: usize = 2000;

/// `[field]` 3-D discretisation: bounded counts, a patch no larger than the plates, and a
/// total number of unknowns the dense solver can factorise.
fn check_field_3d(c: &mut Checker, design: &Design) {
    let f = &design.field;
    if let Some(n) = f.edge_levels {
        c.count(&["field.edge_levels"], n, 0, MAX_EDGE_LEVELS, "edge_levels");
    }
    if let Some(n) = f.rim_layers {
        c.count(&["field.rim_layers"], n, 0, MAX_RIM_LAYERS, "rim_layers");
    }
    if let Some(v) = f.corner_cutoff {
        c.within(&["field.corner_cutoff"], v, 0.0, 10.0, "plate thicknesses");
    }
    if let Some(v) = f.rim_corner_reach {
        c.within(&["field.rim_corner_reach"], v, 0.01, 10.0, "plate sides");
    }
    if let Some(n) = f.patch_order {
        c.count(
            &["field.patch_order"],
            n,
            0,
            crate::field::layout::MAX_PATCH_ORDER,
            "patch_order",
        );
    }
    // The solver's own bounds (`Discretisation::validate`), named at the key.
    if let Some(n) = f.cylinder_points {
        c.count(&["field.cylinder_points"], n, 8, 512, "cylinder_points");
    }
    if let Some(v) = f.cylinder_setback {
        c.within(&["field.cylinder_setback"], v, 0.05, 3.0, "cell widths");
    }
    if let Some(n) = f.cylinder_levels {
        c.count(&["field.cylinder_levels"], n, 0, 5, "cylinder_levels");
    }
    let plates = design.electrodes.plates();
    let sides: Vec<[f64; 2]> = plates
        .iter()
        .map(|b| {
            let n = match b.normal {
                WorldAxis::X => 0,
                WorldAxis::Y => 1,
                WorldAxis::Z => 2,
            };
            let o: Vec<usize> = (0..3).filter(|&k| k != n).collect();
            [2.0 * b.half[o[0]], 2.0 * b.half[o[1]]]
        })
        .collect();
    if let Some(s) = f.patch_size {
        c.positive(&["field.patch_size"], s, "mm");
        let largest = sides.iter().flatten().copied().fold(0.0, f64::max);
        if s.is_finite() && s > 0.0 && largest > 0.0 && s > largest {
            c.fail(
                p(&["field.patch_size"]),
                format!(
                    "a {} mm patch is larger than every electrode plate (largest side \
                     {largest} mm); give at most {largest} mm",
                    num(s)
                ),
            );
            return;
        }
    }
    if f.patch_order.is_some_and(|n| n > 0) && f.basis == Some(FieldBasis::Points) {
        c.fail(
            p(&["field.patch_order"]),
            "patch_order modulates the patches' charge shape and needs a patch basis; \
             `basis = \"points\"` has none (use `patch_order = 0` or another basis)",
        );
        return;
    }
    let least_squares = f.collocation == Some(FieldCollocation::LeastSquares);
    if least_squares && f.basis == Some(FieldBasis::Points) {
        c.fail(
            p(&["field.collocation"]),
            "least-squares collocation fits the patches' charge and needs a patch basis; \
             `basis = \"points\"` has none (use `collocation = \"square\"` or another basis)",
        );
        return;
    }
    if f.basis == Some(FieldBasis::Macro) {
        if design.electrodes.has_cylinder() {
            c.fail(
                p(&["field.basis"]),
                "the macro basis is built from isolated plates and takes plates only; this \
                 design has a cylinder electrode (use `basis = \"edge-wrap\"`, the patches)",
            );
            return;
        }
        if let Some(key) = f.patch_option() {
            c.fail(
                p(&["field", key]),
                format!(
                    "{key} shapes the 3-D patches, and `basis = \"macro\"` has none (its \
                     plates are meshed once, isolated); remove {key} or choose a patch basis"
                ),
            );
            return;
        }
    }
    let three_d = match f.solver {
        FieldSolverChoice::Csm3d => true,
        FieldSolverChoice::Auto => !matches!(
            design.electrodes,
            Electrodes::Uniform(_) | Electrodes::Array(_)
        ),
        _ => false,
    };
    let ok = f.patch_size.is_none_or(|s| s.is_finite() && s > 0.0)
        && f.edge_levels.is_none_or(|n| n <= MAX_EDGE_LEVELS)
        && f.rim_layers.is_none_or(|n| n <= MAX_RIM_LAYERS)
        && f.patch_order
            .is_none_or(|n| n <= crate::field::layout::MAX_PATCH_ORDER);
    let asked = (f.patch_size, f.edge_levels, f.rim_layers, f.patch_order);
    if !three_d || !ok || (asked == (None, None, None, None) && !least_squares) {
        return;
    }
    let mut disc = crate::field::Discretisation::default();
    disc.patch_size = f.patch_size.unwrap_or(disc.patch_size);
    disc.edge_levels = f.edge_levels.unwrap_or(disc.edge_levels);
    disc.rim_layers = f.rim_layers.unwrap_or(disc.rim_layers);
    disc.patch_order = f.patch_order.unwrap_or(disc.patch_order);
    let (max, how) = if least_squares {
        (
            MAX_UNKNOWNS_3D_LEAST_SQUARES,
            " with least-squares collocation",
        )
    } else {
        (MAX_UNKNOWNS_3D, "")
    };
    // The mesh alone fits: the order is what asks too much.
    let mesh_fits = || {
        let order0 = crate::field::Discretisation {
            patch_order: 0,
            ..disc
        };
        sides
            .iter()
            .map(|&[a, b]| crate::field::csm3d::plate_unknowns(a, b, &order0))
            .sum::<usize>()
            <= max
    };
    // Counting the unknowns lists every patch cut: at patch_size = 1e-9 mm that list alone
    // exhausted the memory of `gelcad check`. Each side has at least side / patch_size
    // patches (and two), so refuse far beyond the limit on that bound before counting (near
    // the limit the exact count below says more).
    let at_least = |side: f64| (side / disc.patch_size).ceil().max(2.0);
    let lower: f64 = sides.iter().map(|&[a, b]| at_least(a) * at_least(b)).sum();
    if lower > 100.0 * max as f64 {
        c.fail(
            p(&["field.patch_size"]),
            format!(
                "{} mm patches give at least {lower:.1e} unknowns on these plates, more than \
                 the 3-D solver accepts{how} ({max}); use larger patches",
                num(disc.patch_size)
            ),
        );
        return;
    }
    let unknowns: usize = sides
        .iter()
        .map(|&[a, b]| crate::field::csm3d::plate_unknowns(a, b, &disc))
        .sum();
    if unknowns > max {
        let key = if disc.patch_order > 0 && mesh_fits() {
            "field.patch_order"
        } else if f.patch_size.is_some() {
            "field.patch_size"
        } else if f.edge_levels.is_some() {
            "field.edge_levels"
        } else if f.rim_layers.is_some() {
            "field.rim_layers"
        } else {
            "field.collocation"
        };
        c.fail(
            p(&[key]),
            format!(
                "patch_size {} mm, edge_levels {}, rim_layers {}, patch_order {} give \
                 {unknowns} unknowns on these plates, more than the 3-D solver accepts{how} \
                 ({max}); use larger patches, fewer levels or a lower order",
                num(disc.patch_size),
                disc.edge_levels,
                disc.rim_layers,
                disc.patch_order
            ),
        );
    }
}

fn check_environment(c: &mut Checker, e: &Environment) {
    c.non_negative(&["environment.gravity_scale"], e.gravity_scale, "");
    c.at_most(
        &["environment.gravity_scale"],
        e.gravity_scale,
        MAX_GRAVITY_SCALE,
        "",
        "times Earth's gravity; a centrifuge's worth",
    );
    c.non_negative(&["environment.gravity"], e.gravity, "mm/s²");
    c.at_most(
        &["environment.gravity"],
        e.gravity,
        MAX_GRAVITY,
        "mm/s²",
        "about 100 g; Earth's is 9810 mm/s²",
    );
    c.non_negative(&["environment.friction"], e.friction, "");
    for (k, o) in e.obstacles.iter().enumerate() {
        let idx = k.to_string();
        match o {
            Obstacle::Cylinder(cy) => {
                c.positive(&["environment.obstacles", &idx, "radius"], cy.radius, "mm");
                c.positive(&["environment.obstacles", &idx, "length"], cy.length, "mm");
                if !(2..=3).contains(&cy.center.len()) {
                    c.fail(
                        p(&["environment.obstacles", &idx, "center"]),
                        "expected [x, y] (resting on the floor) or [x, y, z], mm",
                    );
                }
                c.vec(&["environment.obstacles", &idx, "center"], &cy.center);
            }
            Obstacle::Box(b) => {
                for a in 0..3 {
                    c.positive(
                        &["environment.obstacles", &idx, "size", &a.to_string()],
                        b.size[a],
                        "mm",
                    );
                }
                c.vec(&["environment.obstacles", &idx, "center"], &b.center);
            }
            Obstacle::Sphere(sp) => {
                c.positive(&["environment.obstacles", &idx, "radius"], sp.radius, "mm");
                if !(2..=3).contains(&sp.center.len()) {
                    c.fail(
                        p(&["environment.obstacles", &idx, "center"]),
                        "expected [x, y] (resting on the floor) or [x, y, z], mm",
                    );
                }
                c.vec(&["environment.obstacles", &idx, "center"], &sp.center);
            }
        }
    }
}

fn check_simulate(c: &mut Checker, design: &Design, shape: Option<&GelShape>) {
    let s = &design.simulate;
    if let Some(dt) = s.dt {
        c.duration(&["simulate.dt"], dt);
    }
    if let Some(d) = s.duration {
        c.duration(&["simulate.duration"], d);
    }
    // The simulated time: `simulate.duration`, else the whole program.
    let program = &design.program;
    let simulated = s.duration.unwrap_or_else(|| {
        program.step.iter().map(|st| st.duration).sum::<f64>() * f64::from(program.repeat)
    });
    if let (Some(dt), true) = (s.dt, simulated.is_finite() && simulated > 0.0) {
        let d = simulated;
        if dt > 0.0 && d / dt > 1e8 {
            c.fail(
                p(&["simulate.dt"]),
                format!(
                    "{} s at dt = {} s is {:.0e} steps, more than 1e8: increase simulate.dt",
                    num(d),
                    num(dt),
                    d / dt
                ),
            );
        }
    }
    c.length(&["simulate.link_length"], s.link_length);
    c.length(&["simulate.resolution"], s.resolution);
    c.positive(&["simulate.snapshot_interval"], s.snapshot_interval, "s");
    let interval = s.snapshot_interval;
    if interval > 0.0 && simulated.is_finite() && simulated / interval > 1e8 {
        c.fail(
            p(&["simulate.snapshot_interval"]),
            format!(
                "{} s at one snapshot every {} s is {:.0e} snapshots, more than \
                 1e8: increase simulate.snapshot_interval",
                num(simulated),
                num(interval),
                simulated / interval
            ),
        );
    }
    if s.layers < 2 {
        c.fail(
            p(&["simulate.layers"]),
            format!(
                "the body needs at least 2 particle layers through its thickness to bend, got {}",
                s.layers
            ),
        );
    }
    let clamped = matches!(design.gel.fixture, Fixture::Clamp(_));
    if s.model == ModelChoice::Kinematic && !clamped {
        c.fail(
            p(&["simulate.model"]),
            "the kinematic model needs a clamped gel (gel.fixture = { kind = \"clamp\", ... }); a free gel needs model = \"lattice\"",
        );
    }
    if let (Some(shape), Fixture::Clamp(cl)) = (shape, &design.gel.fixture) {
        let (lo, hi) = shape.bounds();
        let free = match cl.end {
            End::MinusX | End::PlusX => hi[0] - lo[0],
            End::MinusY | End::PlusY => hi[1] - lo[1],
        } - cl.length;
        if free > 0.0 && s.link_length > free {
            c.fail(
                p(&["simulate.link_length"]),
                format!(
                    "a {} mm link is longer than the free length of the strip ({:.3} mm)",
                    num(s.link_length),
                    num(free)
                ),
            );
        }
        if free > 0.0 && s.link_length > 0.0 && free / s.link_length > MAX_LINKS {
            c.fail(
                p(&["simulate.link_length"]),
                format!(
                    "{} mm links cut the {:.3} mm free length into {:.0e} links, more than \
                     {MAX_LINKS:.0e}: increase simulate.link_length",
                    num(s.link_length),
                    num(free),
                    free / s.link_length
                ),
            );
        }
    }
}
