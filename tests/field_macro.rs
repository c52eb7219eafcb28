//! The 3-D macro basis (`gelcad::field::macro_basis`, docs/VALIDATION.md "3-D macro basis"):
//! the boundary condition on the book's 4 × 4 matrix, the design default for layouts of plates, the
//! insulating floor, linearity and neutrality, and its bad input.

#[path = "support/cases.rs"]
mod cases;

use gelcad::design::Design;
use gelcad::field::reference::Class;
use gelcad::field::{
    DesignField, Electrode, FieldSolver, ImagePlanes, Layout, Macro3d, Plate, Potential,
};
use nalgebra::{Point3, Vector3};

fn checkerboard_system() -> Macro3d {
    Macro3d::macro_plates(cases::matrix_4x4(15.0), ImagePlanes::none()).unwrap()
}

/// Issue [field] item 4: φ = V within 1 % of the largest |V| at test points between the
/// collocation points on every electrode, at the default discretisation. The 4 × 4
/// checkerboard (±10 V): by its mirror symmetries the quadrant's four plates (E11, E12, E21,
/// E22) carry every plate's errors. Points: the converged reference's N = 12 mesh cuts and
/// their quarters over the upper face and both rims at five heights, ~3,000 per plate, none
/// a fit point (`cases::plate_surface_points`). Measured 0.34 / 0.53 / 0.53 / 0.83 % (face
/// interior / edge lines / rims / plate corners); the bound is the 1 %.
#[test]
fn boundary_condition_3d_macro_within_1_percent() {
    let sys = checkerboard_system();
    let f = sys.with_pattern(&cases::checkerboard()).unwrap();
    let volts = cases::checkerboard_volts();
    let worst = cases::plate_boundary_error(
        &f,
        sys.layout(),
        &volts,
        &[0, 1, 4, 5],
        [5.0, 5.0, 0.1],
        10.0,
    );
    for (name, w) in ["face interior", "edge lines", "rims", "plate corners"]
        .iter()
        .zip(worst)
    {
        assert!(w < 0.01, "{name}: {:.3} % of 10 V", 100.0 * w);
    }
    // The classes are all populated: the corners are the worst, as for every basis.
    assert!(worst[Class::Corner as usize] > worst[Class::FaceInterior as usize]);
}

/// The design path picks the macro basis for every 3-D layout of plates (a matrix: the
/// default design's starfish; the sea butterfly's facing pair), and the patches when the
/// design sets a patch option or asks for them, or has a cylinder (the sea anemone's rod).
#[test]
fn plate_layouts_default_to_the_macro_basis() {
    let name = |design: &str, extra: &str| {
        let base = std::fs::read_to_string(design).unwrap();
        let text = if extra.is_empty() {
            base
        } else {
            assert!(!base.contains("[field]"), "{design} has a [field] table");
            format!("{base}\n[field]\n{extra}\n")
        };
        let d: Design = gelcad::pipeline::load_bytes("t.toml", text.as_bytes(), &[])
            .unwrap()
            .design;
        DesignField::from_design(&d).unwrap().name()
    };
    let starfish = "designs/starfish-checkerboard.toml";
    assert_eq!(name(starfish, ""), "csm3d-macro");
    assert_eq!(name(starfish, "patch_size = 2.5"), "csm3d");
    assert_eq!(name(starfish, "basis = \"edge-wrap\""), "csm3d");
    assert_eq!(name("designs/sea-butterfly.toml", ""), "csm3d-macro");
    assert_eq!(name("designs/sea-anemone.toml", ""), "csm3d");
}

/// The insulating floor by images (issue [field] item 4: normal current zero to 1e-6
/// relative): the matrix 15 mm above the floor, the z-odd responses on (the layout is no
/// longer symmetric about the plates' plane).
#[test]
fn macro_basis_insulating_floor_has_no_normal_current() {
    let planes = ImagePlanes {
        floor: Some(0.0),
        ..ImagePlanes::default()
    };
    let sys = Macro3d::macro_plates(cases::matrix_4x4(15.0), planes).unwrap();
    let f = sys.with_pattern(&cases::checkerboard()).unwrap();
    let pts: Vec<Point3<f64>> = (0..11)
        .flat_map(|i| {
            (0..11).map(move |j| Point3::new(-25.0 + 5.0 * i as f64, -25.0 + 5.0 * j as f64, 0.0))
        })
        .collect();
    let i: Vec<Vector3<f64>> = pts
        .iter()
        .map(|p| f.try_current_density(p).unwrap())
        .collect();
    let scale = i.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let worst = i.iter().map(|v| v.z.abs()).fold(0.0, f64::max);
    assert!(
        scale > 0.0 && worst <= 1e-6 * scale,
        "i_z {worst:e} of {scale:e}"
    );
}

/// Linearity (the far form is chosen by geometry alone, so the merged evaluation is linear
/// in the voltages), to 1e-9 relative; and neutrality with a floating plate: zero net charge
/// on it and in sum, to 1e-9 of one plate's charge.
#[test]
fn macro_basis_superposes_and_keeps_floating_plates_neutral() {
    let plate = |l: &str, x: f64, y: f64| {
        Electrode::plate(
            l,
            Plate::axis_aligned(Point3::new(x, y, 15.0), [10.0, 6.0], 2),
        )
    };
    let layout = Layout::new(vec![
        plate("a", 0.0, 0.0),
        plate("b", 14.0, 0.0),
        plate("c", 5.0, 11.0),
    ]);
    let sys = Macro3d::macro_plates(layout, ImagePlanes::none()).unwrap();
    let fx = |v: [f64; 3]| sys.with_pattern(&v.map(Potential::Fixed)).unwrap();
    let (a, b, ab) = (
        fx([10.0, 0.0, 3.0]),
        fx([0.0, -7.0, 1.0]),
        fx([10.0, -7.0, 4.0]),
    );
    for p in [
        Point3::new(3.0, -4.0, 1.0),
        Point3::new(6.0, 2.0, 15.0),
        Point3::new(40.0, 9.0, 30.0),
    ] {
        let (sa, sb, sab) = (
            a.try_sample(&p).unwrap(),
            b.try_sample(&p).unwrap(),
            ab.try_sample(&p).unwrap(),
        );
        let di = (sa.current_density + sb.current_density - sab.current_density).norm();
        assert!(di <= 1e-9 * sab.current_density.norm(), "at {p}: {di:e}");
        assert!((sa.phi + sb.phi - sab.phi).abs() <= 1e-9 * 10.0, "at {p}");
    }
    let f = sys
        .with_pattern(&[
            Potential::Fixed(10.0),
            Potential::Fixed(-10.0),
            Potential::Floating,
        ])
        .unwrap();
    let q = f.net_charges();
    let scale = q[0].abs();
    assert!(scale > 0.0);
    assert!(
        q[2].abs() <= 1e-9 * scale,
        "floating plate carries {:e}",
        q[2]
    );
    assert!(q.iter().sum::<f64>().abs() <= 1e-9 * scale, "net {q:?}");
}

/// Cylinders have no macro basis: a clear error, not a panic.
#[test]
fn macro_basis_refuses_cylinders() {
    let layout = Layout::new(vec![
        Electrode::plate(
            "p",
            Plate::axis_aligned(Point3::new(0.0, 0.0, 15.0), [10.0, 10.0], 2),
        ),
        Electrode::cylinder(
            "rod",
            gelcad::field::layout::Cylinder {
                base: Point3::new(20.0, 0.0, 1.0),
                radius: 2.5,
                height: 10.0,
            },
        ),
    ]);
    let err = Macro3d::macro_plates(layout, ImagePlanes::none())
        .unwrap_err()
        .to_string();
    assert!(err.contains("rod") && err.contains("plates only"), "{err}");
}
