//! The integrator against closed forms and reference behaviour: decay, van der Pol,
//! Robertson, the harmonic oscillator, stick-slip, a stiff 200-state chain.

use super::linear::Linear;
use super::*;
use std::f64::consts::PI;

#[allow(clippy::result_large_err)]
fn run<S: OdeSystem>(
    sys: &mut S,
    y0: &[f64],
    t_end: f64,
    settings: &RadauSettings,
) -> Result<Solution, Failure> {
    integrate(
        sys,
        0.0,
        y0,
        t_end,
        &[],
        settings,
        |_, _| Control::Continue,
        |_, _, _| {},
    )
}

fn tol(rtol: f64, atol: f64) -> RadauSettings {
    RadauSettings {
        rtol,
        atol: vec![atol],
        ..RadauSettings::default()
    }
}

/// y' = -lambda (y - cos t).
struct Decay {
    lambda: f64,
}

impl Decay {
    /// Closed form with y(0) = 0.
    fn exact(&self, t: f64) -> f64 {
        let l = self.lambda;
        let a = l * l / (l * l + 1.0);
        let b = l / (l * l + 1.0);
        a * t.cos() + b * t.sin() - a * (-l * t).exp()
    }
}

impl OdeSystem for Decay {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = -self.lambda * (y[0] - t.cos());
    }
}

/// Van der Pol in Hairer's scaled form, y1' = y2, y2' = ((1 - y1^2) y2 - y1)/eps.
struct VanDerPol {
    eps: f64,
    analytic: bool,
    rhs_calls: usize,
}

impl VanDerPol {
    fn new(analytic: bool) -> Self {
        Self {
            eps: 1e-6,
            analytic,
            rhs_calls: 0,
        }
    }
}

impl OdeSystem for VanDerPol {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        self.rhs_calls += 1;
        dy[0] = y[1];
        dy[1] = ((1.0 - y[0] * y[0]) * y[1] - y[0]) / self.eps;
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], jac: &mut [f64]) -> bool {
        if !self.analytic {
            return false;
        }
        jac[0] = 0.0;
        jac[1] = 1.0;
        jac[2] = (-2.0 * y[0] * y[1] - 1.0) / self.eps;
        jac[3] = (1.0 - y[0] * y[0]) / self.eps;
        true
    }
}

/// Initial value of the IVP test set's VDPOL problem (Mazzia et al.).
const VDP_Y0: [f64; 2] = [2.0, 0.0];

fn vdp(rtol: f64, analytic: bool) -> Solution {
    let mut sys = VanDerPol::new(analytic);
    let sol = run(&mut sys, &VDP_Y0, 2.0, &tol(rtol, rtol)).expect("van der Pol");
    assert_eq!(sol.stats.rhs_evals, sys.rhs_calls, "rhs accounting");
    sol
}

struct Robertson;

impl OdeSystem for Robertson {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        let r1 = 0.04 * y[0];
        let r2 = 1e4 * y[1] * y[2];
        let r3 = 3e7 * y[1] * y[1];
        dy[0] = -r1 + r2;
        dy[1] = r1 - r2 - r3;
        dy[2] = r3;
    }
}

/// x' = v, v' = -omega^2 x.
struct Oscillator {
    omega: f64,
}

impl OdeSystem for Oscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -self.omega * self.omega * y[0];
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], jac: &mut [f64]) -> bool {
        jac.copy_from_slice(&[0.0, 1.0, -self.omega * self.omega, 0.0]);
        true
    }
}

struct Blowup;

impl OdeSystem for Blowup {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[0] * y[0];
    }
}

#[test]
fn decay_matches_closed_form() {
    for rtol in [1e-4, 1e-6, 1e-8] {
        let mut sys = Decay { lambda: 1000.0 };
        let sol = run(&mut sys, &[0.0], 1.0, &tol(rtol, rtol * 1e-3)).unwrap();
        let exact = sys.exact(1.0);
        let err = (sol.y[0] - exact).abs() / exact.abs();
        eprintln!("decay rtol {rtol:e}: rel err {err:.3e}, {:?}", sol.stats);
        assert!(err < 2.0 * rtol, "rtol {rtol}: rel err {err}");
        assert_eq!(sol.t, 1.0);
    }
}

#[test]
fn van_der_pol_stiff() {
    let start = std::time::Instant::now();
    let sol = vdp(1e-6, false);
    let elapsed = start.elapsed();
    let reference = vdp(1e-10, false);
    eprintln!(
        "vdp rtol 1e-6: {:?} in {:?}\n  y = {:?}\nvdp rtol 1e-10: {:?}\n  y = {:?}",
        sol.stats, elapsed, sol.y, reference.stats, reference.y
    );
    // Reference from the IVP test set (Mazzia et al.), eps = 1e-6, t = 2.
    let literature = [1.706_167_732_170_483, -0.892_809_701_024_797_5];
    for i in 0..2 {
        let rel_ref = (reference.y[i] - literature[i]).abs() / literature[i].abs();
        assert!(rel_ref < 1e-8, "reference component {i}: rel err {rel_ref}");
        let rel = (sol.y[i] - reference.y[i]).abs() / reference.y[i].abs();
        assert!(rel < 1e-4, "component {i}: rel err {rel}");
    }
    assert!(sol.stats.steps < 600, "steps {}", sol.stats.steps);
    // Jacobian and LU reuse.
    assert!(sol.stats.jacobian_evals * 10 < sol.stats.steps * 8);
    assert!(
        sol.stats.lu_factorizations
            < sol.stats.steps + sol.stats.rejected_steps + sol.stats.newton_failures
    );
    assert!(sol.stats.min_step_taken > 0.0 && sol.stats.min_step_taken < 1e-5);
}

/// Three masses on stiff nonlinear springs with damping (second order, m = 3), to
/// compare the reduced `m x m` linear algebra against the full `2m x 2m` one.
struct StiffTrio {
    declare_second_order: bool,
    analytic: bool,
}

impl OdeSystem for StiffTrio {
    fn dim(&self) -> usize {
        6
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        let (x, v) = y.split_at(3);
        dy[..3].copy_from_slice(v);
        // springs: wall-x0, x0-x1, x1-x2 with k (1 + s^2); dampers on each mass
        let k = [1e6, 3e5, 1e4];
        let s = [x[0], x[1] - x[0], x[2] - x[1]];
        let f: Vec<f64> = (0..3).map(|i| k[i] * s[i] * (1.0 + s[i] * s[i])).collect();
        dy[3] = -f[0] + f[1] - 20.0 * v[0];
        dy[4] = -f[1] + f[2] - 5.0 * v[1] * (1.0 + v[1] * v[1]);
        dy[5] = -f[2] - 0.1 * v[2];
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], jac: &mut [f64]) -> bool {
        if !self.analytic {
            return false;
        }
        let (x, v) = y.split_at(3);
        let k = [1e6, 3e5, 1e4];
        let s = [x[0], x[1] - x[0], x[2] - x[1]];
        let d: Vec<f64> = (0..3).map(|i| k[i] * (1.0 + 3.0 * s[i] * s[i])).collect();
        // only rows 3..6 are read in the second-order form: poison the first three
        let top = if self.declare_second_order {
            f64::NAN
        } else {
            0.0
        };
        jac[..18].fill(top);
        if !self.declare_second_order {
            for i in 0..3 {
                jac[i * 6 + 3 + i] = 1.0;
            }
        }
        jac[18..].fill(0.0);
        let row = |i: usize, j: usize| (3 + i) * 6 + j;
        jac[row(0, 0)] = -d[0] - d[1];
        jac[row(0, 1)] = d[1];
        jac[row(1, 0)] = d[1];
        jac[row(1, 1)] = -d[1] - d[2];
        jac[row(1, 2)] = d[2];
        jac[row(2, 1)] = d[2];
        jac[row(2, 2)] = -d[2];
        jac[row(0, 3)] = -20.0;
        jac[row(1, 4)] = -5.0 * (1.0 + 3.0 * v[1] * v[1]);
        jac[row(2, 5)] = -0.1;
        true
    }
    fn second_order_half(&self) -> Option<usize> {
        self.declare_second_order.then_some(3)
    }
}

#[test]
fn second_order_reduction_matches_full_linear_algebra() {
    let y0 = [0.01, -0.02, 0.05, 0.0, 3.0, -1.0];
    for analytic in [false, true] {
        let mut full = StiffTrio {
            declare_second_order: false,
            analytic,
        };
        let mut reduced = StiffTrio {
            declare_second_order: true,
            analytic,
        };
        let settings = tol(1e-7, 1e-10);
        let a = run(&mut full, &y0, 0.5, &settings).unwrap();
        let b = run(&mut reduced, &y0, 0.5, &settings).unwrap();
        // The same linear systems solved two ways; round-off flips a few of the
        // controller's decisions over thousands of steps, nothing more.
        let (sa, sb) = (a.stats.steps as f64, b.stats.steps as f64);
        assert!((sa - sb).abs() < 0.01 * sa, "steps {sa} vs {sb}");
        assert!(
            a.stats.steps > 50,
            "the problem must be stiff enough to test"
        );
        for i in 0..6 {
            let scale = a.y[i].abs().max(1e-3);
            assert!(
                (a.y[i] - b.y[i]).abs() < 1e-6 * scale,
                "analytic {analytic} component {i}: full {} reduced {}",
                a.y[i],
                b.y[i]
            );
        }
    }
    // The reduced solves against the full ones on one matrix, to round-off.
    let m = 4;
    let n = 2 * m;
    let mut jac = vec![0.0; n * n];
    for i in 0..m {
        jac[i * n + m + i] = 1.0;
        for j in 0..n {
            let x = ((i * 7 + j * 13) % 11) as f64 - 5.0;
            jac[(m + i) * n + j] = 1e4 * x + if j == i { -3e5 } else { 0.0 };
        }
    }
    let (fac1, alphn, betan) = (2e3, 1.5e3, 9e2);
    let mut full = Linear::new(n, None, false);
    let mut red = Linear::new(n, Some(m), false);
    assert!(full.decompose(&jac, fac1, alphn, betan));
    assert!(red.decompose(&jac, fac1, alphn, betan));
    let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
    let c: Vec<f64> = (0..n).map(|i| (i as f64 * 1.3).cos()).collect();
    let (mut x1, mut x2) = (b.clone(), b.clone());
    full.solve_real(&mut x1);
    red.solve_real(&mut x2);
    let (mut re1, mut im1, mut re2, mut im2) = (b.clone(), c.clone(), b.clone(), c.clone());
    full.solve_complex(&mut re1, &mut im1);
    red.solve_complex(&mut re2, &mut im2);
    for (u, v) in [(&x1, &x2), (&re1, &re2), (&im1, &im2)] {
        for i in 0..n {
            assert!(
                (u[i] - v[i]).abs() <= 1e-12 * u.iter().fold(0.0f64, |a, x| a.max(x.abs())),
                "entry {i}: full {} reduced {}",
                u[i],
                v[i]
            );
        }
    }
    // A wrong half size is refused.
    struct Wrong;
    impl OdeSystem for Wrong {
        fn dim(&self) -> usize {
            3
        }
        fn rhs(&mut self, _t: f64, _y: &[f64], dy: &mut [f64]) {
            dy.fill(0.0);
        }
        fn second_order_half(&self) -> Option<usize> {
            Some(1)
        }
    }
    let e = run(&mut Wrong, &[0.0; 3], 1.0, &tol(1e-6, 1e-9)).unwrap_err();
    assert!(
        e.error.to_string().contains("second_order_half"),
        "{}",
        e.error
    );
}

#[test]
fn robertson_conserves_mass() {
    let mut sys = Robertson;
    let settings = RadauSettings {
        rtol: 1e-6,
        atol: vec![1e-8, 1e-14, 1e-8],
        initial_step: 0.0,
        ..RadauSettings::default()
    };
    let mut worst_sum = 0.0f64;
    let mut most_negative = 0.0f64;
    let mut at40 = None;
    let sol = integrate(
        &mut sys,
        0.0,
        &[1.0, 0.0, 0.0],
        1e5,
        &[40.0],
        &settings,
        |_, y| {
            at40 = Some(y.to_vec());
            Control::Continue
        },
        |_, y, _| {
            worst_sum = worst_sum.max((y.iter().sum::<f64>() - 1.0).abs());
            most_negative = most_negative.min(y.iter().copied().fold(0.0, f64::min));
        },
    )
    .unwrap();
    eprintln!(
        "robertson: {:?}\n  y = {:?}, worst |sum-1| = {worst_sum:e}, min y = {most_negative:e}",
        sol.stats, sol.y
    );
    assert!(worst_sum < 1e-8, "sum drift {worst_sum}");
    assert!(most_negative > -1e-12, "negative state {most_negative}");
    // Classical values at t = 40.
    let y40 = at40.expect("sample at t = 40");
    let expected = [0.715_827_068_7, 9.185_534_764e-6, 0.284_163_745_7];
    for i in 0..3 {
        let rel = (y40[i] - expected[i]).abs() / expected[i];
        assert!(rel < 1e-4, "t = 40, component {i}: rel err {rel}");
    }
    assert!(sol.stats.steps < 500, "steps {}", sol.stats.steps);
}

/// Global error (x, v/omega) at t_end against the exact solution, and the amplitude.
fn oscillator(rtol: f64, periods: f64) -> (f64, f64, IntegrationStats) {
    let omega = 2.0 * PI * 1e4;
    let mut sys = Oscillator { omega };
    let settings = RadauSettings {
        rtol,
        atol: vec![rtol, rtol * omega],
        initial_step: 0.0,
        ..RadauSettings::default()
    };
    let t_end = periods / 1e4;
    let sol = run(&mut sys, &[1.0, 0.0], t_end, &settings).unwrap();
    let (x, u) = (sol.y[0], sol.y[1] / omega);
    let err = ((x - (omega * t_end).cos()).powi(2) + (u + (omega * t_end).sin()).powi(2)).sqrt();
    let amp = (x * x + u * u).sqrt();
    (err, amp, sol.stats)
}

#[test]
fn harmonic_oscillator_amplitude_and_convergence() {
    let (_, amp, stats) = oscillator(1e-10, 10.0);
    eprintln!(
        "oscillator rtol 1e-10: amplitude error {:e}, {stats:?}",
        amp - 1.0
    );
    assert!((amp - 1.0).abs() < 1e-5, "amplitude {amp}");
    let (e6, a6, s6) = oscillator(1e-6, 3.0);
    let (e8, a8, s8) = oscillator(1e-8, 3.0);
    eprintln!("oscillator 3 periods: rtol 1e-6 err {e6:e} amp {a6} ({} steps); rtol 1e-8 err {e8:e} amp {a8} ({} steps)", s6.steps, s8.steps);
    assert!(e8 < e6 / 10.0, "no convergence: {e6} -> {e8}");
    assert!((a8 - 1.0).abs() < 1e-5, "amplitude at rtol 1e-8: {a8}");
    assert!(s8.steps > s6.steps);
}

/// Samples every 1 ms of the decay problem; returns the worst sample error, the number
/// of accepted steps and the number of samples that fall strictly inside a step.
fn dense_decay(rtol: f64, max_step: f64) -> (f64, usize, usize) {
    let mut sys = Decay { lambda: 1000.0 };
    let times: Vec<f64> = (0..=1000).map(|i| i as f64 * 1e-3).collect();
    let mut got = Vec::new();
    let mut step_times = Vec::new();
    let settings = RadauSettings {
        max_step,
        ..tol(rtol, rtol * 1e-3)
    };
    let sol = integrate(
        &mut sys,
        0.0,
        &[0.0],
        1.0,
        &times,
        &settings,
        |t, y| {
            got.push((t, y[0]));
            Control::Continue
        },
        |t, _, _| step_times.push(t),
    )
    .unwrap();
    assert_eq!(got.len(), times.len());
    assert_eq!(got[0], (0.0, 0.0));
    let mut worst = 0.0f64;
    for (&(t, y), &ts) in got.iter().zip(&times) {
        assert_eq!(t, ts, "samples in order at the requested times");
        worst = worst.max((y - sys.exact(t)).abs());
    }
    let interior = times.iter().filter(|t| !step_times.contains(t)).count();
    eprintln!(
        "dense output rtol {rtol:e} max_step {max_step}: worst abs err {worst:e}, {} steps, \
         {interior} interior samples",
        sol.stats.steps
    );
    (worst, sol.stats.steps, interior)
}

#[test]
fn dense_output_between_steps() {
    // With a step limit the collocation polynomial is as accurate as the steps.
    let (worst, steps, interior) = dense_decay(1e-6, 0.02);
    assert!(steps < 200);
    assert!(interior > 900, "samples should fall between steps");
    assert!(worst < 2e-6, "dense output error {worst}");
    // Unlimited steps become very long (h ~ 0.7 s); the interpolant is only O(h^4)
    // accurate there, but it still converges with the tolerance.
    let (w6, steps6, _) = dense_decay(1e-6, f64::INFINITY);
    let (w9, _, _) = dense_decay(1e-9, f64::INFINITY);
    assert!(steps6 < 50);
    assert!(w6 < 5e-4, "dense output error {w6}");
    assert!(
        w9 < w6 / 30.0,
        "dense output does not converge: {w6} -> {w9}"
    );
}

#[test]
fn analytic_and_fd_jacobians_agree() {
    let fd = vdp(1e-6, false);
    let an = vdp(1e-6, true);
    eprintln!("fd {:?}\nanalytic {:?}", fd.stats, an.stats);
    for i in 0..2 {
        let rel = (fd.y[i] - an.y[i]).abs() / an.y[i].abs();
        assert!(rel < 1e-5, "component {i}: {rel}");
    }
    assert_eq!(an.stats.jacobian_rhs_evals, 0);
    assert!(an.stats.jacobian_evals > 0);
    assert_eq!(fd.stats.jacobian_rhs_evals, 2 * fd.stats.jacobian_evals);
    // Apart from the Jacobians, the runs cost about the same.
    let fd_other = fd.stats.rhs_evals - fd.stats.jacobian_rhs_evals;
    assert!(an.stats.rhs_evals as f64 <= 1.2 * fd_other as f64);
}

#[test]
fn blowup_fails_near_singularity() {
    let mut sys = Blowup;
    let mut last_sample = 0.0;
    let times: Vec<f64> = (0..=20).map(|i| i as f64 * 0.1).collect();
    let failure = integrate(
        &mut sys,
        0.0,
        &[1.0],
        2.0,
        &times,
        &RadauSettings::default(),
        |t, _| {
            last_sample = t;
            Control::Continue
        },
        |_, _, _| {},
    )
    .expect_err("y' = y^2 blows up at t = 1");
    eprintln!(
        "blowup: {} at t = {}, y = {:?}, {:?}",
        failure.error, failure.t, failure.y, failure.stats
    );
    // The numerical blow-up time is within the tolerance of the exact one.
    assert!((failure.t - 1.0).abs() < 1e-5, "t = {}", failure.t);
    assert!(
        failure.y[0].is_finite() && failure.y[0] > 1e8,
        "y = {}",
        failure.y[0]
    );
    assert!(matches!(
        failure.error,
        IntegrationError::StepSizeUnderflow { .. } | IntegrationError::NonFinite { .. }
    ));
    assert!(failure.stats.steps > 10);
    assert!(
        (0.9..=1.0).contains(&last_sample),
        "last sample {last_sample}"
    );
}

#[test]
fn halving_tolerance_converges() {
    let reference = vdp(1e-10, true);
    // Scaled distance in units of the requested tolerance.
    let dist = |a: &[f64], b: &[f64], rtol: f64| {
        (0..2)
            .map(|i| (a[i] - b[i]).abs() / (rtol * (1.0 + reference.y[i].abs())))
            .fold(0.0, f64::max)
    };
    let mut errors = Vec::new();
    for rtol in [1e-5, 1e-6, 1e-7] {
        let a = vdp(rtol, true);
        let b = vdp(rtol / 2.0, true);
        let change = dist(&a.y, &b.y, rtol);
        let err = dist(&a.y, &reference.y, rtol);
        eprintln!(
            "rtol {rtol:e}: halving changes the end value by {change:.3} tolerances, \
             error {err:.3} tolerances"
        );
        // The error control promises errors of about one tolerance unit; halving the
        // tolerance must move the result by less than that.
        assert!(change > 0.0 && change < 1.0, "rtol {rtol}: change {change}");
        assert!(err < 1.0, "rtol {rtol}: error {err}");
        errors.push(err * rtol);
    }
    assert!(errors[2] < errors[0] / 10.0, "no convergence: {errors:?}");
}

/// Decay that asks to stop once its right-hand side has been evaluated `after`
/// times (a Ctrl-C arriving between samples).
struct StopsSoon {
    decay: Decay,
    calls: usize,
    after: usize,
}

impl OdeSystem for StopsSoon {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.calls += 1;
        self.decay.rhs(t, y, dy);
    }
    fn stop_requested(&self) -> bool {
        self.calls >= self.after
    }
}

/// A stop request ends the run at the next accepted step, long before the next
/// sample, with the state there on the solution (not at a sample time).
#[test]
fn a_stop_request_ends_the_run_between_samples() {
    let mut sys = StopsSoon {
        decay: Decay { lambda: 1000.0 },
        calls: 0,
        after: 30,
    };
    let mut steps = 0;
    let sol = integrate(
        &mut sys,
        0.0,
        &[0.0],
        10.0,
        &[10.0],
        &RadauSettings::default(),
        |_, _| Control::Continue,
        |_, _, _| steps += 1,
    )
    .unwrap();
    assert!(sol.stopped);
    assert!(sol.t > 0.0 && sol.t < 10.0, "stopped at {}", sol.t);
    assert_eq!(steps, sol.stats.steps, "one check per accepted step");
    assert!((sol.y[0] - sys.decay.exact(sol.t)).abs() < 1e-5);
}

#[test]
fn stop_and_invalid_settings() {
    let mut sys = Decay { lambda: 1000.0 };
    let mut count = 0;
    let sol = integrate(
        &mut sys,
        0.0,
        &[0.0],
        1.0,
        &[0.1, 0.2, 0.3],
        &RadauSettings::default(),
        |_, _| {
            count += 1;
            if count == 2 {
                Control::Stop
            } else {
                Control::Continue
            }
        },
        |_, _, _| {},
    )
    .unwrap();
    assert!(sol.stopped);
    assert_eq!(sol.t, 0.2);
    assert!((sol.y[0] - sys.exact(0.2)).abs() < 1e-5);

    let bad = RadauSettings {
        atol: vec![1e-9, 1e-9],
        ..RadauSettings::default()
    };
    assert!(matches!(
        bad.validate(3),
        Err(IntegrationError::InvalidSetting { field: "atol", .. })
    ));
    assert!(RadauSettings {
        rtol: 0.0,
        ..RadauSettings::default()
    }
    .validate(1)
    .is_err());
    assert!(RadauSettings::default().validate(5).is_ok());
    let err = run(&mut sys, &[0.0], 1.0, &bad).unwrap_err();
    assert!(matches!(err.error, IntegrationError::InvalidSetting { .. }));
    let unsorted = integrate(
        &mut sys,
        0.0,
        &[0.0],
        1.0,
        &[0.5, 0.2],
        &RadauSettings::default(),
        |_, _| Control::Continue,
        |_, _, _| {},
    );
    assert!(unsorted.is_err());
}

/// Block on a belt (0.1 m/s) held by a spring, with a tanh-regularised Stribeck friction
/// law: stick-slip with a friction slope of ~6e6 N s/m in the stick band.
struct StickSlip {
    vreg: f64,
    analytic: bool,
}

impl StickSlip {
    const BELT: f64 = 0.1;
}

impl OdeSystem for StickSlip {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        let vrel = y[1] - Self::BELT;
        let mu = (vrel / self.vreg).tanh() * (0.3 + 0.3 * (-vrel.abs() / 0.05).exp());
        dy[0] = y[1];
        dy[1] = -100.0 * y[0] - 9.81 * mu;
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], jac: &mut [f64]) -> bool {
        if !self.analytic {
            return false;
        }
        let vrel = y[1] - Self::BELT;
        let u = vrel / self.vreg;
        let e = 0.3 * (-vrel.abs() / 0.05).exp();
        let dmu = (0.3 + e) / (self.vreg * u.cosh().powi(2)) - u.tanh() * e * vrel.signum() / 0.05;
        jac.copy_from_slice(&[0.0, 1.0, -100.0, -9.81 * dmu]);
        true
    }
}

#[test]
fn stick_slip_with_per_component_atol() {
    let vreg = 1e-6;
    let stick_slip = |analytic: bool, rtol: f64, atol_v: f64| {
        let mut sys = StickSlip { vreg, analytic };
        let settings = RadauSettings {
            rtol,
            atol: vec![1e-9, atol_v],
            ..RadauSettings::default()
        };
        let mut slips = 0;
        let mut sticking = true;
        let sol = integrate(
            &mut sys,
            0.0,
            &[0.0, 0.0],
            5.0,
            &[],
            &settings,
            |_, _| Control::Continue,
            |_, y, _| {
                let now = (y[1] - StickSlip::BELT).abs() < 1e3 * vreg;
                if sticking && !now {
                    slips += 1;
                }
                sticking = now;
            },
        )
        .expect("stick-slip");
        (sol, slips)
    };
    let (reference, _) = stick_slip(true, 1e-9, 1e-11);
    let (an, slips) = stick_slip(true, 1e-6, 0.1 * vreg);
    let (fd, _) = stick_slip(false, 1e-6, 0.1 * vreg);
    eprintln!(
        "stick-slip: reference {:?} {:?}\n  analytic {:?} {:?} ({slips} slips)\n  fd {:?} {:?}",
        reference.y, reference.stats, an.y, an.stats, fd.y, fd.stats
    );
    assert!(
        slips >= 4,
        "expected repeated stick-slip, got {slips} slips"
    );
    for sol in [&an, &fd] {
        assert!(sol.stats.steps < 1000, "steps {}", sol.stats.steps);
        assert!((sol.y[0] - reference.y[0]).abs() < 1e-6, "x {:?}", sol.y);
        assert!((sol.y[1] - reference.y[1]).abs() < 1e-5, "v {:?}", sol.y);
    }
}

/// Fixed-fixed chain of `N` masses with stiff springs and stiffness-proportional
/// damping, y = (x, x'), n = 2N; modes are discrete sines, so it has a closed form.
struct Chain {
    masses: usize,
    k_over_m: f64,
    beta: f64,
    analytic: bool,
}

impl Chain {
    /// Stiffness operator (K/m) x for the fixed-fixed chain.
    fn stiffness(&self, x: &[f64], out: &mut [f64]) {
        let n = self.masses;
        for i in 0..n {
            let left = if i > 0 { x[i - 1] } else { 0.0 };
            let right = if i + 1 < n { x[i + 1] } else { 0.0 };
            out[i] = self.k_over_m * (2.0 * x[i] - left - right);
        }
    }

    fn mode(&self, j: usize, i: usize) -> f64 {
        (PI * (j * (i + 1)) as f64 / (self.masses + 1) as f64).sin()
    }

    fn omega(&self, j: usize) -> f64 {
        2.0 * self.k_over_m.sqrt() * (PI * j as f64 / (2 * (self.masses + 1)) as f64).sin()
    }

    /// Exact displacement of mass `i` at `t` for modal amplitudes `amps` at rest.
    fn exact(&self, amps: &[(usize, f64)], i: usize, t: f64) -> f64 {
        amps.iter()
            .map(|&(j, a)| {
                let w = self.omega(j);
                let z = 0.5 * self.beta * w;
                let wd = w * (1.0 - z * z).sqrt();
                let q = a
                    * (-z * w * t).exp()
                    * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin());
                q * self.mode(j, i)
            })
            .sum()
    }
}

impl OdeSystem for Chain {
    fn dim(&self) -> usize {
        2 * self.masses
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.masses;
        let (x, v) = y.split_at(n);
        let (dx, dv) = dy.split_at_mut(n);
        dx.copy_from_slice(v);
        self.stiffness(x, dv);
        let mut kv = [0.0; 256];
        self.stiffness(v, &mut kv[..n]);
        for i in 0..n {
            dv[i] = -dv[i] - self.beta * kv[i];
        }
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], jac: &mut [f64]) -> bool {
        if !self.analytic {
            return false;
        }
        let n = self.masses;
        let dim = 2 * n;
        jac.fill(0.0);
        for i in 0..n {
            jac[i * dim + n + i] = 1.0;
            for (j, kij) in [(i.wrapping_sub(1), -1.0), (i, 2.0), (i + 1, -1.0)] {
                if j < n {
                    jac[(n + i) * dim + j] = -self.k_over_m * kij;
                    jac[(n + i) * dim + n + j] = -self.beta * self.k_over_m * kij;
                }
            }
        }
        true
    }
}

#[test]
fn stiff_chain_with_200_states() {
    let amps = [(1usize, 1e-3), (3usize, 3e-4)];
    for analytic in [true, false] {
        let mut sys = Chain {
            masses: 100,
            k_over_m: 1e9,
            beta: 3.2e-7,
            analytic,
        };
        let top = sys.omega(100) / (2.0 * PI);
        let n = sys.masses;
        let mut y0 = vec![0.0; 2 * n];
        for (i, x) in y0[..n].iter_mut().enumerate() {
            *x = amps.iter().map(|&(j, a)| a * sys.mode(j, i)).sum();
        }
        let settings = RadauSettings {
            rtol: 1e-6,
            atol: [vec![1e-9; n], vec![1e-9 * sys.omega(3); n]].concat(),
            ..RadauSettings::default()
        };
        let t_end = 0.02;
        let start = std::time::Instant::now();
        let sol = run(&mut sys, &y0, t_end, &settings).expect("chain");
        let elapsed = start.elapsed();
        let worst = (0..n)
            .map(|i| (sol.y[i] - sys.exact(&amps, i, t_end)).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "chain n = {} (top mode {top:.0} Hz), analytic {analytic}: worst err {worst:e} \
             in {elapsed:?}, {:?}",
            2 * n,
            sol.stats
        );
        assert!(top > 9e3);
        assert!(worst < 1e-8, "worst displacement error {worst}");
        assert!(sol.stats.steps < 1000, "steps {}", sol.stats.steps);
        // Linear problem: Newton converges at once, so the Jacobian is never redone.
        assert_eq!(sol.stats.jacobian_evals, 1);
    }
}

/// `y' = 1` below `y = 1` and `y' = -y` above it: one event, at `t = 1`.
struct Kink {
    above: bool,
}

impl OdeSystem for Kink {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = if self.above { -y[0] } else { 1.0 };
    }
    fn n_switching(&self) -> usize {
        1
    }
    fn lock_modes(&mut self, _t: f64, y: &[f64]) {
        self.above = y[0] >= 1.0 - 1e-12;
    }
    fn switching(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        // above: never leaves; below: until y reaches 1
        g[0] = if self.above { 1.0 } else { 1.0 - y[0] };
    }
}

#[test]
fn the_step_trace_has_a_line_per_attempt_and_event_and_changes_nothing() {
    let dir = std::env::temp_dir().join(format!("foxtail-step-trace-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("trace.csv");
    let _ = std::fs::remove_file(&path);
    let settings = |trace: Option<std::path::PathBuf>| RadauSettings {
        step_trace: trace,
        ..tol(1e-6, 1e-9)
    };
    let plain = run(&mut Kink { above: false }, &[0.0], 3.0, &settings(None)).unwrap();
    let traced = run(
        &mut Kink { above: false },
        &[0.0],
        3.0,
        &settings(Some(path.clone())),
    )
    .unwrap();
    // y(3) = exp(-2): the kink was located
    assert!((plain.y[0] - (-2.0f64).exp()).abs() < 1e-6, "{:?}", plain.y);
    assert_eq!(plain.y, traced.y);
    assert_eq!(plain.stats, traced.stats);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(super::trace::HEADER));
    let (mut attempts, mut events, mut accepted) = (0, 0, 0);
    let mut runs = std::collections::BTreeSet::new();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), 10, "{l}");
        runs.insert(f[1].to_string());
        match f[0] {
            "attempt" => {
                attempts += 1;
                accepted += (f[4] == "accepted") as usize;
            }
            "event" => {
                events += 1;
                assert!((f[2].parse::<f64>().unwrap() - 1.0).abs() < 1e-6, "{l}");
            }
            other => panic!("unknown kind {other}"),
        }
    }
    let s = &traced.stats;
    assert_eq!(runs.len(), 1, "one integration, one run tag: {runs:?}");
    assert_eq!(events, 1);
    assert_eq!(s.events, 1);
    assert_eq!(accepted, s.steps);
    assert_eq!(attempts, s.steps + s.rejected_steps + s.newton_failures);
    let _ = std::fs::remove_dir_all(&dir);
}

/// [`Chain`] as a second-order system whose masses fall into two named groups.
struct GroupedChain(Chain);

impl OdeSystem for GroupedChain {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.0.rhs(t, y, dy)
    }
    fn second_order_half(&self) -> Option<usize> {
        Some(self.0.masses)
    }
    fn state_groups(&self) -> Vec<(String, std::ops::Range<usize>)> {
        vec![("left".into(), 0..2), ("right".into(), 2..self.0.masses)]
    }
}

#[test]
fn the_groups_errors_make_up_each_attempts_error() {
    let dir = std::env::temp_dir().join(format!("foxtail-step-groups-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (trace, groups) = (dir.join("trace.csv"), dir.join("groups.csv"));
    let _ = std::fs::remove_file(&trace);
    let _ = std::fs::remove_file(&groups);
    let n = 6;
    let mut sys = GroupedChain(Chain {
        masses: n,
        k_over_m: 1e4,
        beta: 1e-3,
        analytic: true,
    });
    let mut y0 = vec![0.0; 2 * n];
    y0[0] = 1e-3;
    let settings = RadauSettings {
        step_trace: Some(trace.clone()),
        step_trace_groups: Some(groups.clone()),
        ..tol(1e-6, 1e-9)
    };
    let sol = run(&mut sys, &y0, 0.05, &settings).unwrap();
    let text = std::fs::read_to_string(&groups).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    // positions 0..2 and their velocities 6..8; positions 2..6 and velocities 8..12
    assert_eq!(&head[2..], ["left[4]", "right[8]"], "{head:?}");
    let mut attempts = 0;
    for l in lines {
        let f: Vec<f64> = l.split(',').skip(5).map(|x| x.parse().unwrap()).collect();
        let (err, nd) = (f[0], f[1]);
        assert_eq!(nd, 12.0, "{l}");
        let whole = ((4.0 * f[2] * f[2] + 8.0 * f[3] * f[3]) / nd).sqrt();
        if err > 1e-10 {
            assert!(
                (whole - err).abs() <= 1e-12 * err,
                "{l}: {whole} against {err}"
            );
        } else {
            // RADAU5's floor on the error norm
            assert!(whole <= 1e-10, "{l}");
        }
        attempts += 1;
    }
    let s = &sol.stats;
    assert!(s.steps > 20, "{s:?}");
    assert_eq!(attempts, s.steps + s.rejected_steps);
    let _ = std::fs::remove_dir_all(&dir);
}
