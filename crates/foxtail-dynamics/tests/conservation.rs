//! Energy: with damping and contact off, a chain swinging under gravity conserves
//! kinetic + potential energy to the integrator's tolerance over 1 s; with the
//! material damping on, the energy never increases.

mod common;

use common::{scenario, table1_parts};
use foxtail_dynamics::sim::{initial_state, simulate};
use serde_json::json;

fn swinging_chain(damping_ratio: f64, rtol: f64) -> (f64, f64, Vec<f64>) {
    let (material, contact) = table1_parts(damping_ratio, 0.4);
    let sc = scenario(json!({
        "material": material, "contact": contact,
        "segments": [{"name": "body", "width_mm": 2.0, "height_mm": 2.0, "thickness_mm": 2.0}],
        "root": {"x": {"prescribed_mm": {"constant": 0.0}}, "y": {"prescribed_mm": {"constant": 20.0}}, "rotation": {"prescribed_deg": {"constant": 0.0}}},
        "bristles": [{"segment": "body", "anchor_mm": [0.0, 0.0], "side": "lower", "length_mm": 15.0, "theta_ref_deg": 15.0, "n_links": 5,
                      "initial": {"angles_deg": [60.0, 62.0, 64.0, 66.0, 68.0]}}],
        "simulation": {"duration_s": 1.0, "sample_interval_s": 0.01, "rtol": rtol, "atol_angle_rad": rtol * 1e-2, "atol_rate_rad_s": rtol, "contact": false}
    }));
    let built = sc.build(None).unwrap();
    let y0 = initial_state(&built.model, &built.q0);
    let run = simulate(&built.model, &y0, &sc.simulation, |_| {});
    assert!(run.error.is_none(), "{:?}", run.error);
    let energies: Vec<f64> = run
        .samples
        .iter()
        .zip(&run.states)
        .map(|(s, y)| {
            let (k, p) = built.model.energies(s.t_s, y);
            k + p
        })
        .collect();
    // the energy that moves around: initial potential above the hanging rest
    let (_, p0) = built.model.energies(0.0, &y0);
    let mut rest = built.q0.clone();
    for v in rest.iter_mut().skip(3) {
        *v = 15f64.to_radians();
    }
    let (_, p_rest) = built
        .model
        .energies(0.0, &initial_state(&built.model, &rest));
    (p0, p_rest, energies)
}

#[test]
fn undamped_swinging_chain_conserves_energy() {
    let (p0, p_rest, e) = swinging_chain(0.0, 1e-8);
    let scale = (p0 - p_rest).abs();
    assert!(scale > 1e-7, "the chain must actually swing: {scale}");
    let drift = e.iter().map(|v| (v - e[0]).abs()).fold(0.0f64, f64::max) / scale;
    assert!(drift < 1e-5, "relative energy drift {drift}");
    // and the error falls with the tolerance (it is the integrator's, not the model's)
    let (_, _, e_loose) = swinging_chain(0.0, 1e-6);
    let drift_loose = e_loose
        .iter()
        .map(|v| (v - e_loose[0]).abs())
        .fold(0.0f64, f64::max)
        / scale;
    assert!(drift < drift_loose, "{drift} !< {drift_loose}");
}

#[test]
fn damped_swinging_chain_never_gains_energy() {
    let (p0, p_rest, e) = swinging_chain(0.03, 1e-8);
    let scale = (p0 - p_rest).abs();
    for w in e.windows(2) {
        assert!(
            w[1] <= w[0] + 1e-7 * scale,
            "energy rose: {} -> {}",
            w[0],
            w[1]
        );
    }
    assert!(
        e.last().unwrap() < &(e[0] - 0.1 * scale),
        "damping must remove energy"
    );
}
