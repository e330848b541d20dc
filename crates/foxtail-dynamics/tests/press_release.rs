//! Bristle diversity (paper section 3.2.2, the central claim): pressing and
//! releasing a body on one bristle, or on identical bristles, gives (nearly) no net
//! travel, while bristles of 13, 15 and 17 mm walk it forward. Halving the
//! tolerances changes the travel by less than 1 % (the bundled scenarios fade the
//! contact damping in over 0.1 um, `contact.damping_onset_mm`, without which eq. 1's
//! force jump at touch-down drives the steps below 1e-14 s at these tolerances).

mod common;

use common::load;
use foxtail_dynamics::profile::Profile;
use foxtail_dynamics::scenario::{LinearDof, Scenario};
use foxtail_dynamics::sim::{initial_state, simulate};

/// Net body x travel (m) over one press-release cycle (settling delay included).
fn travel(sc: &Scenario) -> f64 {
    let built = sc.build(None).unwrap();
    let y0 = initial_state(&built.model, &built.q0);
    let run = simulate(&built.model, &y0, &sc.simulation, |_| {});
    assert!(run.error.is_none(), "{:?}", run.error);
    run.samples.last().unwrap().segments[0][0] - run.samples[0].segments[0][0]
}

fn one_cycle(name: &str) -> Scenario {
    let mut sc = load(name);
    sc.simulation.duration_s = 1.4; // 0.2 s settling + one 1.2 s cycle
    sc
}

#[test]
fn graded_bristles_walk_forward_identical_ones_do_not() {
    let graded = travel(&one_cycle("press-release.json"));
    assert!(
        graded > 1.0e-3,
        "13/15/17 mm: travel {graded} m, expected clear forward travel"
    );
    let identical = travel(&one_cycle("press-release-identical.json"));
    assert!(
        identical.abs() < 0.1 * graded,
        "identical bristles: {identical} vs graded {graded}"
    );
    // one bristle carrying the same load per bristle (a third of the three-bristle force)
    let mut single = one_cycle("press-release-single.json");
    if let LinearDof::ForceN(Profile::Pulse { peak, .. }) = &mut single.root.y {
        *peak /= 3.0;
    } else {
        panic!("press-release-single.json: y must be a force pulse");
    }
    let one = travel(&single);
    assert!(
        one.abs() < 0.1 * graded,
        "single bristle: {one} vs graded {graded}"
    );
}

#[test]
fn halving_the_tolerances_changes_the_travel_by_under_one_percent() {
    // from the bundled tolerances to half of them
    let bundled = one_cycle("press-release.json");
    let mut tight = bundled.clone();
    let s = &mut tight.simulation;
    s.rtol *= 0.5;
    s.atol_angle_rad *= 0.5;
    s.atol_position_m *= 0.5;
    s.atol_rate_rad_s *= 0.5;
    s.atol_velocity_m_s *= 0.5;
    let a = travel(&bundled);
    let b = travel(&tight);
    assert!(((a - b) / b).abs() < 0.01, "bundled {a} m vs halved {b} m");
}
