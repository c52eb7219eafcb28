//! The mold parts around a cavity: the open block, the two halves of a two-part mold with pins,
//! pour channel and vent, and the spacer frame for flat plates cast between glass plates.
//!
//! All parts are in assembly coordinates (mold frame: the cavity's plan in x, y; z up, the gel's
//! mid plane at z = 0), so a viewer shows them fitted together. Every part carries the
//! orientation mark: an L engraved in the frame band of its outer face whose long leg (with the
//! arrowhead) points along the gel's +x and whose short leg points along the gel's +y. Seen from
//! the gel's top side the legs turn counter-clockwise from long to short, from its bottom side
//! clockwise — a chirality that survives turning the gel over, so it tells the faces apart. Three pins at three corners make the halves fit one way only.

use super::MoldError;
use super::cavity::Cavity;
use super::mesh::{Mesh, MeshBuilder};
use super::planar::{Planar, PlanarBuilder, circle, rectangle};

/// Group bits of the region triangulation.
const REGION: u8 = 1;
const FEATURE: u8 = 2;
/// Group bits of flat faces: the outer rectangle and everything cut out of it.
const OUTER: u8 = 1;
const HOLE: u8 = 2;

/// Depth of the engraved mark, mm (mold scale).
pub const MARK_DEPTH: f64 = 0.3;
/// Segments of the circles approximating pins, holes and channels.
const CIRCLE_SEGMENTS: usize = 24;

/// The sizes that decide a part's features, mm at mold scale.
#[derive(Debug, Clone)]
pub struct Features {
    pub wall: f64,
    pub min_wall: f64,
    /// Pin-to-hole clearance (radial).
    pub clearance: f64,
}

/// One built solid before checks.
#[derive(Debug, Clone)]
pub struct Solid {
    pub name: &'static str,
    pub role: String,
    pub mesh: Mesh,
}

/// What a mold kind builds, and the measurements the checks need.
#[derive(Debug, Clone)]
pub struct Built {
    pub parts: Vec<Solid>,
    pub cavity: Mesh,
    /// (what, thickness mm) for every wall the wall check looks at.
    pub walls: Vec<(String, f64)>,
    /// (what, size mm) of small features for the printer check.
    pub features: Vec<(String, f64)>,
    /// Thinnest and thickest point of the cavity, mm.
    pub cavity_thickness: (f64, f64),
    pub block_min: [f64; 3],
    pub block_max: [f64; 3],
}

/// The region's triangulation with `features` (pour and vent footprints) as inner loops.
fn region_planar(cav: &Cavity, features: &[Vec<[f64; 2]>]) -> Result<Planar, MoldError> {
    let loops = cav.loops();
    let mut avoid = loops.clone();
    avoid.extend(features.iter().cloned());
    let lattice = cav.lattice(&avoid);
    let mut b = PlanarBuilder::new();
    for l in &loops {
        b.closed_loop(l, REGION);
    }
    for f in features {
        b.closed_loop(f, FEATURE);
    }
    if cav.breaks.iter().any(|b| !b.is_empty()) {
        let mut on: Vec<[f64; 2]> = loops.iter().flatten().copied().collect();
        on.extend(lattice.iter().copied());
        // Group 0: a constraint that separates nothing, it only keeps the edge.
        for [a, c] in cav.break_segments(&on, features) {
            b.edge(a, c, 0);
        }
    }
    for p in lattice {
        b.point(p);
    }
    b.build()
}

/// A flat face: the rectangle minus the cavity outline (`region_edges` of `region`) and `holes`.
fn flat_face(
    min: [f64; 2],
    max: [f64; 2],
    region: Option<(&Planar, &[[u32; 2]])>,
    holes: &[&[[f64; 2]]],
) -> Result<Planar, MoldError> {
    let mut b = PlanarBuilder::new();
    b.closed_loop(&rectangle(min, max), OUTER);
    if let Some((p, edges)) = region {
        for e in edges {
            b.edge(p.point(e[0]), p.point(e[1]), HOLE);
        }
    }
    for h in holes {
        b.closed_loop(h, HOLE);
    }
    b.build()
}

fn polygon_face(pts: &[[f64; 2]]) -> Result<Planar, MoldError> {
    let mut b = PlanarBuilder::new();
    b.closed_loop(pts, OUTER);
    b.build()
}

/// The L mark in the frame band at the block's (−x) side, legs along gel +x and gel +y.
fn mark(cav: &Cavity, min: [f64; 2], max: [f64; 2], band: f64) -> Vec<[f64; 2]> {
    let w = (band / 6.0).clamp(0.3, 1.0);
    let (hw, hl) = (2.0 * w, 2.0 * w);
    let lx = 0.5 * (max[0] - min[0]);
    let ly = 0.3 * (max[1] - min[1]);
    let ey = if cav.flipped { -1.0 } else { 1.0 };
    let corner = [
        min[0] + 0.5 * band - 0.5 * w,
        if cav.flipped {
            max[1] - 0.5 * band + 0.5 * w
        } else {
            min[1] + 0.5 * band - 0.5 * w
        },
    ];
    let uv = [
        [0.0, 0.0],
        [lx - hl, 0.0],
        [lx - hl, 0.5 * w - 0.5 * hw],
        [lx, 0.5 * w],
        [lx - hl, 0.5 * w + 0.5 * hw],
        [lx - hl, w],
        [w, w],
        [w, ly],
        [0.0, ly],
    ];
    uv.iter()
        .map(|[u, v]| [corner[0] + u, corner[1] + ey * v])
        .collect()
}

/// Leg width of the mark for a frame band.
pub fn mark_width(band: f64) -> f64 {
    (band / 6.0).clamp(0.3, 1.0)
}

fn extremes(cav: &Cavity, p: &Planar) -> (f64, f64, f64, f64, (f64, f64)) {
    let (mut bmin, mut bmax, mut tmin, mut tmax) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    let (mut hmin, mut hmax) = (f64::INFINITY, f64::NEG_INFINITY);
    // Every point of the region triangulation is on the outline or inside it.
    for q in &p.points {
        let (b, t) = (cav.bottom(q[0], q[1]), cav.top(q[0], q[1]));
        bmin = bmin.min(b);
        bmax = bmax.max(b);
        tmin = tmin.min(t);
        tmax = tmax.max(t);
        hmin = hmin.min(t - b);
        hmax = hmax.max(t - b);
    }
    (bmin, bmax, tmin, tmax, (hmin, hmax))
}

fn cavity_mesh(cav: &Cavity, p: &Planar, edges: &[[u32; 2]]) -> Mesh {
    let inside = |g: u8| g & REGION != 0;
    let mut m = MeshBuilder::new();
    m.face(p, inside, |x, y| cav.bottom(x, y), false);
    m.face(p, inside, |x, y| cav.top(x, y), true);
    m.walls(
        p,
        edges,
        |x, y| cav.bottom(x, y),
        |x, y| cav.top(x, y),
        true,
    );
    m.finish()
}

/// Block outline in plan: the cavity's bounds grown by the wall.
fn block(cav: &Cavity, wall: f64) -> ([f64; 2], [f64; 2]) {
    (
        [cav.min[0] - wall, cav.min[1] - wall],
        [cav.max[0] + wall, cav.max[1] + wall],
    )
}

fn frame_wall(cav: &Cavity, min: [f64; 2], max: [f64; 2]) -> f64 {
    cav.rings
        .iter()
        .flatten()
        .map(|p| {
            (p[0] - min[0])
                .min(max[0] - p[0])
                .min(p[1] - min[1])
                .min(max[1] - p[1])
        })
        .fold(f64::INFINITY, f64::min)
}

/// A pocket with an engraved mark: adds the face with the mark cut out, the mark's floor at
/// `z_floor` and its walls. `up`: the face's normal is +z.
fn marked_face(
    m: &mut MeshBuilder,
    face: &Planar,
    mark_face: &Planar,
    z: f64,
    z_floor: f64,
    up: bool,
) {
    m.face(face, |g| g == OUTER, |_, _| z, up);
    m.face(mark_face, |g| g == OUTER, |_, _| z_floor, up);
    let edges = mark_face.boundary(|g| g == OUTER);
    let (lo, hi) = if z_floor < z {
        (z_floor, z)
    } else {
        (z, z_floor)
    };
    m.walls(mark_face, &edges, |_, _| lo, |_, _| hi, false);
}

/// Open mold: a block whose top is the gel's flat face, the other face machined as the floor.
pub fn open(cav: &Cavity, f: &Features) -> Result<Built, MoldError> {
    let region = region_planar(cav, &[])?;
    let edges = region.boundary(|g| g & REGION != 0);
    let (bmin, _, _, tmax, thick) = extremes(cav, &region);
    let ztop = tmax;
    let zlo = bmin - f.wall;
    let (min, max) = block(cav, f.wall);
    let l = mark(cav, min, max, f.wall);
    let top = flat_face(min, max, Some((&region, &edges)), &[&l])?;
    let mark_face = polygon_face(&l)?;
    let bottom = flat_face(min, max, None, &[])?;
    let mut m = MeshBuilder::new();
    marked_face(&mut m, &top, &mark_face, ztop, ztop - MARK_DEPTH, true);
    m.face(&bottom, |g| g == OUTER, |_, _| zlo, false);
    m.loop_walls(&rectangle(min, max), |_, _| zlo, |_, _| ztop, true);
    m.walls(&region, &edges, |x, y| cav.bottom(x, y), |_, _| ztop, false);
    m.face(&region, |g| g & REGION != 0, |x, y| cav.bottom(x, y), true);
    let walls = vec![
        (
            "frame (cavity to block side)".into(),
            frame_wall(cav, min, max),
        ),
        ("floor (under the cavity)".into(), bmin - zlo),
    ];
    let features = vec![
        ("mark depth".into(), MARK_DEPTH),
        ("mark leg width".into(), mark_width(f.wall)),
    ];
    Ok(Built {
        parts: vec![Solid {
            name: "open",
            role: if cav.flipped {
                "open block; the gel lies top face down (turned over about x): the floor carries \
                 the gel's top face, the pour surface is its flat bottom face"
                    .into()
            } else {
                "open block: the floor carries the gel's bottom face, the pour surface is its flat \
                 top face"
                    .into()
            },
            mesh: m.finish(),
        }],
        cavity: cavity_mesh(cav, &region, &edges),
        walls,
        features,
        cavity_thickness: thick,
        block_min: [min[0], min[1], zlo],
        block_max: [max[0], max[1], ztop],
    })
}

/// Spacer frame: a sheet as thick as the cast plate with the outline cut out (and the mark cut
/// through), to be clamped between glass plates.
pub fn spacer(cav: &Cavity, f: &Features) -> Result<Built, MoldError> {
    let region = region_planar(cav, &[])?;
    let edges = region.boundary(|g| g & REGION != 0);
    let (bmin, _, _, tmax, thick) = extremes(cav, &region);
    let (min, max) = block(cav, f.wall);
    let l = mark(cav, min, max, f.wall);
    let sheet = flat_face(min, max, Some((&region, &edges)), &[&l])?;
    let mark_face = polygon_face(&l)?;
    let mark_edges = mark_face.boundary(|g| g == OUTER);
    let (zb, zt) = (
        |x: f64, y: f64| cav.bottom(x, y),
        |x: f64, y: f64| cav.top(x, y),
    );
    let mut m = MeshBuilder::new();
    m.face(&sheet, |g| g == OUTER, zt, true);
    m.face(&sheet, |g| g == OUTER, zb, false);
    m.loop_walls(&rectangle(min, max), zb, zt, true);
    m.walls(&region, &edges, zb, zt, false);
    m.walls(&mark_face, &mark_edges, zb, zt, false);
    Ok(Built {
        parts: vec![Solid {
            name: "spacer",
            role: "spacer sheet: clamp between two glass plates and fill the cut-out".into(),
            mesh: m.finish(),
        }],
        cavity: cavity_mesh(cav, &region, &edges),
        walls: vec![(
            "frame (cut-out to sheet edge)".into(),
            frame_wall(cav, min, max),
        )],
        features: vec![("mark leg width".into(), mark_width(f.wall))],
        cavity_thickness: thick,
        block_min: [min[0], min[1], bmin],
        block_max: [max[0], max[1], tmax],
    })
}

/// Radii of the pour channel and the vent, mm at mold scale, before fitting them to the cavity.
const POUR_RADIUS: f64 = 0.75;
const VENT_RADIUS: f64 = 0.4;
/// Material kept between a channel and the cavity outline.
const CHANNEL_MARGIN: f64 = 0.2;

/// Where the pour channel and the vent go: the pour at the outline's deepest point, the vent at
/// the point with room for it farthest from the pour (air escapes last from there).
fn channels(cav: &Cavity) -> Result<([f64; 2], f64, [f64; 2], f64), MoldError> {
    let (deep, depth) = cav.deepest();
    let pour_r = POUR_RADIUS.min(0.6 * (depth - CHANNEL_MARGIN));
    if pour_r < 0.1 {
        return Err(MoldError::design(
            "mold.kind",
            format!(
                "the cavity is too narrow for a two-part mold's pour channel: its widest spot is \
                 {:.2} mm across at mold scale; set mold.kind = \"open\" or \"spacer\"",
                2.0 * depth
            ),
        ));
    }
    let vent_r = VENT_RADIUS.min(pour_r);
    let span = (cav.max[0] - cav.min[0]).max(cav.max[1] - cav.min[1]);
    let h = (span / 200.0).clamp(0.02, 0.1).max(span / 1000.0);
    let nx = ((cav.max[0] - cav.min[0]) / h).ceil() as usize;
    let ny = ((cav.max[1] - cav.min[1]) / h).ceil() as usize;
    let mut best: Option<([f64; 2], f64)> = None;
    for i in 0..=nx {
        for j in 0..=ny {
            let p = [cav.min[0] + i as f64 * h, cav.min[1] + j as f64 * h];
            let far = (p[0] - deep[0]).hypot(p[1] - deep[1]);
            if far < pour_r + vent_r + CHANNEL_MARGIN || best.is_some_and(|b| far <= b.1) {
                continue;
            }
            if cav.contains(p) && cav.distance_to_outline(p) >= vent_r + CHANNEL_MARGIN {
                best = Some((p, far));
            }
        }
    }
    let (vent, _) = best.ok_or_else(|| {
        MoldError::design(
            "mold.kind",
            "the cavity has no room for a two-part mold's vent beside the pour channel; set \
             mold.kind = \"open\" or \"spacer\"",
        )
    })?;
    Ok((deep, pour_r, vent, vent_r))
}

/// Two-part mold: the lower half carries the gel's bottom face, the upper half its top face,
/// parted at a plane between them; pins on the upper half fit holes in the lower one; the pour
/// channel and the vent run up through the upper half.
/// What a two-part mold needs before any solid is built: room for the pour channel and the
/// vent, the region triangulated around them, and a flat parting plane between the faces. Each
/// failure is the design's (`mold.kind`), so design validation asks for this too.
pub struct TwoPartLayout {
    pour: [f64; 2],
    pour_r: f64,
    vent: [f64; 2],
    vent_r: f64,
    pour_loop: Vec<[f64; 2]>,
    vent_loop: Vec<[f64; 2]>,
    region: Planar,
    /// Lowest bottom, highest bottom, lowest top, highest top, (thinnest, thickest).
    extremes: (f64, f64, f64, f64, (f64, f64)),
    /// Height of the parting plane.
    zp: f64,
}

pub fn two_part_layout(cav: &Cavity) -> Result<TwoPartLayout, MoldError> {
    let (pour, pour_r, vent, vent_r) = channels(cav)?;
    let pour_loop = circle(pour, pour_r, CIRCLE_SEGMENTS);
    let vent_loop = circle(vent, vent_r, CIRCLE_SEGMENTS);
    let region = region_planar(cav, &[pour_loop.clone(), vent_loop.clone()])?;
    let extremes = extremes(cav, &region);
    let (_, bmax, tmin, _, _) = extremes;
    let zp = if bmax < 0.0 && tmin > 0.0 {
        0.0
    } else if bmax < tmin {
        0.5 * (bmax + tmin)
    } else {
        return Err(MoldError::design(
            "mold.kind",
            format!(
                "no flat parting plane fits between the faces (bottom reaches {bmax:.3} mm, top \
                 comes down to {tmin:.3} mm at mold scale); a two-part mold needs one: make the \
                 faces' ridges and ditches shallower"
            ),
        ));
    };
    Ok(TwoPartLayout {
        pour,
        pour_r,
        vent,
        vent_r,
        pour_loop,
        vent_loop,
        region,
        extremes,
        zp,
    })
}

pub fn two_part(cav: &Cavity, f: &Features, layout: TwoPartLayout) -> Result<Built, MoldError> {
    let TwoPartLayout {
        pour,
        pour_r,
        vent,
        vent_r,
        pour_loop,
        vent_loop,
        region,
        extremes: (bmin, _, _, tmax, thick),
        zp,
    } = layout;
    let cavity_sel = |g: u8| g & REGION != 0;
    let edges = region.boundary(cavity_sel);
    let channel_edges = region.boundary(|g| g == REGION | FEATURE);
    let (zlo, zhi) = (bmin - f.wall, tmax + f.wall);
    let (min, max) = block(cav, f.wall);
    let band = f.wall;
    let hole_r = (0.5 * band - f.min_wall).clamp(0.3, 1.0);
    let pin_r = hole_r - f.clearance;
    let pin_h = (0.4 * (zp - zlo)).min(1.0);
    let hole_d = pin_h + 0.2;
    let pins: Vec<[f64; 2]> = vec![
        [min[0] + 0.5 * band, min[1] + 0.5 * band],
        [max[0] - 0.5 * band, min[1] + 0.5 * band],
        [min[0] + 0.5 * band, max[1] - 0.5 * band],
    ];
    let hole_loops: Vec<Vec<[f64; 2]>> = pins
        .iter()
        .map(|c| circle(*c, hole_r, CIRCLE_SEGMENTS))
        .collect();
    let pin_loops: Vec<Vec<[f64; 2]>> = pins
        .iter()
        .map(|c| circle(*c, pin_r, CIRCLE_SEGMENTS))
        .collect();
    let l = mark(cav, min, max, band);
    let mark_face = polygon_face(&l)?;
    let rect = rectangle(min, max);
    let (zb, zt) = (
        |x: f64, y: f64| cav.bottom(x, y),
        |x: f64, y: f64| cav.top(x, y),
    );

    // Lower half.
    let mut lower = MeshBuilder::new();
    let bottom = flat_face(min, max, None, &[&l])?;
    marked_face(
        &mut lower,
        &bottom,
        &mark_face,
        zlo,
        zlo + MARK_DEPTH,
        false,
    );
    lower.loop_walls(&rect, |_, _| zlo, |_, _| zp, true);
    let holes: Vec<&[[f64; 2]]> = hole_loops.iter().map(|h| h.as_slice()).collect();
    let parting_low = flat_face(min, max, Some((&region, &edges)), &holes)?;
    lower.face(&parting_low, |g| g == OUTER, |_, _| zp, true);
    for h in &hole_loops {
        let floor = polygon_face(h)?;
        lower.face(&floor, |g| g == OUTER, |_, _| zp - hole_d, true);
        lower.loop_walls(h, |_, _| zp - hole_d, |_, _| zp, false);
    }
    lower.walls(&region, &edges, zb, |_, _| zp, false);
    lower.face(&region, cavity_sel, zb, true);

    // Upper half.
    let mut upper = MeshBuilder::new();
    let top = flat_face(min, max, None, &[&pour_loop, &vent_loop, &l])?;
    marked_face(&mut upper, &top, &mark_face, zhi, zhi - MARK_DEPTH, true);
    upper.loop_walls(&rect, |_, _| zp, |_, _| zhi, true);
    let pin_holes: Vec<&[[f64; 2]]> = pin_loops.iter().map(|h| h.as_slice()).collect();
    let parting_up = flat_face(min, max, Some((&region, &edges)), &pin_holes)?;
    upper.face(&parting_up, |g| g == OUTER, |_, _| zp, false);
    for p in &pin_loops {
        let cap = polygon_face(p)?;
        upper.face(&cap, |g| g == OUTER, |_, _| zp - pin_h, false);
        upper.loop_walls(p, |_, _| zp - pin_h, |_, _| zp, true);
    }
    upper.walls(&region, &edges, |_, _| zp, zt, false);
    upper.face(&region, |g| g == REGION, zt, false);
    upper.walls(&region, &channel_edges, zt, |_, _| zhi, false);

    let frame = frame_wall(cav, min, max);
    let pin_to_cavity = pins
        .iter()
        .map(|c| cav.distance_to_outline(*c) - hole_r)
        .fold(f64::INFINITY, f64::min);
    let walls = vec![
        ("frame (cavity to block side)".into(), frame),
        (
            "floor of the lower half (under the cavity)".into(),
            bmin - zlo,
        ),
        (
            "roof of the upper half (over the cavity)".into(),
            zhi - tmax,
        ),
        ("pin hole to block side".into(), 0.5 * band - hole_r),
        ("pin hole to cavity".into(), pin_to_cavity),
        (
            "under the pin holes (to the engraved mark)".into(),
            zp - hole_d - (zlo + MARK_DEPTH),
        ),
    ];
    let features = vec![
        ("mark depth".into(), MARK_DEPTH),
        ("mark leg width".into(), mark_width(band)),
        ("pin clearance".into(), f.clearance),
        ("vent diameter".into(), 2.0 * vent_r),
        ("pour channel diameter".into(), 2.0 * pour_r),
    ];
    Ok(Built {
        parts: vec![
            Solid {
                name: "lower",
                role: format!(
                    "lower half: carries the gel's bottom face; parting plane z = {zp} mm; \
                     3 pin holes {:.2} mm across, {hole_d:.2} mm deep",
                    2.0 * hole_r
                ),
                mesh: lower.finish(),
            },
            Solid {
                name: "upper",
                role: format!(
                    "upper half: carries the gel's top face; 3 pins {:.2} mm across, {pin_h:.2} \
                     mm long; pour channel {:.2} mm at ({:.2}, {:.2}), vent {:.2} mm at ({:.2}, \
                     {:.2}) (mold frame)",
                    2.0 * pin_r,
                    2.0 * pour_r,
                    pour[0],
                    pour[1],
                    2.0 * vent_r,
                    vent[0],
                    vent[1]
                ),
                mesh: upper.finish(),
            },
        ],
        cavity: cavity_mesh(cav, &region, &edges),
        walls,
        features,
        cavity_thickness: thick,
        block_min: [min[0], min[1], zlo],
        block_max: [max[0], max[1], zhi],
    })
}
