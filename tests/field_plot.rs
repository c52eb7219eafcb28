//! The field figure and grid CSV: deterministic bytes, the documented header, no NaN even
//! where the plane cuts an electrode.

use gelcad::field::*;
use gelcad::report::field::*;
use nalgebra::{Point3, Vector3};

fn array() -> (Layout, Vec<Potential>) {
    let layout = Layout::new(
        (0..4)
            .map(|k| {
                Electrode::plate(
                    format!("{}", k + 1),
                    Plate::axis_aligned(
                        Point3::new(-9.0 + 6.0 * k as f64, 0.0, 15.0),
                        [4.0, 20.0],
                        2,
                    ),
                )
            })
            .collect(),
    );
    let pattern = [10.0, 0.0, 0.0, -10.0].map(Potential::Fixed).to_vec();
    (layout, pattern)
}

#[test]
fn figure_and_csv_are_deterministic_and_finite() {
    let (layout, pattern) = array();
    let sys = Csm3d::plates(
        layout.clone(),
        &Discretisation::default(),
        ImagePlanes::none(),
    )
    .unwrap();
    let f = sys.with_pattern(&pattern).unwrap();
    // The plane y = 0 passes through all four strips: inside points must not become NaN.
    let plane = PlotPlane {
        origin: Point3::origin(),
        u: Vector3::x(),
        v: Vector3::z(),
        u_range: (-20.0, 20.0),
        v_range: (-2.0, 20.0),
        nu: 81,
        nv: 45,
        u_label: "x (mm)".into(),
        v_label: "z (mm)".into(),
    };
    let grid = sample_grid(&f, &plane).unwrap();
    let csv = grid_csv(&grid);
    assert!(csv.starts_with("u,v,x,y,z,phi,ix,iy,iz\n"));
    assert_eq!(csv.lines().count(), 1 + 81 * 45);
    assert!(!csv.to_lowercase().contains("nan") && !csv.contains("inf"));

    let figure = Figure {
        title: "test".into(),
        electrodes: plot_electrodes(&layout, &pattern),
        gel_outline: Some(vec![(-8.0, 0.0), (8.0, 0.0), (8.0, 1.0), (-8.0, 1.0)]),
    };
    let ba = render_png_bytes(&grid, &figure).unwrap();
    let bb = render_png_bytes(&grid, &figure).unwrap();
    assert!(ba.starts_with(b"\x89PNG"), "not a PNG");
    assert_eq!(ba, bb, "same input must give the same bytes");
}

#[test]
fn bad_plane_is_rejected() {
    let u =
        UniformField::galvanostatic(Vector3::new(0.0, -0.1, 0.0), 6e-4, Point3::origin()).unwrap();
    let plane = PlotPlane {
        origin: Point3::origin(),
        u: Vector3::x(),
        v: Vector3::x(),
        u_range: (0.0, 1.0),
        v_range: (0.0, 1.0),
        nu: 3,
        nv: 3,
        u_label: String::new(),
        v_label: String::new(),
    };
    let err = sample_grid(&u, &plane).unwrap_err();
    assert_eq!(
        err.to_string(),
        "drawing the field figure: plane axes must be orthonormal"
    );
}

/// Pixels of exactly `rgb` in a PNG.
fn count_rgb(png: &[u8], rgb: [u8; 3]) -> usize {
    let img = image::load_from_memory(png).unwrap().to_rgb8();
    img.pixels().filter(|p| p.0 == rgb).count()
}

#[test]
fn the_anemone_rod_is_drawn_where_the_plane_cuts_it_in_its_polarity() {
    // designs/sea-anemone.toml: the x–z section through the rod (y = 0) shows it as a 5 × 10 mm
    // rectangle filled in its step's polarity: anode red (220, 20, 20) at +4 V, cathode blue
    // (20, 60, 220) at −4 V; the plates at 0 V are grey. A plane 3 mm off the axis misses it.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/sea-anemone.toml");
    let loaded = gelcad::pipeline::load_file(&path, &[]).unwrap();
    let design = &loaded.design;
    let field = DesignField::from_design(design).unwrap();
    let mut plane = default_plane(design);
    (plane.nu, plane.nv) = (97, 41);
    let solver = field.step(design, 0).unwrap();
    let grid = sample_grid(solver.as_ref(), &plane).unwrap();
    let layout = field.layout().unwrap();
    let mut reds = Vec::new();
    let mut blues = Vec::new();
    for (volts, y) in [(4.0, 0.0), (-4.0, 0.0), (4.0, 3.0)] {
        let mut p = plane.clone();
        p.origin.y = y;
        let pattern = [0.0, 0.0, volts].map(Potential::Fixed);
        let figure = Figure {
            title: "anemone".into(),
            electrodes: plot_electrodes(layout, &pattern),
            gel_outline: None,
        };
        let mut g = grid.clone();
        g.plane = p;
        let png = render_png_bytes(&g, &figure).unwrap();
        reds.push(count_rgb(&png, [220, 20, 20]));
        blues.push(count_rgb(&png, [20, 60, 220]));
    }
    eprintln!("red {reds:?} blue {blues:?}");
    assert!(
        reds[0] > 500 && blues[0] == 0,
        "+4 V: {} red, {} blue",
        reds[0],
        blues[0]
    );
    assert!(
        blues[1] > 500 && reds[1] == 0,
        "−4 V: {} red, {} blue",
        reds[1],
        blues[1]
    );
    assert!(
        reds[2] == 0 && blues[2] == 0,
        "3 mm off the axis: {reds:?} {blues:?}"
    );
}
