#![allow(missing_docs)] // criterion_group! generates undocumented functions
//! Speed targets of the dynamics crate (issue): on the paper's basic robot
//! (configs/scenarios/robot-basic.json, 16 bristles x 5 links, 166 states) one
//! right-hand-side evaluation under 5 us and one dense finite-difference Jacobian
//! under 100 us; the 4 s backward drag of the reference bristle
//! (backward-drag-reference.json, no early stop) under 0.3 s wall; one 2 s force
//! cycle of the basic robot (the whole robot-basic.json run) under 2 s wall, and of the
//! horizontal-force, inchworm and carangiform gaits (16 bristles each; the carangiform's
//! eight segments make it the slowest).
//!
//! The right-hand side and the Jacobian are timed at the basic robot's state at
//! t = 1 s of its own run (all tips in contact, velocities nonzero); the setup
//! integrates that run once and reports the work counters, the final body pose and
//! the pipe check on stderr. The Jacobian is the integrator's own finite-difference
//! scheme (radau/ has no public helper for it), copied here, and the structured
//! Jacobian of `jacobian.rs` that the integrator actually uses.

use std::hint::black_box;
use std::sync::OnceLock;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use foxtail_dynamics::radau::OdeSystem;
use foxtail_dynamics::scenario::{Built, Scenario};
use foxtail_dynamics::sim::{initial_state, simulate, RobotOde, Run};

// Scenario loading and the static initial state: the helpers the tests use.
#[path = "../tests/common/mod.rs"]
mod common;
use common::load;

/// The model and initial free state of a held-body scenario (see `common::prepare`).
fn prepare(sc: &Scenario) -> (Built, Vec<f64>) {
    let (built, y0, _, _) = common::prepare(sc);
    (built, y0)
}

/// The basic robot, built, with one reference run.
struct Robot {
    sc: Scenario,
    built: Built,
    y0: Vec<f64>,
    run: Run,
}

fn robot() -> &'static Robot {
    static ROBOT: OnceLock<Robot> = OnceLock::new();
    ROBOT.get_or_init(|| {
        let sc = load("robot-basic.json");
        let built = sc
            .build(None)
            .unwrap_or_else(|e| panic!("robot-basic.json does not build: {e}"));
        assert!(
            built.needs_static_neutral.is_empty(),
            "robot-basic.json must not need the statics crate"
        );
        let y0 = initial_state(&built.model, &built.q0);
        let run = simulate(&built.model, &y0, &sc.simulation, |_| {});
        if let Some(e) = &run.error {
            panic!("robot-basic.json run failed: {e} ({:?})", run.report);
        }
        report_robot(&sc, &built, &run);
        Robot { sc, built, y0, run }
    })
}

/// Print the run report, the final body pose and whether everything stayed in the pipe.
fn report_robot(sc: &Scenario, built: &Built, run: &Run) {
    let r = &run.report;
    eprintln!(
        "robot-basic: steps {} rejected {} rhs evals {} jacobian evals {} LU {} newton {} \
         min step {:.3e} s, wall {:.3} s, t_end {} s, ended {}",
        r.steps,
        r.rejected_steps,
        r.rhs_evals,
        r.jacobian_evals,
        r.lu_factorizations,
        r.newton_iterations,
        r.min_step_s,
        r.wall_time_s,
        r.t_end_s,
        r.ended
    );
    let upper = 34e-3;
    let half_h = sc.segments[0].height_mm * 0.5e-3;
    let (mut y_min, mut y_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut tip_min, mut tip_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut x_min, mut x_max) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &run.samples {
        let [x, y, _] = s.segments[0];
        x_min = x_min.min(x);
        x_max = x_max.max(x);
        y_min = y_min.min(y);
        y_max = y_max.max(y);
        for tp in &s.tips {
            tip_min = tip_min.min(tp.tip_y_m);
            tip_max = tip_max.max(tp.tip_y_m);
        }
    }
    let last = run.samples.last().expect("samples");
    let [x, y, psi] = last.segments[0];
    let in_contact = last.tips.iter().filter(|t| t.normal_force_n > 0.0).count();
    let sum = |side: &str| -> f64 {
        last.tips
            .iter()
            .zip(&sc.bristles)
            .filter(|(_, b)| b.side == side)
            .map(|(t, _)| t.normal_force_n)
            .sum()
    };
    eprintln!(
        "robot-basic: at t = {} s normal force on the lower tips {:.4} N, upper {:.4} N, \
         friction sum {:.4} N",
        last.t_s,
        sum("lower"),
        sum("upper"),
        last.tips.iter().map(|t| t.friction_force_n).sum::<f64>()
    );
    eprintln!(
        "robot-basic: final body x {:.4} mm, y {:.4} mm, rotation {:.4} deg; body x range \
         [{:.4}, {:.4}] mm, y range [{:.4}, {:.4}] mm; tip y range [{:.4}, {:.4}] mm; \
         {in_contact}/{} tips in contact at the end",
        x * 1e3,
        y * 1e3,
        psi.to_degrees(),
        x_min * 1e3,
        x_max * 1e3,
        y_min * 1e3,
        y_max * 1e3,
        tip_min * 1e3,
        tip_max * 1e3,
        last.tips.len()
    );
    let body_inside = y_min - half_h > 0.0 && y_max + half_h < upper;
    let tips_inside = tip_min > -0.5e-3 && tip_max < upper + 0.5e-3;
    eprintln!(
        "robot-basic: body inside the pipe: {body_inside}; tips within 0.5 mm of the walls: \
         {tips_inside}; {} free coordinates, {} states",
        built.model.n_free(),
        built.model.n_free() * 2
    );
}

/// The contact state the per-evaluation benchmarks use: the robot at t = 1 s.
fn contact_state(rb: &Robot) -> (f64, Vec<f64>) {
    let dt = rb.sc.simulation.sample_interval_s;
    let i = ((1.0 / dt).round() as usize).min(rb.run.states.len() - 1);
    let t = rb.run.samples[i].t_s;
    let y = rb.run.states[i].clone();
    let mut ode = RobotOde::new(&rb.built.model);
    let tips = ode.tips_at(t, &y);
    let n = tips.iter().filter(|tp| tp.normal_force_n > 0.0).count();
    eprintln!(
        "benchmark state: t = {t} s, {n}/{} tips in contact, |velocity| max {:.3e}",
        tips.len(),
        y[y.len() / 2..].iter().fold(0.0f64, |m, v| m.max(v.abs()))
    );
    assert!(n > 0, "no tip in contact at the benchmark state");
    (t, y)
}

/// Forward-difference Jacobian with the increments of radau/jacobian_update.rs
/// (sqrt(eps max(1e-5, |y_j|))); `fx` holds f(t, y). Row-major into `jac`.
fn fd_jacobian<S: OdeSystem>(
    sys: &mut S,
    t: f64,
    y: &[f64],
    fx: &[f64],
    ytmp: &mut [f64],
    ftmp: &mut [f64],
    jac: &mut [f64],
) {
    let n = y.len();
    ytmp.copy_from_slice(y);
    for j in 0..n {
        let ysafe = y[j];
        let delt = (f64::EPSILON * ysafe.abs().max(1e-5)).sqrt();
        ytmp[j] = ysafe + delt;
        sys.rhs(t, ytmp, ftmp);
        for i in 0..n {
            jac[i * n + j] = (ftmp[i] - fx[i]) / delt;
        }
        ytmp[j] = ysafe;
    }
}

fn evaluations(c: &mut Criterion) {
    let rb = robot();
    let (t, y) = contact_state(rb);
    let n = y.len();
    let mut ode = RobotOde::new(&rb.built.model);
    let mut dy = vec![0.0; n];
    c.bench_function("rhs_robot_16x5", |b| {
        b.iter(|| {
            OdeSystem::rhs(&mut ode, black_box(t), black_box(&y), &mut dy);
            black_box(&dy);
        })
    });
    assert!(!ode.singular, "singular mass matrix at the benchmark state");

    let mut fx = vec![0.0; n];
    ode.rhs(t, &y, &mut fx);
    let mut ytmp = vec![0.0; n];
    let mut ftmp = vec![0.0; n];
    let mut jac = vec![0.0; n * n];
    c.bench_function("jacobian_robot_16x5", |b| {
        b.iter(|| {
            fd_jacobian(
                &mut ode,
                black_box(t),
                black_box(&y),
                &fx,
                &mut ytmp,
                &mut ftmp,
                &mut jac,
            );
            black_box(&jac);
        })
    });
    assert!(
        jac.iter().all(|v| v.is_finite()),
        "non-finite Jacobian entry"
    );

    // the structured Jacobian the integrator uses (lower half: [da/dq, da/dv])
    let mut sj = vec![0.0; n * n];
    // the dense one once more here: the filter may have skipped the benchmark above
    fd_jacobian(&mut ode, t, &y, &fx, &mut ytmp, &mut ftmp, &mut jac);
    // As in the integrator, the Jacobian follows f(t, y) at the same point and reuses
    // its factorised mass matrix (`jacobian_structured_cold` rebuilds it). These two
    // are the dense da/dy; the integrator itself takes the blocks
    // (`jacobian_blocks_robot_16x5`, then `iteration_*`).
    ode.block_iteration = false;
    ode.rhs(t, &y, &mut fx);
    c.bench_function("jacobian_structured_robot_16x5", |b| {
        b.iter(|| {
            assert!(ode.jacobian(black_box(t), black_box(&y), &mut sj));
            black_box(&sj);
        })
    });
    let mut cold = RobotOde::new(&rb.built.model);
    cold.block_iteration = false;
    let mut sj_cold = vec![0.0; n * n];
    // The Jacobian caches the point it evaluated the mass matrix at, so at one `t`
    // every call after the first would reuse it: alternate between two times a
    // nanosecond apart, so that each call evaluates the mass matrix and its factors.
    let mut flip = false;
    c.bench_function("jacobian_structured_cold_robot_16x5", |b| {
        b.iter(|| {
            flip = !flip;
            let at = if flip { t + 1e-9 } else { t };
            assert!(cold.jacobian(black_box(at), black_box(&y), &mut sj_cold));
            black_box(&sj_cold);
        })
    });
    // once more outside the benchmark, which the filter may have skipped
    ode.rhs(t, &y, &mut fx);
    assert!(ode.jacobian(t, &y, &mut sj));
    let half = n / 2;
    // largest difference relative to its row's largest entry
    let mut worst = (0.0f64, 0, 0);
    for i in half..n {
        let row = &jac[i * n..(i + 1) * n];
        let scale = row.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for j in 0..n {
            let e = (sj[i * n + j] - row[j]).abs() / scale;
            if e > worst.0 {
                worst = (e, i, j);
            }
        }
    }
    eprintln!(
        "structured vs dense Jacobian: largest difference relative to the row's largest \
         entry {:.3e} (row {}, column {})",
        worst.0, worst.1, worst.2
    );

    // What the integrator does instead: the residual Jacobian and mass blocks, one
    // real and one complex block factorisation per step-size change, and one real and
    // one complex solve per Newton iteration (the lambdas of a 1e-4 s step).
    let mut blocks = RobotOde::new(&rb.built.model);
    assert!(blocks.solves_iteration_matrices());
    blocks.rhs(t, &y, &mut fx);
    let mut unused = vec![0.0; n * n];
    c.bench_function("jacobian_blocks_robot_16x5", |b| {
        b.iter(|| {
            assert!(blocks.jacobian(black_box(t), black_box(&y), &mut unused));
        })
    });
    // once more outside the benchmark, which the filter may have skipped: the
    // decomposition below needs the blocks it fills
    assert!(blocks.jacobian(t, &y, &mut unused));
    let h = 1e-4;
    let (fac1, lambda) = (
        3.637834252744496 / h,
        faer::c64::new(2.681082873627752 / h, 3.050430199247411 / h),
    );
    c.bench_function("iteration_decompose_robot_16x5", |b| {
        b.iter(|| assert!(blocks.decompose(black_box(fac1), black_box(lambda))))
    });
    let mut re: Vec<f64> = (0..n).map(|i| (i % 7) as f64 - 3.0).collect();
    let mut im: Vec<f64> = (0..n).map(|i| (i % 5) as f64 - 2.0).collect();
    let mut x = re.clone();
    c.bench_function("iteration_solve_real_and_complex_robot_16x5", |b| {
        b.iter(|| {
            blocks.solve_real(black_box(&mut x));
            blocks.solve_complex(black_box(&mut re), black_box(&mut im));
        })
    });
}

/// Benchmark one whole run of a built model from `y0`.
fn bench_simulation(
    c: &mut Criterion,
    id: &str,
    built: &Built,
    y0: &[f64],
    sim: &foxtail_dynamics::scenario::SimulationConfig,
) {
    c.bench_function(id, |b| {
        b.iter(|| black_box(simulate(&built.model, black_box(y0), sim, |_| {})))
    });
}

fn runs(c: &mut Criterion) {
    let mut sc = load("backward-drag-reference.json");
    sc.simulation.duration_s = 4.0;
    sc.simulation.stop_on_steady_slide = None;
    let (built, y0) = prepare(&sc);
    let check = simulate(&built.model, &y0, &sc.simulation, |_| {});
    assert!(check.error.is_none(), "{:?}", check.error);
    eprintln!("backward-drag-reference 4 s: {:?}", check.report);
    bench_simulation(c, "backward_drag_reference_4s", &built, &y0, &sc.simulation);

    let rb = robot();
    bench_simulation(
        c,
        "robot_basic_one_cycle",
        &rb.built,
        &rb.y0,
        &rb.sc.simulation,
    );
}

/// One 2 s gait cycle of the 16-bristle robots (issue target: under 2 s on one core),
/// and a ten-cycle run reported once to show the cost per cycle does not grow.
fn gaits(c: &mut Criterion) {
    for name in [
        "gait-horizontal-force.json",
        "gait-inchworm.json",
        "gait-carangiform.json",
    ] {
        let mut sc = load(name);
        let (built, y0) = prepare(&sc);
        sc.simulation.duration_s = 20.0;
        let ten = simulate(&built.model, &y0, &sc.simulation, |_| {});
        assert!(ten.error.is_none(), "{name}: {:?}", ten.error);
        sc.simulation.duration_s = 2.0;
        let one = simulate(&built.model, &y0, &sc.simulation, |_| {});
        assert!(one.error.is_none(), "{name}: {:?}", one.error);
        eprintln!(
            "{name}: 1 cycle {:.2} s wall ({} steps); 10 cycles {:.2} s wall ({} steps), {:.2} s per cycle",
            one.report.wall_time_s,
            one.report.steps,
            ten.report.wall_time_s,
            ten.report.steps,
            ten.report.wall_time_s / 10.0
        );
        let id = format!(
            "{}_one_cycle",
            name.trim_end_matches(".json").replace('-', "_")
        );
        bench_simulation(c, &id, &built, &y0, &sc.simulation);
        if name == "gait-carangiform.json" {
            // A steady cycle: the second, started from the first's end state (every
            // prescription of the gait has the 2 s period, so t = 0 there is t = 2 s);
            // the first cycle's settling onto the bristles costs a third of it.
            let steady = simulate(&built.model, &one.y_end, &sc.simulation, |_| {});
            assert!(steady.error.is_none(), "{name}: {:?}", steady.error);
            eprintln!(
                "{name}: the second cycle alone {:.2} s wall ({} steps)",
                steady.report.wall_time_s, steady.report.steps
            );
            bench_simulation(
                c,
                "gait_carangiform_steady_cycle",
                &built,
                &one.y_end,
                &sc.simulation,
            );
        }
    }
}

criterion_group!(fast, evaluations);
criterion_group! {
    name = slow;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(10));
    targets = runs, gaits
}
criterion_main!(fast, slow);
