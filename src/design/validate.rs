//! Value checks of a typed design: ranges, physical plausibility and consistency between
//! sections, from the design's own numbers. Checks that need a later stage — the gel's
//! resolved geometry, the field solver's limits, the model, the mold — live with those stages
//! and report through the same [`Checker`] (`pipeline::preflight`). Each problem carries the
//! key path it is about, so the caller can point at it.

use super::schema::*;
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
    "tips_on_floor",
    "tips_facing_down",
    "ray_tip_angle",
    "turned_over",
    "center_x",
    "center_y",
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

/// Collects the problems of one design. Its helpers word the common range checks the same way
/// for every stage.
#[derive(Debug, Default)]
pub struct Checker {
    problems: Vec<Problem>,
}

/// A key path from dotted parts: `p(&["gel.fixture", "length"])` is `gel.fixture.length`.
pub fn p(parts: &[&str]) -> Vec<String> {
    parts
        .iter()
        .flat_map(|s| s.split('.'))
        .map(str::to_string)
        .collect()
}

impl Checker {
    /// Whether a problem has been found at `prefix` or under it (`"gel"`: any `gel.*` key).
    pub fn any_under(&self, prefix: &str) -> bool {
        self.problems
            .iter()
            .any(|q| q.path.first().is_some_and(|k| k == prefix))
    }

    /// Whether no problem has been found so far.
    pub fn is_clean(&self) -> bool {
        self.problems.is_empty()
    }

    pub fn into_problems(self) -> Vec<Problem> {
        self.problems
    }

    pub fn fail(&mut self, path: Vec<String>, message: impl Into<String>) {
        self.problems.push(Problem {
            path,
            message: message.into(),
        });
    }

    pub fn finite(&mut self, path: &[&str], v: f64) -> bool {
        if v.is_finite() {
            true
        } else {
            self.fail(p(path), format!("must be a finite number, got {}", num(v)));
            false
        }
    }

    /// v > 0.
    pub fn positive(&mut self, path: &[&str], v: f64, unit: &str) {
        if self.finite(path, v) && v <= 0.0 {
            self.fail(
                p(path),
                format!("must be > 0{}, got {}", spaced(unit), num(v)),
            );
        }
    }

    /// 0 < v ≤ MAX_LENGTH: a length in mm of something that fits in a tank.
    pub fn length(&mut self, path: &[&str], v: f64) {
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
    pub fn count(&mut self, path: &[&str], n: u32, min: u32, max: u32, what: &str) {
        if n < min || n > max {
            self.fail(
                p(path),
                format!("{what} must be between {min} and {max}, got {n}"),
            );
        }
    }

    /// v ≥ 0.
    pub fn non_negative(&mut self, path: &[&str], v: f64, unit: &str) {
        if self.finite(path, v) && v < 0.0 {
            self.fail(
                p(path),
                format!("must be ≥ 0{}, got {}", spaced(unit), num(v)),
            );
        }
    }

    /// 0 < v ≤ MAX_DURATION, in s.
    pub fn duration(&mut self, path: &[&str], v: f64) {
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

    pub fn within(&mut self, path: &[&str], v: f64, lo: f64, hi: f64, why: &str) {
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
    pub fn at_most(&mut self, path: &[&str], v: f64, hi: f64, unit: &str, why: &str) {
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
    pub fn magnitude_at_most(&mut self, path: &[&str], v: f64, hi: f64, unit: &str, why: &str) {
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
    pub fn vec(&mut self, path: &[&str], v: &[f64]) {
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

/// Every problem with `design`'s values, into `c`.
pub fn check_values(design: &Design, c: &mut Checker) {
    check_name(c, &design.name);
    check_material(c, &design.material);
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
    check_gel(c, &design.gel);
    check_electrodes(c, &design.electrodes);
    check_program(c, design);
    check_environment(c, &design.environment);
    check_simulate(c, design);
    let m = &design.mold;
    c.positive(&["mold.wall"], m.wall, "mm");
    c.positive(&["mold.tool_radius"], m.tool_radius, "mm");
    c.positive(&["mold.surface_resolution"], m.surface_resolution, "mm");
    if let Some(r) = m.printer_resolution {
        c.positive(&["mold.printer_resolution"], r, "mm");
    }
    let views = &design.outputs.views;
    if views.is_empty() {
        c.fail(
            p(&["outputs.views"]),
            "give at least one of \"iso\", \"side\", \"top\" (or set outputs.plots = false)",
        );
    }
    if let Some(k) = (1..views.len()).find(|&k| views[..k].contains(&views[k])) {
        c.fail(
            p(&["outputs", "views", &k.to_string()]),
            "each view once: this one is listed already",
        );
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
    if let Some(max) = m.saturation {
        c.positive(&path("saturation"), max, "");
    }
    if let Some(nu) = m.poisson_ratio {
        use super::material::{LATTICE_POISSON, MAX_POISSON};
        c.within(
            &path("poisson_ratio"),
            nu,
            LATTICE_POISSON,
            MAX_POISSON,
            "the springs alone give 1/4; a volume term cannot reach 1/2 (docs/physics.md §3.2)",
        );
    }
    if let Some(r) = m.desorption_ratio {
        c.within(
            &path("desorption_ratio"),
            r,
            0.0,
            1.0,
            "desorption as fast as adsorption (1) or slower, down to none (0)",
        );
    }
    if let Some(cap) = m.absorption_capacity {
        c.positive(&path("absorption_capacity"), cap, "mC/mm²");
    }
    if let Some(e) = m.reference_modulus {
        c.positive(&path("reference_modulus"), e, "Pa");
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

fn check_gel(c: &mut Checker, gel: &Gel) {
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
    if let Fixture::Clamp(cl) = &gel.fixture {
        c.positive(&["gel.fixture.length"], cl.length, "mm");
    }
    match &gel.placement {
        Placement::Floor(f) => c.vec(&["gel.placement.center"], &f.center),
        Placement::Held(h) => c.vec(&["gel.placement.origin"], &h.origin),
    }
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

/// `program.symbols` and the keys that go with it (docs/physics.md §6.2): a string of 0 and 1,
/// an interval, one magnitude, a uniform field, and no `[[program.step]]` beside it.
pub fn check_symbols(design: &Design, c: &mut Checker) {
    let prog = &design.program;
    let Some(symbols) = &prog.symbols else {
        for (key, set) in [
            ("interval", prog.interval.is_some()),
            ("current_density", prog.current_density.is_some()),
            ("voltage", prog.voltage.is_some()),
        ] {
            if set {
                c.fail(
                    p(&["program", key]),
                    format!("program.{key} goes with program.symbols, which is not set"),
                );
            }
        }
        return;
    };
    let at = |k: &str| p(&["program", k]);
    if symbols.is_empty() {
        c.fail(
            at("symbols"),
            "expected at least one symbol, e.g. \"00001111\"",
        );
    }
    if let Some((k, ch)) = symbols
        .chars()
        .enumerate()
        .find(|(_, ch)| !matches!(ch, '0' | '1'))
    {
        c.fail(
            at("symbols"),
            format!("symbol {} is `{ch}`: expected only 0 and 1", k + 1),
        );
    }
    if symbols.chars().count() > 100_000 {
        c.fail(at("symbols"), "more than 100000 symbols");
    }
    if !prog.step.is_empty() {
        c.fail(
            at("symbols"),
            "give program.symbols or [[program.step]], not both",
        );
    }
    match prog.interval {
        Some(i) => c.duration(&["program", "interval"], i),
        None => c.fail(
            at("symbols"),
            "program.symbols needs program.interval, the seconds per symbol",
        ),
    }
    if !matches!(design.electrodes, Electrodes::Uniform(_)) {
        c.fail(
            at("symbols"),
            "program.symbols drives a uniform field (electrodes.kind = \"uniform\"); on an \
             array or a matrix, write steps with operators",
        );
    }
    match (prog.current_density, prog.voltage) {
        (Some(_), Some(_)) => c.fail(
            at("voltage"),
            "give program.current_density or program.voltage, not both",
        ),
        (None, None) => c.fail(
            at("symbols"),
            "program.symbols needs its magnitude: program.current_density (mA/mm²) or \
             program.voltage (V)",
        ),
        (Some(i), None) => {
            if c.finite(&["program", "current_density"], i) {
                c.magnitude_at_most(
                    &["program", "current_density"],
                    i,
                    MAX_CURRENT_DENSITY,
                    "mA/mm²",
                    "100 times the book's 0.1 mA/mm²",
                );
            }
        }
        (None, Some(v)) => {
            if c.finite(&["program", "voltage"], v) {
                c.magnitude_at_most(&["program", "voltage"], v, MAX_VOLTAGE, "V", VOLTAGE_WHY);
            }
            if let Electrodes::Uniform(UniformElectrodes { gap: None, .. }) = design.electrodes {
                c.fail(
                    at("voltage"),
                    "a voltage needs the plate distance: set electrodes.gap (mm), or give \
                     program.current_density instead",
                );
            }
        }
    }
}

/// A step's operator (docs/physics.md §6.3): alone in the step, on an array or a matrix, at an
/// electrode that exists (or at a gel on the floor), its region inside the layout.
fn check_operator(c: &mut Checker, design: &Design, step: &Step, op: &Operator, path: &str) {
    let key = |k: &str| p(&[path, k]);
    if matches!(design.electrodes, Electrodes::Uniform(_)) {
        c.fail(
            p(&[path]),
            "operators need electrodes of kind \"array\" or \"matrix\"; a uniform field takes \
             current_density or voltage",
        );
        return;
    }
    if !step.voltages.is_empty() || step.default != Level::Volts(0.0) {
        c.fail(
            p(&[path]),
            "give an operator or voltages and default, not both: the operator sets every electrode",
        );
    }
    if c.finite(&[path, "magnitude"], op.magnitude) {
        if op.magnitude <= 0.0 {
            c.fail(
                key("magnitude"),
                format!(
                    "expected E > 0 V (the cathodes go to −E, the anodes to +E), got {}",
                    num(op.magnitude)
                ),
            );
        }
        c.magnitude_at_most(
            &[path, "magnitude"],
            op.magnitude,
            MAX_VOLTAGE,
            "V",
            VOLTAGE_WHY,
        );
    }
    if op.width == Some(0) {
        c.fail(key("width"), "expected a width of at least 1 electrode");
        return;
    }
    if op.at.is_gel() && !matches!(design.gel.placement, Placement::Floor(_)) {
        c.fail(
            key("at"),
            "at = \"gel\" follows a free gel's centre: it needs gel.placement on = \
             \"floor\"; name an electrode instead",
        );
        return;
    }
    let (anchor, clip) = match design.electrodes.place(op, design.gel_plan_center()) {
        Ok(placed) => placed,
        Err((at, e)) => {
            c.fail(key(at), e);
            return;
        }
    };
    if let Err(e) = design.electrodes.operator_potentials(op, anchor, clip) {
        c.fail(p(&[path]), e);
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
        if let Some(op) = &step.operator {
            check_operator(c, design, step, op, &at("operator").join("."));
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
        if let Some(ctl) = &step.controller {
            let key = at("controller").join(".");
            c.vec(&[&key, "goal"], &ctl.goal);
            c.positive(&[&key, "tolerance"], ctl.tolerance, "mm");
            c.count(&[&key, "crossings"], ctl.crossings, 1, 10, "crossings");
            c.positive(&[&key, "lookahead"], ctl.lookahead, "s");
            if step.until.is_some() {
                c.fail(
                    p(&at("until")),
                    "a controller step ends when its goal is reached; remove `until` (or the controller)",
                );
            }
            if step.waveform.is_some() {
                c.fail(
                    p(&at("waveform")),
                    "a controller switches the step's polarity itself; remove the waveform",
                );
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

fn check_simulate(c: &mut Checker, design: &Design) {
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
    if let Some(sc) = &s.scatter {
        for (key, v) in [("thickness", sc.thickness), ("modulus", sc.modulus)] {
            c.within(
                &["simulate", "scatter", key],
                v,
                0.0,
                0.3,
                "relative standard deviation; 0.3 already lets a 3σ cell lose 90 %",
            );
        }
    }
    c.at_most(
        &["simulate.krylov_iterations"],
        s.krylov_iterations as f64,
        64.0,
        "",
        "conjugate-gradient products per Newton iteration; past a few dozen a fresh factorisation is cheaper",
    );
    if let Some(layers) = s.layers.filter(|&l| l < 2) {
        c.fail(
            p(&["simulate.layers"]),
            format!(
                "the body needs at least 2 particle layers through its thickness to bend, got {layers}"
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
}
