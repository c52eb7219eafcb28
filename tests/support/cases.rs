#![allow(dead_code)]
//! The validation case the field's tests, examples and benches share (docs/VALIDATION.md):
//! the book's 4 × 4 matrix (docs/physics.md §4.1: 10 mm squares, 5 mm gaps, 0.2 mm plates) with its
//! checkerboard ±10 V, the gel points of the 3-D convergence tables, and the measure those
//! tables compare current densities by.

use nalgebra::{Point3, Vector3};

use gelcad::field::FieldSolver;
use gelcad::field::layout::{Electrode, Layout, Plate, Potential};
use gelcad::field::reference::{BoxElectrode, Class, Panel, classify, graded_axis};

/// The 4 × 4 matrix in the plane z = `height`, E_ij by row i from north (+y) and column j
/// from west (−x), centred on the origin (15 mm pitch).
pub fn matrix_4x4(height: f64) -> Layout {
    let mut els = Vec::new();
    for r in 0..4 {
        for c in 0..4 {
            let (x, y) = (-22.5 + 15.0 * c as f64, 22.5 - 15.0 * r as f64);
            els.push(Electrode::plate(
                format!("E{}{}", r + 1, c + 1),
                Plate::axis_aligned(Point3::new(x, y, height), [10.0, 10.0], 2),
            ));
        }
    }
    Layout::new(els)
}

/// The checkerboard on [`matrix_4x4`], volts in its electrode order: E11 = +10 V.
pub fn checkerboard_volts() -> Vec<f64> {
    (0..16)
        .map(|i| {
            if (i / 4 + i % 4) % 2 == 0 {
                10.0
            } else {
                -10.0
            }
        })
        .collect()
}

/// [`checkerboard_volts`] as a voltage pattern.
pub fn checkerboard() -> Vec<Potential> {
    checkerboard_volts()
        .into_iter()
        .map(Potential::Fixed)
        .collect()
}

/// The gel points of the convergence tables: 21 × 21 over ±35 mm on the floor (z = 0) and
/// the same 5 mm below the plates of a matrix at 15 mm (z = 10 mm).
pub fn gel_points() -> (Vec<Point3<f64>>, Vec<Point3<f64>>) {
    (0..21)
        .flat_map(|ix| {
            (0..21).map(move |iy| {
                let (x, y) = (-35.0 + 3.5 * ix as f64, -35.0 + 3.5 * iy as f64);
                (Point3::new(x, y, 0.0), Point3::new(x, y, 10.0))
            })
        })
        .unzip()
}

/// max |a − b| / max |b|: how far current densities `a` are from the reference `b`.
pub fn max_relative_difference(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    let scale = b.iter().map(|v| v.norm()).fold(0.0, f64::max);
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max)
        / scale
}

/// Points on the surface of an axis-aligned plate normal to z (centre `c`, half extents
/// `half`) where its boundary condition is checked, with their class: along each in-plane
/// axis the cuts of the converged reference's mesh (`cells` per half side, power 4) and the
/// quarters between them, over the upper face and over both rims at five heights. They are
/// never the macro basis's fit points (Gauss points) nor, except the cuts' midpoints, the
/// isolated mesh's collocation points.
pub fn plate_surface_points(
    c: Point3<f64>,
    half: [f64; 3],
    cells: usize,
) -> Vec<(Point3<f64>, Class)> {
    let cuts = |h: f64| -> Vec<f64> {
        let g = graded_axis(h, cells, 4.0);
        let mut along: Vec<f64> = g
            .windows(2)
            .flat_map(|w| (0..4).map(move |k| w[0] + (w[1] - w[0]) * k as f64 / 4.0))
            .collect();
        along.push(h);
        along
    };
    let (xs, ys) = (cuts(half[0]), cuts(half[1]));
    let b = BoxElectrode { center: c, half };
    let face = Panel {
        center: c,
        normal: 2,
        half: [half[0], half[1]],
        electrode: 0,
    };
    let rim = Panel {
        center: c,
        normal: 0,
        half: [half[1], half[2]],
        electrode: 0,
    };
    let zs = [-1.0, -0.5, 0.0, 0.5, 1.0].map(|f| f * half[2]);
    let mut out = Vec::new();
    for &x in &xs {
        for &y in &ys {
            out.push(c + Vector3::new(x, y, half[2]));
        }
    }
    let face_points = out.len();
    for &z in &zs {
        for s in [-1.0, 1.0] {
            out.extend(ys.iter().map(|&y| c + Vector3::new(s * half[0], y, z)));
            out.extend(xs.iter().map(|&x| c + Vector3::new(x, s * half[1], z)));
        }
    }
    out.into_iter()
        .enumerate()
        .map(|(i, p)| {
            let on = if i < face_points { &face } else { &rim };
            (p, classify(&b, on, &p))
        })
        .collect()
}

/// Worst |φ − V| / `scale` by class (face interior / edge lines / rims / plate corners) at the
/// [`plate_surface_points`] (N = 12 cuts) of the plates `checked` of `layout`, each normal to
/// z with half extents `half`; V is the electrode's entry in `volts`.
pub fn plate_boundary_error(
    f: &dyn FieldSolver,
    layout: &Layout,
    volts: &[f64],
    checked: &[usize],
    half: [f64; 3],
    scale: f64,
) -> [f64; 4] {
    let mut worst = [0.0f64; 4];
    for &k in checked {
        let Some(plate) = layout.electrodes[k].as_plate() else {
            continue;
        };
        for (p, class) in plate_surface_points(plate.center, half, 12) {
            let e = (f.potential(&p) - volts[k]).abs() / scale;
            worst[class as usize] = worst[class as usize].max(e);
        }
    }
    worst
}
