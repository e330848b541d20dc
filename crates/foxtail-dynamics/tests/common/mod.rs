//! Shared helpers: load a bundled scenario and resolve its static initial state.
#![allow(dead_code)]

use foxtail_dynamics::scenario::{Built, LinearDof, Scenario};
use foxtail_dynamics::sim::initial_state;
use foxtail_model::BristleSetup;
use foxtail_statics::{reference_height_m, Ground, NewtonWorkspace, StaticsSettings};

pub fn load(name: &str) -> Scenario {
    let path = format!(
        "{}/../../configs/scenarios/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    Scenario::from_json(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The statics setup of bristle `b` of a scenario.
pub fn setup_of(sc: &Scenario, b: usize) -> BristleSetup {
    sc.bristle_setup_config(b).resolve().unwrap()
}

/// Build a scenario, resolving `hold_at_reference` (from bristle 0) and every
/// `static_neutral` bristle (as the CLI does).
pub fn prepare(sc: &Scenario) -> (Built, Vec<f64>, BristleSetup, f64) {
    let setup = setup_of(sc, 0);
    let st = StaticsSettings::default();
    let mut ws = NewtonWorkspace::default();
    let hold = match &sc.root.y {
        LinearDof::HoldAtReference { fy_n } => {
            Some(reference_height_m(&setup, Ground::Penalty, -fy_n, &st, &mut ws).unwrap())
        }
        _ => None,
    };
    let mut built = sc.build(hold).unwrap();
    let h = built.q0[1];
    sc.apply_static_neutral(&mut built, |s, gap_m| {
        foxtail_statics::force_ratio::neutral_equilibrium(
            s,
            Ground::Penalty,
            gap_m,
            None,
            &st,
            &mut ws,
        )
        .map(|eq| eq.angles_rad)
    })
    .unwrap();
    let y0 = initial_state(&built.model, &built.q0);
    (built, y0, setup, h)
}

/// A scenario from a JSON value (tests build small ones inline).
pub fn scenario(v: serde_json::Value) -> Scenario {
    serde_json::from_value(v).unwrap()
}

/// Table 1 material and contact as JSON, with overrides.
pub fn table1_parts(damping_ratio: f64, mu_k: f64) -> (serde_json::Value, serde_json::Value) {
    (
        serde_json::json!({"name": "PLA", "density_kg_m3": 1240.0, "youngs_modulus_mpa": 3500.0, "damping_ratio": damping_ratio}),
        serde_json::json!({"ground_stiffness_n_per_m": 1.0e4, "ground_damping_n_s_per_m": 75.0, "mu_k": mu_k, "characteristic_velocity_mm_s": 0.001}),
    )
}
