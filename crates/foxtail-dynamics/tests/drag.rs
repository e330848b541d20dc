//! Steady sliding in the backward drag reaches the statics crate's sliding
//! equilibrium on the same branch (MODEL.md: dynamics and statics share the
//! contact law and the bristle model).

mod common;

use common::{load, prepare};
use foxtail_dynamics::sim::simulate;

#[test]
fn backward_drag_13_9_slides_unbuckled_at_the_static_normal_force() {
    let sc = load("backward-drag-13.9.json");
    let (built, y0, setup, h) = prepare(&sc);
    let run = simulate(&built.model, &y0, &sc.simulation, |_| {});
    assert!(run.error.is_none(), "{:?}", run.error);
    eprintln!("report {:?}", run.report);
    let last = run.samples.last().unwrap();
    let n_dyn = last.tips[0].normal_force_n;
    let st = foxtail_statics::StaticsSettings::default();
    let mut ws = foxtail_statics::NewtonWorkspace::default();
    let fr = foxtail_statics::force_ratio_at_height(
        &setup,
        foxtail_statics::Ground::Penalty,
        h,
        None,
        &st,
        &mut ws,
    )
    .unwrap();
    let n_static = fr.backward.normal_force_n();
    eprintln!("dynamic {n_dyn} static {n_static}");
    assert!(
        ((n_dyn - n_static) / n_static).abs() < 0.01,
        "dynamic {n_dyn} vs static {n_static}"
    );
}
