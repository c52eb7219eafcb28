//! Accuracy of the two adsorption integrators against the exact solution of [2.7], as a
//! function of the time step (the table in docs/VALIDATION.md, "Kinematic model").
//!
//! Run: `cargo run --release --example integrator_accuracy`

use gelcad::chem::{AdsorptionLaw, Integrator, relaxation_error, rise_error};

fn main() {
    let law = AdsorptionLaw::new(2.19e-2, 2.01e-3);
    println!(
        "| dt [s] | explicit, rise to 600 s | exact, rise | explicit, relaxation over 1800 s | exact, relaxation | explicit d·dt |"
    );
    println!("|---|---|---|---|---|---|");
    for dt in [0.01, 0.1, 1.0, 2.0, 5.0, 10.0, 30.0, 100.0] {
        println!(
            "| {dt} | {:.2e} | {:.1e} | {:.2e} | {:.1e} | {:.3} |",
            rise_error(&law, Integrator::Explicit, dt, 600.0),
            rise_error(&law, Integrator::Exact, dt, 600.0),
            relaxation_error(&law, Integrator::Explicit, dt, 1800.0),
            relaxation_error(&law, Integrator::Exact, dt, 1800.0),
            law.dissociation * dt
        );
    }
    let fast = AdsorptionLaw::new(2.19e-2, 1.0);
    println!(
        "\nd = 1 /s (the top of the supported range): explicit map limit 2/d = {} s",
        fast.explicit_stability_limit()
    );
    for dt in [0.01, 0.1, 0.5, 1.0, 1.5] {
        println!(
            "| {dt} | {:.2e} | {:.1e} | {:.2e} | {:.1e} | {:.3} |",
            rise_error(&fast, Integrator::Explicit, dt, 10.0),
            rise_error(&fast, Integrator::Exact, dt, 10.0),
            relaxation_error(&fast, Integrator::Explicit, dt, 3.0),
            relaxation_error(&fast, Integrator::Exact, dt, 3.0),
            fast.dissociation * dt
        );
    }
}
