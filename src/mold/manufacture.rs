//! Manufacturability checks at mold scale (docs/physics.md §5.2): tool radius against every concave radius
//! of a machined surface, minimum wall thickness, features below a printer's resolution.
//!
//! Which radii are concave, face by face. The mold's material lies outside the gel. Where the
//! gel's face bulges outward (a *ridge* of the wave, offset > 0) the mold has a groove, concave
//! as the cutter sees it: the cutter's ball must fit the ridge arc, so the mold's concave radius
//! is the gel's ridge radius, shrunk. Where the gel's face dips (a *ditch*) the mold has a
//! convex bump, which a ball end mill cuts at any size. This holds for the top face (machined
//! in the upper half, or as an open mold's floor when turned over) and the bottom face alike,
//! because "outward" is measured from the gel on both.
//!
//! Shrinking a circle of radius r by s_a along its axis and s_z through the thickness gives an
//! ellipse with semi-axes A = r/s_a, B = r/s_z; its radius of curvature at angle φ from the
//! apex is (A² cos²φ + B² sin²φ)^{3/2} / (A B), smallest either at the apex (A²/B) or at the end
//! of the arc; with isotropic swelling it is r/s everywhere.
//!
//! In plan view, a cutter inside the pocket cannot follow the outline's *convex* corners (a
//! rectangle's corners, a ray's tip): it leaves a fillet of its own radius there, and a ball end
//! mill also leaves one along the pocket's floor edge. Those are reported as warnings (they
//! round the gel's edges; they do not make the mold unusable), with the radius left behind.

use serde::Serialize;

use super::cavity::Cavity;
use crate::design::Axis;
use crate::geometry::{Faces, ThicknessLaw, WaveProfile};

/// Outcome of one check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    Passed,
    Failed,
    Warning,
}

/// One manufacturability check as reported in `mold.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    pub name: String,
    pub status: Status,
    pub message: String,
    /// The measured value (mm), when one number says it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    /// The limit it is compared with (mm).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub limit: Option<f64>,
    /// Where it fails (mold frame, mm, unless stated).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub locations: Vec<String>,
    /// The largest ball end mill radius that would pass, mm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub largest_tool: Option<f64>,
}

/// Which gel faces a mold kind machines: (face name, profile) for wave faces, and whether the
/// cavity has a milled floor at all.
pub struct Machined<'a> {
    pub faces: Vec<(&'static str, Option<&'a WaveProfile>)>,
    pub pocket: bool,
}

/// Smallest radius of curvature of a circular arc of radius `r` and half-width `w` along its
/// axis, after shrinking by `sa` along the axis and `sz` through the thickness.
pub fn shrunk_arc_radius(r: f64, w: f64, sa: f64, sz: f64) -> f64 {
    let (a, b) = (r / sa, r / sz);
    let phi = (w / r).clamp(0.0, 1.0).asin();
    let at = |p: f64| (a * a * p.cos().powi(2) + b * b * p.sin().powi(2)).powf(1.5) / (a * b);
    at(0.0).min(at(phi))
}

fn axis_scale(axis: Axis, s: [f64; 3]) -> f64 {
    if axis == Axis::Y { s[1] } else { s[0] }
}

/// Concave radius checks for the machined faces.
pub fn tool_checks(cav: &Cavity, machined: &Machined, tool: f64) -> Vec<Check> {
    let s = cav.swelling;
    let mut out = Vec::new();
    for (face, profile) in &machined.faces {
        let name = format!("tool_radius.{face}_face");
        match profile {
            Some(p) => {
                let (wr, _) = p.arc_half_widths();
                let sa = axis_scale(p.axis, s);
                let r = shrunk_arc_radius(p.ridge_radius, wr, sa, s[2]);
                let axis = if p.axis == Axis::Y { "y" } else { "x" };
                let ridges: Vec<String> = (0..=((cav_span(cav, p.axis) / p.period).round()
                    as usize))
                    .map(|k| format!("{axis} = {:.3}", p.start + k as f64 * p.period))
                    .collect();
                let passed = r >= tool;
                out.push(Check {
                    name,
                    status: if passed {
                        Status::Passed
                    } else {
                        Status::Failed
                    },
                    message: format!(
                        "the gel's {face}-face ridges (radius {} mm swollen) are the mold's \
                         ditches: concave radius {r:.3} mm at mold scale {} the {tool} mm tool; \
                         its ditches (radius {} mm) are convex bumps in the mold, cut by any ball",
                        p.ridge_radius,
                        if passed { "fits" } else { "is smaller than" },
                        p.ditch_radius
                    ),
                    value: Some(r),
                    limit: Some(tool),
                    locations: if passed {
                        Vec::new()
                    } else {
                        ridges
                            .into_iter()
                            .map(|r| {
                                format!("ridge tops of the gel's {face} face at {r} mm (gel frame)")
                            })
                            .collect()
                    },
                    largest_tool: Some(r),
                });
            }
            None => {
                let kinks = table_kinks(cav);
                out.push(Check {
                    name,
                    status: if kinks.is_empty() {
                        Status::Passed
                    } else {
                        Status::Warning
                    },
                    message: if kinks.is_empty() {
                        format!("the gel's {face} face has no concave radius to machine")
                    } else {
                        format!(
                            "the thickness table has slope breaks; where the face bends outward \
                             the mold has a sharp inside edge that a {tool} mm ball rounds"
                        )
                    },
                    value: None,
                    limit: Some(tool),
                    locations: kinks,
                    largest_tool: None,
                });
            }
        }
    }
    // Plan-view corners of the pocket (or the spacer's cut-out).
    let corners = convex_corners(cav, tool);
    let min_r = corners.iter().map(|c| c.1).fold(f64::INFINITY, f64::min);
    if corners.is_empty() {
        out.push(Check {
            name: "tool_radius.outline_corners".into(),
            status: Status::Passed,
            message: format!(
                "the outline has no convex corner sharper than the {tool} mm tool radius"
            ),
            value: None,
            limit: Some(tool),
            locations: Vec::new(),
            largest_tool: None,
        });
    } else {
        out.push(Check {
            name: "tool_radius.outline_corners".into(),
            status: Status::Warning,
            message: format!(
                "{} convex corners of the outline are sharper than the tool: a {tool} mm cutter \
                 leaves a {tool} mm fillet in each (the gel's corners come out rounded by \
                 {:.3} mm); cut them after casting if they must be sharp",
                corners.len(),
                tool * s[0].max(s[1])
            ),
            value: Some(min_r),
            limit: Some(tool),
            locations: corners
                .iter()
                .take(8)
                .map(|(p, r)| format!("({:.3}, {:.3}), radius {r:.3}", p[0], p[1]))
                .collect(),
            largest_tool: Some(min_r),
        });
    }
    if machined.pocket {
        out.push(Check {
            name: "tool_radius.floor_edge".into(),
            status: Status::Warning,
            message: format!(
                "a {tool} mm ball end mill leaves a {tool} mm fillet where the cavity's floor \
                 meets its wall, rounding the gel's edges by about {:.3} mm; use a flat end mill \
                 for the walls or cut the outline after casting",
                tool * s[2]
            ),
            value: Some(0.0),
            limit: Some(tool),
            locations: vec!["all along the cavity outline".into()],
            largest_tool: None,
        });
    }
    out
}

fn cav_span(cav: &Cavity, axis: Axis) -> f64 {
    let (lo, hi) = cav.shape.bounds();
    if axis == Axis::Y {
        hi[1] - lo[1]
    } else {
        hi[0] - lo[0]
    }
}

/// Slope breaks of a thickness table, as locations (gel frame).
fn table_kinks(cav: &Cavity) -> Vec<String> {
    match &cav.shape.faces {
        Faces::Symmetric(ThicknessLaw::Table { axis, points }) if points.len() > 2 => points
            .windows(3)
            .filter_map(|w| {
                let s1 = (w[1][1] - w[0][1]) / (w[1][0] - w[0][0]);
                let s2 = (w[2][1] - w[1][1]) / (w[2][0] - w[1][0]);
                // Thickness slope decreasing: both faces bend outward there.
                (s2 < s1 - 1e-12).then(|| format!("{axis:?} = {} mm (gel frame)", w[1][0]))
            })
            .collect(),
        _ => Vec::new(),
    }
}

/// Convex vertices of the outline (inside corners for a cutter in the pocket) whose local
/// radius is below `tool`: sharp corners (turning more than 20°) have radius 0; gentle ones,
/// facets of a curve, the edge length over the turning angle.
fn convex_corners(cav: &Cavity, tool: f64) -> Vec<([f64; 2], f64)> {
    let mut out = Vec::new();
    for r in &cav.rings {
        let n = r.len();
        // Which side of this ring is inside: probe just left of the first edge's middle.
        let (a, b) = (r[0], r[1]);
        let d = [b[0] - a[0], b[1] - a[1]];
        let len = d[0].hypot(d[1]).max(1e-12);
        let eps = (1e-4 * len).max(1e-7);
        let probe = [
            0.5 * (a[0] + b[0]) - eps * d[1] / len,
            0.5 * (a[1] + b[1]) + eps * d[0] / len,
        ];
        let left = if cav.contains(probe) { 1.0 } else { -1.0 };
        for k in 0..n {
            let p = r[(k + n - 1) % n];
            let q = r[k];
            let nx = r[(k + 1) % n];
            let e1 = [q[0] - p[0], q[1] - p[1]];
            let e2 = [nx[0] - q[0], nx[1] - q[1]];
            let cr = e1[0] * e2[1] - e1[1] * e2[0];
            let dt = e1[0] * e2[0] + e1[1] * e2[1];
            let turn = cr.atan2(dt) * left;
            if turn <= 1e-9 {
                continue;
            }
            let radius = if turn > 20f64.to_radians() {
                0.0
            } else {
                0.5 * (e1[0].hypot(e1[1]) + e2[0].hypot(e2[1])) / turn
            };
            if radius < tool {
                out.push((q, radius));
            }
        }
    }
    out
}

/// The thinnest wall against `min_wall`.
pub fn wall_check(walls: &[(String, f64)], min_wall: f64) -> Check {
    let thinnest = walls.iter().map(|w| w.1).fold(f64::INFINITY, f64::min);
    let failing: Vec<String> = walls
        .iter()
        .filter(|w| w.1 < min_wall)
        .map(|(what, t)| format!("{what}: {t:.3} mm"))
        .collect();
    Check {
        name: "wall.min_thickness".into(),
        status: if failing.is_empty() {
            Status::Passed
        } else {
            Status::Failed
        },
        message: if failing.is_empty() {
            format!("thinnest wall {thinnest:.3} mm ≥ {min_wall} mm")
        } else {
            format!(
                "{} walls thinner than {min_wall} mm; thicken mold.wall",
                failing.len()
            )
        },
        value: Some(thinnest),
        limit: Some(min_wall),
        locations: failing,
        largest_tool: None,
    }
}

/// Features smaller than a printer resolves.
pub fn printer_check(features: &[(String, f64)], resolution: f64) -> Check {
    let smallest = features.iter().map(|f| f.1).fold(f64::INFINITY, f64::min);
    let failing: Vec<String> = features
        .iter()
        .filter(|f| f.1 < resolution)
        .map(|(what, s)| format!("{what}: {s:.3} mm"))
        .collect();
    Check {
        name: "printer.resolution".into(),
        status: if failing.is_empty() {
            Status::Passed
        } else {
            Status::Failed
        },
        message: if failing.is_empty() {
            format!("smallest feature {smallest:.3} mm ≥ printer resolution {resolution} mm")
        } else {
            format!(
                "{} features smaller than the printer resolution {resolution} mm",
                failing.len()
            )
        },
        value: Some(smallest),
        limit: Some(resolution),
        locations: failing,
        largest_tool: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isotropic_shrink_divides_the_radius() {
        // A circle stays a circle: radius r/s everywhere (analytic).
        let r = shrunk_arc_radius(2.1, 1.0, 1.4, 1.4);
        assert!((r - 1.5).abs() < 1e-12, "{r}");
    }

    #[test]
    fn anisotropic_shrink_takes_the_smaller_end() {
        // Thickness shrinks more (sz > sa): A = r/sa > B = r/sz; apex radius A²/B.
        let (r, sa, sz): (f64, f64, f64) = (1.0, 1.0, 2.0);
        let apex = (r / sa).powi(2) / (r / sz);
        assert!((shrunk_arc_radius(r, 0.0, sa, sz) - apex).abs() < 1e-12);
        // Full quarter arc: the end has radius B²/A, the smaller.
        let end = (r / sz).powi(2) / (r / sa);
        assert!((shrunk_arc_radius(r, 1.0, sa, sz) - end).abs() < 1e-12);
    }
}
