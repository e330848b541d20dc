//! The step loop of one [`super::integrate`] run: the state between step attempts
//! ([`Stepper`]), one attempt (matrices, Newton, the error test) and its consequences:
//! the accepted step (advance, event location, samples, the next step), the rejected
//! one, and the restart at an event. The parts it calls (controller, Newton, error
//! estimate, Jacobian/LU reuse policy, dense output, event location) are free
//! functions or [`Work`] methods in their own files, none of which refers back here.

use super::controller::{self, QUOT1, QUOT2};
use super::jacobian_update::{after_accept, after_failure, Need};
use super::newton::{newton_iteration, Newton, NewtonSettings};
use super::report::{Control, IntegrationError, IntegrationStats, Solution};
use super::settings::RadauSettings;
use super::system::OdeSystem;
use super::tableau::{Coeffs, Shifts};
use super::trace::StepTrace;
use super::work::{all_finite, Work};

/// The state of one [`integrate`] run between step attempts: the system, the accepted
/// point `(t, y)`, the work buffers and the step controller's memory (RADAU5's
/// variables, by their names there).
pub(super) struct Stepper<'a, S: OdeSystem> {
    sys: &'a mut S,
    settings: &'a RadauSettings,
    k: Coeffs,
    w: Work,
    pub(super) stats: IntegrationStats,
    /// The last accepted time and state.
    pub(super) t: f64,
    pub(super) y: Vec<f64>,
    t_end: f64,
    /// Largest step: `max_step`, at most the interval.
    hmax: f64,
    /// Number of differential states (the rest are algebraic).
    nd: usize,
    newton: NewtonSettings,
    /// Switching functions at the start of the step (`g_old`) and its end (`g_new`).
    g_old: Vec<f64>,
    g_new: Vec<f64>,
    /// The step size of the next attempt.
    h: f64,
    /// The next attempt ends at `t_end`.
    last: bool,
    /// A first step (at the start or after an event): Newton from zero, the refined
    /// error estimate, a rejection retries with a tenth of the step.
    first: bool,
    /// The last attempt was rejected (or failed in Newton or the factorisation).
    reject: bool,
    /// The Jacobian was evaluated at the current point.
    caljac: bool,
    /// RADAU5's `FACCON`, carried across Newton iterations.
    faccon: f64,
    /// The last Newton iteration's contraction rate.
    theta: f64,
    /// The last accepted step's size (its dense output's).
    hold: f64,
    /// The last accepted step's size and error, for Gustafsson's controller.
    hacc: f64,
    erracc: f64,
    /// The shifts the iteration matrices were factorised with.
    shifts: Shifts,
    /// Singular factorisations in a row.
    nsing: usize,
    /// Step attempts so far.
    attempts: usize,
    /// What the next attempt must redo first.
    need: Need,
    /// The per-attempt trace, when the settings ask for one.
    trace: Option<StepTrace>,
}

impl<'a, S: OdeSystem> Stepper<'a, S> {
    pub(super) fn new(
        sys: &'a mut S,
        settings: &'a RadauSettings,
        t0: f64,
        y0: &[f64],
        t_end: f64,
        nd: usize,
    ) -> Self {
        let n = sys.dim();
        let half = sys.second_order_half();
        let w = Work::new(n, half, sys.solves_iteration_matrices(), settings);
        let nsw = sys.n_switching();
        let newton = NewtonSettings {
            max_iterations: settings.max_newton_iterations,
            tolerance: (10.0 * f64::EPSILON / w.rtol).max(0.03f64.min(w.rtol.sqrt())),
            reuse_theta: settings.jacobian_reuse_theta,
        };
        let trace = StepTrace::open(
            settings.step_trace.as_deref(),
            half,
            settings.step_trace_groups.as_deref(),
            || sys.state_groups(),
            nd,
        );
        Self {
            sys,
            settings,
            k: Coeffs::new(),
            w,
            stats: IntegrationStats::default(),
            t: t0,
            y: y0.to_vec(),
            t_end,
            hmax: settings.max_step.min(t_end - t0),
            nd,
            newton,
            g_old: vec![0.0; nsw],
            g_new: vec![0.0; nsw],
            h: 0.0,
            last: false,
            first: true,
            reject: false,
            caljac: false,
            faccon: 1.0,
            theta: 0.0,
            hold: 0.0,
            hacc: 0.0,
            erracc: 1e-2,
            shifts: Shifts::default(),
            nsing: 0,
            attempts: 0,
            need: Need::Jacobian,
            trace,
        }
    }

    /// The run's result at `t` with the current state.
    fn solution(&mut self, t: f64, stopped: bool) -> Solution {
        Solution {
            t,
            y: std::mem::take(&mut self.y),
            stats: std::mem::take(&mut self.stats),
            stopped,
        }
    }

    /// The run's result when a sample callback stopped it at the sample `ts` (whose
    /// state is in `w.ysample`).
    fn sample_solution(&mut self, ts: f64) -> Solution {
        Solution {
            t: ts,
            y: self.w.ysample.clone(),
            stats: std::mem::take(&mut self.stats),
            stopped: true,
        }
    }

    /// The whole run: the start (modes, `f`, samples at `t0`, the first step), then step
    /// attempts until one ends it.
    pub(super) fn run(
        &mut self,
        times: &[f64],
        on_sample: &mut impl FnMut(f64, &[f64]) -> Control,
        on_step: &mut impl FnMut(f64, &[f64], &IntegrationStats),
    ) -> Result<Solution, IntegrationError> {
        let (t0, t_end) = (self.t, self.t_end);
        if !all_finite(&self.y) {
            return Err(IntegrationError::NonFinite { t: t0 });
        }
        if !self.g_old.is_empty() {
            self.sys.lock_modes(t0, &self.y);
            self.sys.consistent_algebraic(t0, &mut self.y);
            self.sys.switching(t0, &self.y, &mut self.g_old);
        }
        self.sys.rhs(t0, &self.y, &mut self.w.fx);
        self.stats.rhs_evals += 1;
        if !all_finite(&self.w.fx) {
            return Err(IntegrationError::NonFinite { t: t0 });
        }
        self.w.update_scal(&self.y);

        let mut next_sample = 0usize;
        while next_sample < times.len() && times[next_sample] <= t0 {
            if on_sample(t0, &self.y) == Control::Stop {
                return Ok(self.solution(t0, true));
            }
            next_sample += 1;
        }
        if t_end - t0 <= 10.0 * f64::EPSILON * t_end.abs() {
            // Empty (or round-off sized) interval: nothing to integrate.
            for &ts in &times[next_sample..] {
                if on_sample(ts, &self.y) == Control::Stop {
                    return Ok(self.solution(ts, true));
                }
            }
            return Ok(self.solution(t_end, false));
        }

        let h = if self.settings.initial_step > 0.0 {
            self.settings.initial_step
        } else {
            controller::initial_step_guess(
                self.sys,
                t0,
                &self.y,
                &mut self.w,
                self.hmax,
                &mut self.stats,
            )
        }
        .min(self.hmax);
        self.h = h;
        // never a round-off remainder here: the interval is longer (checked above)
        let at_end = self.clamp_to_end();
        debug_assert!(!at_end);
        let h = self.h;
        self.hold = h;
        self.hacc = h;

        loop {
            if let Some(solution) = self.attempt(times, &mut next_sample, on_sample, on_step)? {
                return Ok(solution);
            }
        }
    }

    /// Redo the Jacobian and the factorisations where [`Need`] says. False when the
    /// factorisation was singular and the step has been halved for a retry.
    fn prepare_matrices(&mut self) -> Result<bool, IntegrationError> {
        if self.need == Need::Jacobian {
            self.w
                .jacobian(self.sys, self.t, &self.y, &mut self.stats)?;
            self.caljac = true;
            self.need = Need::Decompose;
        }
        if self.need == Need::Decompose {
            self.shifts = self.k.shifts(self.h);
            let Shifts { fac1, alphn, betan } = self.shifts;
            self.stats.lu_factorizations += 1;
            if !self
                .w
                .lin
                .decompose_by(self.sys, &self.w.jac, fac1, alphn, betan)
            {
                self.nsing += 1;
                if self.nsing >= 5 {
                    return Err(IntegrationError::SingularMatrix { t: self.t });
                }
                self.h *= 0.5;
                self.reject = true;
                self.last = false;
                self.need = after_failure(self.caljac);
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// One step attempt: matrices, Newton, the error test, then the accepted step's
    /// consequences or the retry. `Some` when the run has ended.
    fn attempt(
        &mut self,
        times: &[f64],
        next_sample: &mut usize,
        on_sample: &mut impl FnMut(f64, &[f64]) -> Control,
        on_step: &mut impl FnMut(f64, &[f64], &IntegrationStats),
    ) -> Result<Option<Solution>, IntegrationError> {
        let (t, h) = (self.t, self.h);
        if (!self.last && h < self.settings.min_step) || 0.1 * h <= t.abs() * f64::EPSILON {
            return Err(IntegrationError::StepSizeUnderflow { t, h });
        }
        if !self.prepare_matrices()? {
            return Ok(None);
        }
        let h = self.h;
        self.attempts += 1;
        if self.attempts > self.settings.max_steps {
            return Err(IntegrationError::TooManySteps {
                t,
                steps: self.attempts - 1,
            });
        }
        let xph = if self.last { self.t_end } else { t + h };

        self.w.starting_values(&self.k, self.first, h, self.hold);
        let newton = newton_iteration(
            self.sys,
            &self.k,
            &mut self.w,
            t,
            h,
            xph,
            &self.y,
            self.shifts,
            self.nd,
            &self.newton,
            &mut self.faccon,
            &mut self.stats,
        );
        self.theta = newton.theta;
        match newton.outcome {
            Newton::Converged => {}
            Newton::Failed | Newton::Slow(_) => {
                if let Some(tr) = &mut self.trace {
                    tr.newton_failure(t, h, newton.iterations, self.first);
                }
                self.stats.newton_failures += 1;
                self.h *= match newton.outcome {
                    Newton::Slow(f) => f,
                    _ => 0.5,
                };
                self.reject = true;
                self.last = false;
                self.need = after_failure(self.caljac);
                return Ok(None);
            }
        }

        let refine = self.first || self.reject;
        let err = self.w.error_estimate(
            self.sys,
            &self.k,
            t,
            h,
            &self.y,
            self.nd,
            refine,
            &mut self.stats,
        );
        if let Some(tr) = &mut self.trace {
            let nd = self.nd;
            let (e, scal) = (&self.w.ftmp[..nd], &self.w.scal[..nd]);
            tr.attempt(t, h, err, newton.iterations, self.first, e, scal);
        }
        let (quot, hnew) =
            controller::proposal(err, newton.iterations, self.newton.max_iterations, h);
        if err < 1.0 {
            self.accept(xph, err, quot, hnew, times, next_sample, on_sample, on_step)
        } else {
            self.reject(hnew);
            Ok(None)
        }
    }

    /// The step to `xph` with error `err` passed: advance, locate an event in it, hand
    /// out its samples, then restart at the event or choose the next step. `Some` when
    /// the run has ended.
    #[allow(clippy::too_many_arguments)]
    fn accept(
        &mut self,
        xph: f64,
        err: f64,
        mut quot: f64,
        mut hnew: f64,
        times: &[f64],
        next_sample: &mut usize,
        on_sample: &mut impl FnMut(f64, &[f64]) -> Control,
        on_step: &mut impl FnMut(f64, &[f64], &IntegrationStats),
    ) -> Result<Option<Solution>, IntegrationError> {
        let h = self.h;
        self.first = false;
        self.nsing = 0;
        self.stats.steps += 1;
        if self.stats.steps > 1 {
            quot = quot.max(controller::gustafsson(h, err, self.hacc, self.erracc));
            hnew = h / quot;
        }
        self.hacc = h;
        self.erracc = err.max(1e-2);
        self.hold = h;
        let t_step_start = self.t;
        self.t = xph;
        for (y, z) in self.y.iter_mut().zip(&self.w.z3) {
            *y += z;
        }
        self.w.store_polynomial(&self.k);
        self.stats.last_step = h;
        self.stats.min_step_taken = if self.stats.steps == 1 {
            h
        } else {
            self.stats.min_step_taken.min(h)
        };
        if !all_finite(&self.y) {
            return Err(IntegrationError::NonFinite { t: self.t });
        }
        self.w.update_scal(&self.y);

        let event = self.find_event(t_step_start);
        if let Some(ts) = self.w.emit_samples(
            &self.k,
            self.t,
            self.hold,
            &self.y,
            times,
            next_sample,
            event.unwrap_or(self.t),
            on_sample,
        ) {
            return Ok(Some(self.sample_solution(ts)));
        }
        if let Some(te) = event {
            return self.restart_at_event(te, hnew, on_step);
        }
        on_step(self.t, &self.y, &self.stats);
        if self.sys.stop_requested() {
            return Ok(Some(self.solution(self.t, true)));
        }
        self.caljac = false;
        if self.last {
            return Ok(Some(self.solution(self.t, false)));
        }
        self.sys.rhs(self.t, &self.y, &mut self.w.fx);
        self.stats.rhs_evals += 1;
        if !all_finite(&self.w.fx) {
            return Err(IntegrationError::NonFinite { t: self.t });
        }
        Ok(self.choose_next_step(hnew, times, next_sample, on_sample))
    }

    /// After a rejected step with proposal `hnew`: retry smaller (a tenth on a first
    /// step), with new factorisations.
    fn reject(&mut self, hnew: f64) {
        self.reject = true;
        self.last = false;
        if self.first {
            self.h *= 0.1;
        } else {
            self.h = hnew;
        }
        self.stats.rejected_steps += 1;
        self.need = after_failure(self.caljac);
    }

    /// After an accepted step (not the last, no event) with proposal `hnew`: the next
    /// step's size and what it must redo; at a round-off remainder before `t_end` the
    /// run ends there, with the samples left.
    fn choose_next_step(
        &mut self,
        mut hnew: f64,
        times: &[f64],
        next_sample: &mut usize,
        on_sample: &mut impl FnMut(f64, &[f64]) -> Control,
    ) -> Option<Solution> {
        hnew = hnew.min(self.hmax);
        if self.reject {
            hnew = hnew.min(self.h);
        }
        self.reject = false;
        let reuse_jac = self.theta <= self.settings.jacobian_reuse_theta;
        if self.reaches_end(hnew) {
            self.h = hnew;
            if self.clamp_to_end() {
                // Round-off remainder: we are at t_end.
                self.t = self.t_end;
                if let Some(ts) = self.w.emit_samples(
                    &self.k,
                    self.t,
                    self.hold,
                    &self.y,
                    times,
                    next_sample,
                    f64::INFINITY,
                    on_sample,
                ) {
                    return Some(self.sample_solution(ts));
                }
                return Some(self.solution(self.t, false));
            }
            self.need = after_accept(reuse_jac, false);
        } else {
            let qt = hnew / self.h;
            let in_range = (QUOT1..=QUOT2).contains(&qt);
            if !(reuse_jac && in_range) {
                self.h = hnew;
            }
            self.need = after_accept(reuse_jac, in_range);
        }
        None
    }

    /// The event in the step just accepted, from `t_step_start` to `self.t`, if any:
    /// the earliest sign change of the switching functions that ended it negative, on
    /// the dense output (which follows the held mode's smooth piece, the system's own
    /// right-hand side up to the event). Without one, the end's switching functions
    /// become the next step's start.
    fn find_event(&mut self, t_step_start: f64) -> Option<f64> {
        if self.g_new.is_empty() {
            return None;
        }
        let t = self.t;
        self.sys.switching(t, &self.y, &mut self.g_new);
        if self.g_new.iter().any(|g| *g < 0.0) {
            // to a fraction of the step tied to its error control: a hundredth of
            // rtol' (so a jump of the right-hand side located late by the tolerance
            // moves the state by well under the step's error)
            let tol = (0.01 * self.w.rtol * (t - t_step_start)).max(4.0 * f64::EPSILON * t.abs());
            Some(self.w.locate_event(
                self.sys,
                &self.k,
                t_step_start,
                t,
                self.hold,
                &self.y,
                &self.g_old,
                &self.g_new,
                tol,
                &mut self.stats,
            ))
        } else {
            std::mem::swap(&mut self.g_old, &mut self.g_new);
            None
        }
    }

    /// Cut the step just accepted at the event `te` and restart from there in the new
    /// mode, as from a first step: Newton from zero, fresh Jacobian and factorisations,
    /// the refined error estimate, the next step `hnew` as proposed. Ends the run if
    /// the event is within round-off of `t_end`.
    fn restart_at_event(
        &mut self,
        te: f64,
        hnew: f64,
        on_step: &mut impl FnMut(f64, &[f64], &IntegrationStats),
    ) -> Result<Option<Solution>, IntegrationError> {
        self.w.dense(&self.k, te, self.t, self.hold, &self.y);
        self.y.copy_from_slice(&self.w.ysample);
        self.t = te;
        let t = te;
        self.stats.events += 1;
        if let Some(tr) = &mut self.trace {
            tr.event(te);
        }
        self.sys.lock_modes(t, &self.y);
        self.sys.consistent_algebraic(t, &mut self.y);
        self.sys.switching(t, &self.y, &mut self.g_old);
        self.w.update_scal(&self.y);
        on_step(t, &self.y, &self.stats);
        self.sys.rhs(t, &self.y, &mut self.w.fx);
        self.stats.rhs_evals += 1;
        if !all_finite(&self.w.fx) {
            return Err(IntegrationError::NonFinite { t });
        }
        self.first = true;
        self.reject = false;
        self.caljac = false;
        self.need = Need::Jacobian;
        self.h = hnew.min(self.hmax);
        self.last = false;
        if self.clamp_to_end() {
            return Ok(Some(self.solution(self.t_end, false)));
        }
        Ok(None)
    }

    /// Whether a step of `h` from `self.t` reaches `t_end` (to within 1e-4 of `h`,
    /// RADAU5's rule, so no sliver of a step is left after it).
    fn reaches_end(&self, h: f64) -> bool {
        self.t + h * 1.0001 >= self.t_end
    }

    /// The step bookkeeping that the start, an accepted step and a restart at an event
    /// share: if the next step `self.h` reaches `t_end`, it becomes the last one, cut
    /// to end there. True when what is left is a round-off remainder: the run is at
    /// `t_end`.
    fn clamp_to_end(&mut self) -> bool {
        if !self.reaches_end(self.h) {
            return false;
        }
        self.h = self.t_end - self.t;
        self.last = true;
        self.h <= 10.0 * f64::EPSILON * self.t_end.abs()
    }
}
