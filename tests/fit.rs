//! Parameter identification (docs/physics.md §2.4): recovering known a and d from synthetic runs of the
//! identification experiment with 1 % noise, the one-point calibration, and what table 3.1's
//! half-lives imply for d.

use gelcad::design::Override;
use gelcad::fit::identify::{
    FitOptions, Observations, Observed, OnePoint, default_design, dissociation_from_half_life, fit,
};
use gelcad::sim::{Silent, simulate};

/// splitmix64 with Box–Muller: a fixed-seed normal generator, no dependency.
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sample(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The identification experiment (beam-identify: 30 s at 0.1 mA/mm², off to 1800 s) run with
/// `a`, `d`, sampled every `every` s, with Gaussian noise of 1 % of the signal's peak added.
fn synthetic(a: f64, d: f64, every: usize, xy: bool, seed: u64) -> Observations {
    let sets = [
        Override::parse(&format!("material.adsorption={a}")).unwrap(),
        Override::parse(&format!("material.dissociation={d}")).unwrap(),
    ];
    let base = default_design().unwrap();
    let loaded = gelcad::pipeline::load_bytes(
        "beam-identify",
        include_str!("../designs/beam-identify.toml").as_bytes(),
        &sets,
    )
    .unwrap();
    assert_eq!(base.design.program, loaded.design.program);
    let r = simulate(&loaded, None, &Silent).unwrap();
    let mut noise = Normal(seed);
    let idx: Vec<usize> = (0..r.times.len()).step_by(every).collect();
    let t: Vec<f64> = idx.iter().map(|&k| r.times[k]).collect();
    let noisy = |name: &str, noise: &mut Normal| -> Vec<f64> {
        let s = &r.series[name];
        let peak = s.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        idx.iter()
            .map(|&k| s[k] + 0.01 * peak * noise.sample())
            .collect()
    };
    let observed = if xy {
        let x = noisy("tip_x", &mut noise);
        let y = noisy("tip_y", &mut noise);
        Observed::TipXY(x, y)
    } else {
        Observed::TipAngle(noisy("tip_angle", &mut noise))
    };
    Observations {
        t,
        observed,
        source: "synthetic".into(),
    }
}

fn within(x: f64, truth: f64, rel: f64) -> bool {
    ((x - truth) / truth).abs() < rel
}

/// Recovery from the tip angle, 1 % noise, several parameter sets around table 3.1's rows:
/// within 5 % (the requirement), and the stated uncertainty covers the error within
/// four standard errors.
#[test]
fn recovers_a_and_d_from_the_tip_angle_within_5_percent() {
    for (k, (a, d)) in [
        (2.19e-2, 2.01e-3),
        (1.82e-2, 1.90e-3),
        (2.49e-2, 2.13e-3),
        (1.0e-2, 5.0e-3),
    ]
    .into_iter()
    .enumerate()
    {
        let obs = synthetic(a, d, 10, false, 17 + k as u64);
        let r = fit(&obs, None, &FitOptions::default()).unwrap();
        assert!(within(r.adsorption, a, 0.05), "a {} vs {a}", r.adsorption);
        assert!(
            within(r.dissociation, d, 0.05),
            "d {} vs {d}",
            r.dissociation
        );
        assert!((r.adsorption - a).abs() < 4.0 * r.adsorption_uncertainty.max(1e-12) + 1e-3 * a);
        assert!(
            (r.dissociation - d).abs() < 4.0 * r.dissociation_uncertainty.max(1e-12) + 1e-3 * d
        );
        // The step estimates alone (docs/physics.md §2.4's method) are already close.
        let d0 = r.initial_dissociation.expect("relaxation estimate");
        assert!(within(d0, d, 0.1), "initial d {d0} vs {d}");
        assert!(r.material_snippet.contains("adsorption = "));
        assert!(r.material_snippet.starts_with("[material]\n"));
    }
}

/// Recovery from tip x and y (1 % noise of each coordinate's peak): within 5 %.
#[test]
fn recovers_a_and_d_from_tip_positions_within_5_percent() {
    let (a, d) = (2.0e-2, 2.0e-3);
    let obs = synthetic(a, d, 10, true, 5);
    let r = fit(&obs, None, &FitOptions::default()).unwrap();
    assert!(within(r.adsorption, a, 0.05), "a {}", r.adsorption);
    assert!(within(r.dissociation, d, 0.05), "d {}", r.dissociation);
}

/// The snippet pastes into a design: loading beam-identify with it gives the fitted values.
#[test]
fn material_snippet_is_valid_toml_for_a_design() {
    let obs = synthetic(2.19e-2, 2.01e-3, 20, false, 3);
    let r = fit(&obs, None, &FitOptions::default()).unwrap();
    let text = include_str!("../designs/beam-identify.toml").replace(
        "[material]\npreset = \"pamps\"\n",
        &format!("{}preset = \"pamps\"\n", r.material_snippet),
    );
    let l = gelcad::pipeline::load_bytes("snippet", text.as_bytes(), &[]).unwrap();
    assert!(within(l.material.adsorption, r.adsorption, 1e-4));
    assert!(within(l.material.dissociation, r.dissociation, 1e-4));
}

/// One-point calibration (docs/physics.md §2.4): the tip x at 30 s of a run with a = 2.0e-2 (d at the
/// design's value) gives back a = 2.0e-2 to 1e-6 relative (bisection on the model's own map).
#[test]
fn one_point_calibration_recovers_a() {
    let base = default_design().unwrap();
    let mut l = base.clone();
    l.material.adsorption = 2.0e-2;
    let r = simulate(&l, None, &Silent).unwrap();
    let x30 = r.series["tip_x"][30];
    let point = OnePoint::parse(&format!("x@30={x30}")).unwrap();
    let obs = synthetic(2.0e-2, 2.01e-3, 100, false, 1);
    let rep = fit(
        &obs,
        None,
        &FitOptions {
            one_point: Some(point),
        },
    )
    .unwrap();
    assert!(within(rep.adsorption, 2.0e-2, 1e-6), "{}", rep.adsorption);
    assert_eq!(rep.dissociation, base.material.dissociation);
    // An unreachable value is a clear error, not a guess.
    let far = OnePoint::parse("x@30=99").unwrap();
    let e = fit(
        &obs,
        None,
        &FitOptions {
            one_point: Some(far),
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("out of reach"), "{e}");
}

/// docs/physics.md §2.2 / 2.4 (table 3.1): d = ln 2 / T½. The table's rows do not follow it (265 s
/// implies 2.62e-3 against the printed 1.90e-3), but its average does to 6 %: ln 2 / 324 s =
/// 2.14e-3 against 2.01e-3. Asserted: row 2 within 1 %, the average within 7 %, row 1 off by
/// more than 30 % (so a reader relying on the rows is warned).
#[test]
fn table_half_lives_imply_the_average_d_to_6_percent() {
    let rows = [(265.0, 1.90e-3), (345.0, 2.00e-3), (394.0, 2.13e-3)];
    let implied: Vec<f64> = rows
        .iter()
        .map(|(t, _)| dissociation_from_half_life(*t))
        .collect();
    assert!(within(implied[1], rows[1].1, 0.01), "{}", implied[1]);
    assert!(!within(implied[0], rows[0].1, 0.3), "{}", implied[0]);
    let avg = dissociation_from_half_life(324.0);
    assert!(within(avg, 2.01e-3, 0.07), "{avg}");
    assert!(!within(avg, 2.01e-3, 0.06 - 0.005), "{avg}");
}

/// An observation time beyond the longest run gelcad simulates is bad input at its line, not a
/// fit that simulates the strip to t = 1e300 s (it never returned).
#[test]
fn observation_times_beyond_any_run_are_rejected() {
    let e = Observations::parse("obs.csv", "t,tip_angle\n0,0\n10,0.2\n1e300,0.3\n").unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with("obs.csv:4:"), "{msg}");
    assert!(msg.contains("t = 1e300 s is after the 2600000 s"), "{msg}");
    let e = OnePoint::parse("x@1e300=12").unwrap_err().to_string();
    assert!(e.contains("at most 2600000 s"), "{e}");
    assert!(OnePoint::parse("x@2600000=12").is_ok());
}
