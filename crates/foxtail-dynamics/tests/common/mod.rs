//! Shared helpers: load a bundled scenario and resolve its static initial state with
//! `foxtail-scenario` (the code the CLI runs).
#![allow(dead_code)]

use foxtail_dynamics::scenario::{Built, Scenario};
use foxtail_model::BristleSetup;

pub fn load(name: &str) -> Scenario {
    let path = format!(
        "{}/../../configs/scenarios/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    foxtail_scenario::load_file(std::path::Path::new(&path), &[])
        .unwrap()
        .scenario
}

/// The statics setup of bristle `b` of a scenario.
pub fn setup_of(sc: &Scenario, b: usize) -> BristleSetup {
    sc.bristle_setup_config(b).resolve().unwrap()
}

/// Build a scenario, resolving `hold_at_reference` and every `static_neutral`
/// bristle; returns the model, the initial state, bristle 0's statics setup and the
/// body's initial height (its root height under `hold_at_reference`).
pub fn prepare(sc: &Scenario) -> (Built, Vec<f64>, BristleSetup, f64) {
    let r = foxtail_scenario::resolve(sc).unwrap();
    let h = r.reference_root_height_m.unwrap_or(r.built.q0[1]);
    (r.built, r.y0, setup_of(sc, 0), h)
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
