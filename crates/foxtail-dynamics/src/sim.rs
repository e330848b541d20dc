//! Running a scenario: the first-order ODE y = (q_F, q_dot_F) for the Radau IIA
//! integrator, sampling, progress, and the run report.

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use serde::Serialize;

use faer::c64;

use crate::iteration::BlockIteration;
use crate::jacobian::StructuredJacobian;
use foxtail_model::{ContactMode, FrictionMode, KinkBand, NormalMode};

use crate::model::{penetration, ContactPoint, KinematicsBuffers, Model, TipForces, Workspace};
use crate::radau::{
    integrate, Control, Failure, IntegrationStats, OdeSystem, RadauSettings, Solution,
};
// Re-exported at their old paths: the state and the default live below this module.
pub use crate::model::initial_state;
pub use crate::scenario::JACOBIAN_REUSE_THETA;
use crate::scenario::{SimulationConfig, SteadySlideStop, MAX_SAMPLES};
use crate::DynamicsError;

/// The equations of motion as an ODE.
pub struct RobotOde<'a> {
    /// The model.
    pub model: &'a Model,
    ws: Workspace,
    acc: Vec<f64>,
    /// Set when the mass matrix was singular in an evaluation.
    pub singular: bool,
    /// Use the structured Jacobian (default); false hands the integrator a dense
    /// finite-difference one (for comparisons).
    pub structured_jacobian: bool,
    /// Factorise the iteration matrices by block elimination over the bristles
    /// ([`crate::iteration`], default); false hands the integrator the dense Jacobian
    /// for its own dense LU (for comparisons). Needs `structured_jacobian`.
    pub block_iteration: bool,
    sj: StructuredJacobian,
    it: BlockIteration,
    /// The point of the last successful right-hand side (whose factorised mass matrix
    /// is still in `ws`), for the Jacobian that follows it.
    last_t: f64,
    last_y: Vec<f64>,
    /// Locate the contact law's switching points as integrator events and hold each
    /// contact's smooth piece between them ([`OdeSystem::n_switching`]); false: the
    /// right-hand side evaluates eq. 1 and 2 directly (default false here, true in
    /// [`simulate`] unless the scenario says otherwise).
    pub contact_events: bool,
    /// How far past a kink of the law a held piece may run before the switch is an
    /// event ([`KinkBand`]; [`simulate`] ties it to the tolerances).
    pub kink_band: KinkBand,
    /// The held mode of every contact point ([`Model::contact_points`] order).
    modes: Vec<ContactMode>,
    /// Each point's last friction switch (time, from, to), to catch a point riding a
    /// corner of sat.
    last_switch: Vec<Option<(f64, FrictionMode, FrictionMode)>>,
    points: Vec<ContactPoint>,
    kin: KinematicsBuffers,
    /// The bristle tips' changes of state at the located events, in time order.
    pub tip_events: Vec<TipEvent>,
    /// Each bristle tip's state when the modes were first chosen.
    pub initial_tip_states: Vec<TipState>,
    /// Each bristle tip's contact point index ([`Model::contact_points`] order).
    tip_points: Vec<usize>,
    /// Hold a sticking bristle point's friction force as an algebraic state
    /// ([`crate::scenario::SimulationConfig::friction_unknowns`]; needs
    /// `contact_events` and the block iteration). Set before integrating.
    pub friction_unknowns: bool,
    /// Which points were held before the last [`OdeSystem::lock_modes`].
    held_before: Vec<bool>,
}

/// A contact point whose friction switch (stick to slip or back) reverses within this
/// time of the previous one, s, is riding a corner of eq. 2's sat (loaded at the
/// friction limit, creeping at |v| = gamma, with a ripple far faster than any motion
/// the outputs resolve): it is put on eq. 2 across the corner (its kink rounded over the
/// kink band, [`foxtail_model::ContactLaw::forces_in_mode_banded`]) until its slip speed
/// leaves the corner ([`FrictionMode::Corner`]), instead of restarting the integrator
/// at every ripple. The gaits' genuine stick and slip phases last milliseconds.
pub const CORNER_CHATTER_S: f64 = 1e-5;

/// What a bristle tip is doing against its wall.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TipState {
    /// Off the wall (no normal force).
    Free,
    /// Pressed and held: slip speed below the characteristic velocity (eq. 2's linear
    /// part of sat).
    Stuck,
    /// Pressed and sliding forward at or above the characteristic velocity.
    SlidingForward,
    /// Pressed and sliding backward.
    SlidingBackward,
    /// Pressed and loaded at the friction limit, creeping at about the characteristic
    /// velocity (riding a corner of sat, see [`CORNER_CHATTER_S`]).
    AtLimit,
}

impl TipState {
    fn of(mode: ContactMode) -> TipState {
        match (mode.normal, mode.friction) {
            (NormalMode::Pressing, FrictionMode::Stick) => TipState::Stuck,
            (NormalMode::Pressing, FrictionMode::SlipForward) => TipState::SlidingForward,
            (NormalMode::Pressing, FrictionMode::SlipBackward) => TipState::SlidingBackward,
            (NormalMode::Pressing, FrictionMode::Rounded) => TipState::Stuck,
            (NormalMode::Pressing, FrictionMode::Corner) => TipState::AtLimit,
            _ => TipState::Free,
        }
    }
}

/// A bristle tip's change of state, at an event the integrator located.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TipEvent {
    /// Time, s.
    pub t_s: f64,
    /// Bristle index.
    pub bristle: usize,
    /// The state before.
    pub from: TipState,
    /// The state after.
    pub to: TipState,
}

impl<'a> RobotOde<'a> {
    /// Wrap a model.
    pub fn new(model: &'a Model) -> Self {
        let mut ws = Workspace::default();
        ws.first_bristle_point = 8 * model.segments.len();
        ws.first_pair_slot = model.n_contact_points();
        RobotOde {
            model,
            ws,
            acc: vec![0.0; model.n_free()],
            singular: false,
            structured_jacobian: true,
            block_iteration: true,
            sj: StructuredJacobian::default(),
            it: BlockIteration::for_model(model),
            last_t: f64::NAN,
            last_y: Vec::new(),
            contact_events: false,
            kink_band: KinkBand::default(),
            modes: Vec::new(),
            last_switch: Vec::new(),
            points: Vec::new(),
            kin: KinematicsBuffers::default(),
            tip_events: Vec::new(),
            initial_tip_states: Vec::new(),
            friction_unknowns: false,
            held_before: Vec::new(),
            tip_points: model
                .bristles
                .iter()
                .scan(8 * model.segments.len(), |at, b| {
                    *at += b.chain.n_links;
                    Some(*at - 1)
                })
                .collect(),
        }
    }

    /// Put a pressing point whose friction switch reverses within
    /// [`CORNER_CHATTER_S`] of the last one on eq. 2 across the corner
    /// ([`FrictionMode::Corner`])
    /// until its slip speed is clear of the corner, and keep points already there.
    fn catch_corner_riders(&mut self, t: f64, new: &mut [ContactMode]) {
        for (i, m) in new.iter_mut().enumerate() {
            let old = self.modes[i];
            let pressing = old.normal == NormalMode::Pressing && m.normal == NormalMode::Pressing;
            if !pressing {
                self.last_switch[i] = None;
                continue;
            }
            if old.friction == FrictionMode::Corner {
                let s = self.points[i].v_m_s
                    / self.points[i]
                        .law
                        .map_or(1.0, |l| l.characteristic_velocity_m_s);
                if (s.abs() - 1.0).abs() < foxtail_model::contact::CORNER_ZONE {
                    m.friction = FrictionMode::Corner;
                } else {
                    self.last_switch[i] = None;
                }
                continue;
            }
            if old.friction == m.friction {
                continue;
            }
            let reverses = matches!(self.last_switch[i], Some((t0, from, to))
                if from == m.friction && to == old.friction && t - t0 < CORNER_CHATTER_S);
            self.last_switch[i] = Some((t, old.friction, m.friction));
            if reverses {
                m.friction = FrictionMode::Corner;
            }
        }
    }

    /// A held sticking point (its friction an algebraic state) stays on eq. 2's stick
    /// piece while its friction unknown F is inside the cone: its friction mode is
    /// chosen by sat = -F / (mu_k N), which its equation makes equal to v / gamma,
    /// rather than by the slip speed itself (which the Newton iteration resolves only
    /// to its rate tolerance, coarser than the kink band).
    fn classify_held_by_their_force(&self, y: &[f64], new: &mut [ContactMode]) {
        if !self.holds_friction() {
            return;
        }
        for (i, m) in new.iter_mut().enumerate() {
            let (p, old) = (&self.points[i], self.modes[i]);
            if !self.ws.holds(i, Some(old)) || m.normal != NormalMode::Pressing {
                continue;
            }
            if let (Some(law), Some(v)) = (p.law, self.held_slip_speed(i, *m, y)) {
                m.friction = law.classify(p.d_m, p.d_rate_m_s, v).friction;
            }
        }
    }

    /// The slip speed a held point's friction unknown stands for on the stick piece
    /// of `mode`, v = -gamma F / (mu_k N), m/s (its equation makes the two equal);
    /// None where the point has no law or its piece's normal force is not positive.
    fn held_slip_speed(&self, i: usize, mode: ContactMode, y: &[f64]) -> Option<f64> {
        let p = &self.points[i];
        let law = p.law?;
        let normal = law.forces_in_mode(mode, p.d_m, p.d_rate_m_s, p.v_m_s).0;
        let nf = self.model.n_free();
        (normal > 0.0)
            .then(|| -law.characteristic_velocity_m_s * y[2 * nf + i] / (law.mu_k * normal))
    }

    /// Accelerations at (t, y) into `acc`, the factorised mass matrix left in `ws`;
    /// false (and `singular` set) if the mass matrix is singular.
    fn accelerate(&mut self, t: f64, y: &[f64]) -> bool {
        self.ws.hold_sticking = self.holds_friction();
        if self.holds_friction() {
            let nf = self.model.n_free();
            self.ws.friction_unknowns_n.clear();
            self.ws.friction_unknowns_n.extend_from_slice(&y[2 * nf..]);
        }
        if !self.model.accelerations(t, y, &mut self.acc, &mut self.ws) {
            self.singular = true;
            self.last_t = f64::NAN;
            return false;
        }
        self.last_t = t;
        self.last_y.clear();
        self.last_y.extend_from_slice(y);
        true
    }

    /// Whether the sticking points' friction forces are algebraic states.
    fn holds_friction(&self) -> bool {
        self.friction_unknowns && self.contact_events
    }

    /// Tip forces after evaluating the right-hand side at (t, y).
    pub fn tips_at(&mut self, t: f64, y: &[f64]) -> Vec<TipForces> {
        let mut dy = vec![0.0; y.len()];
        self.rhs(t, y, &mut dy);
        self.ws.tips.clone()
    }
}

impl OdeSystem for RobotOde<'_> {
    fn dim(&self) -> usize {
        2 * self.model.n_free() + self.n_algebraic()
    }

    fn n_algebraic(&self) -> usize {
        if self.holds_friction() {
            self.model.n_contact_points()
        } else {
            0
        }
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let nf = self.model.n_free();
        if !self.accelerate(t, y) {
            dy.fill(f64::NAN);
            return;
        }
        dy[..nf].copy_from_slice(&y[nf..2 * nf]);
        dy[nf..2 * nf].copy_from_slice(&self.acc);
        if self.holds_friction() {
            dy[2 * nf..].copy_from_slice(&self.ws.friction_residuals);
        }
    }

    fn jacobian(&mut self, t: f64, y: &[f64], jac: &mut [f64]) -> bool {
        if !self.structured_jacobian {
            return false;
        }
        // right after f(t, y) (the integrator's order) its factorised mass matrix and
        // accelerations are reused; otherwise evaluate them here
        let fresh = t == self.last_t && y == self.last_y.as_slice();
        if !fresh && !self.accelerate(t, y) {
            // singular mass matrix: the integrator reports the non-finite Jacobian
            let nf = self.model.n_free();
            jac[nf * 2 * nf..].fill(f64::NAN);
            return true;
        }
        if self.block_iteration {
            self.sj
                .evaluate_blocks(self.model, t, y, &self.acc, &mut self.it);
            if !self.it.is_finite() {
                jac[jac.len() - 1] = f64::NAN;
            }
        } else {
            self.sj
                .evaluate(self.model, t, y, &mut self.ws, &self.acc, jac);
        }
        true
    }

    fn second_order_half(&self) -> Option<usize> {
        Some(self.model.n_free())
    }

    fn state_groups(&self) -> Vec<(String, std::ops::Range<usize>)> {
        // the free coordinates are the body's (segments, joints) first, then each
        // bristle's links in order (Model::index)
        let m = self.model;
        let body = m.free_body.len();
        let mut groups = vec![("body".to_string(), 0..body)];
        groups.extend(m.bristles.iter().filter_map(|b| {
            let f0 = m.free_of[b.offset]?;
            Some((b.name.clone(), f0..f0 + b.chain.n_links))
        }));
        groups.retain(|(_, r)| !r.is_empty());
        groups
    }

    fn solves_iteration_matrices(&self) -> bool {
        self.structured_jacobian && self.block_iteration
    }

    fn decompose(&mut self, fac1: f64, lambda: c64) -> bool {
        self.it.decompose(fac1, lambda)
    }

    fn solve_real(&mut self, x: &mut [f64]) {
        self.it.solve_real(x);
    }

    fn solve_complex(&mut self, re: &mut [f64], im: &mut [f64]) {
        self.it.solve_complex(re, im);
    }

    fn stop_requested(&self) -> bool {
        stop_requested()
    }

    fn n_switching(&self) -> usize {
        if self.contact_events {
            // the contact points, then the bristle-pair slots (touch-down, the clamp,
            // lift-off and stick-slip of every link pair located as the walls' are)
            foxtail_model::contact::SWITCHING_PER_POINT
                * (self.model.n_contact_points() + self.model.n_pair_slots())
        } else {
            0
        }
    }

    fn lock_modes(&mut self, t: f64, y: &[f64]) {
        self.model
            .contact_points(t, y, &mut self.kin, &mut self.points);
        self.model.pair_points(&self.kin, &mut self.points);
        let mut new: Vec<ContactMode> = self.points.iter().map(|p| p.classify()).collect();
        if self.modes.len() == new.len() {
            self.classify_held_by_their_force(y, &mut new);
            self.catch_corner_riders(t, &mut new);
        } else {
            self.last_switch = vec![None; new.len()];
            self.initial_tip_states = self
                .tip_points
                .iter()
                .map(|&i| TipState::of(new[i]))
                .collect();
        }
        if !self.modes.is_empty() {
            for (bristle, &i) in self.tip_points.iter().enumerate() {
                let (from, to) = (TipState::of(self.modes[i]), TipState::of(new[i]));
                if from != to {
                    self.tip_events.push(TipEvent {
                        t_s: t,
                        bristle,
                        from,
                        to,
                    });
                }
            }
        }
        self.ws.hold_sticking = self.holds_friction();
        self.held_before.clear();
        let ws = &self.ws;
        self.held_before.extend(
            ws.modes
                .iter()
                .enumerate()
                .map(|(i, m)| ws.holds(i, Some(*m))),
        );
        self.ws.set_modes(&new);
        self.ws.corner_band = self.kink_band.corner;
        self.sj.set_modes(&new, self.ws.corner_band);
        self.modes = new;
        // the cached right-hand side was on the old piece
        self.last_t = f64::NAN;
    }

    fn switching(&mut self, t: f64, y: &[f64], g: &mut [f64]) {
        self.model
            .contact_points(t, y, &mut self.kin, &mut self.points);
        let per = foxtail_model::contact::SWITCHING_PER_POINT;
        let n_points = self.points.len();
        for (i, (p, m)) in self.points.iter().zip(&self.modes).enumerate() {
            let mut p = *p;
            // a held point leaves the stick piece where its friction unknown leaves the
            // cone: sat = -F / (mu_k N) = +-1 (eq. 2's v / gamma on its piece)
            if self.ws.holds(i, Some(*m)) {
                if let Some(v) = self.held_slip_speed(i, *m, y) {
                    p.v_m_s = v;
                }
            }
            g[per * i..per * (i + 1)].copy_from_slice(&p.switching(*m, self.kink_band));
        }
        // the bristle-pair slots after them (no unknowns, never held)
        let slots = self.modes.get(n_points..).unwrap_or(&[]);
        self.model
            .pair_switching(&self.kin, slots, self.kink_band, &mut g[per * n_points..]);
    }

    fn consistent_algebraic(&mut self, _t: f64, y: &mut [f64]) {
        if !self.holds_friction() {
            return;
        }
        // a point that stays held keeps its unknown (a state of the run); one that
        // starts sticking takes eq. 2's stick force at its slip speed (continuous at
        // the switch), so its equation holds exactly; the others are parked at zero
        let nf = self.model.n_free();
        let points = self.points.iter().zip(&self.modes);
        // the pair slots after the contact points have no unknowns
        for (i, (p, m)) in points.take(self.model.n_contact_points()).enumerate() {
            let f = &mut y[2 * nf + i];
            if !self.ws.holds(i, Some(*m)) {
                *f = 0.0;
            } else if !self.held_before.get(i).copied().unwrap_or(false) {
                *f = p.law.map_or(0.0, |law| {
                    law.forces_in_mode(*m, p.d_m, p.d_rate_m_s, p.v_m_s).1
                });
            }
        }
    }
}

/// One output sample.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sample {
    /// Time, s.
    pub t_s: f64,
    /// Segment poses (x m, y m, angle rad).
    pub segments: Vec<[f64; 3]>,
    /// Tip forces and positions per bristle.
    pub tips: Vec<TipSample>,
}

/// A bristle's tip in a sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TipSample {
    /// Normal force, N.
    pub normal_force_n: f64,
    /// Friction force, N.
    pub friction_force_n: f64,
    /// Tip x, m.
    pub tip_x_m: f64,
    /// Tip y, m.
    pub tip_y_m: f64,
    /// Tip x velocity, m/s.
    pub tip_vx_m_s: f64,
}

/// The run report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunReport {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
    /// Right-hand-side evaluations (including those for Jacobians).
    pub rhs_evals: usize,
    /// Jacobian evaluations.
    pub jacobian_evals: usize,
    /// LU factorisations (each a real and a complex one).
    pub lu_factorizations: usize,
    /// Newton iterations.
    pub newton_iterations: usize,
    /// Wall-clock time, s.
    pub wall_time_s: f64,
    /// Simulated time reached, s.
    pub t_end_s: f64,
    /// Smallest step taken, s.
    pub min_step_s: f64,
    /// Why the run ended: "duration", "steady_slide", "interrupted" (see
    /// [`set_thread_stop_flag`]) or an error message.
    pub ended: String,
    /// Contact events located (a contact point changing the piece of eq. 1 or 2 it is
    /// on: touch-down, lift-off, the clamp, stick and slip), each a restart of the
    /// integrator.
    pub contact_events: usize,
    /// Switching-function evaluations spent locating them.
    pub event_evals: usize,
}

impl RunReport {
    fn from_stats(s: &IntegrationStats, wall: f64, t_end: f64, ended: String) -> Self {
        RunReport {
            steps: s.steps,
            rejected_steps: s.rejected_steps,
            rhs_evals: s.rhs_evals,
            jacobian_evals: s.jacobian_evals,
            lu_factorizations: s.lu_factorizations,
            newton_iterations: s.newton_iterations,
            wall_time_s: wall,
            t_end_s: t_end,
            min_step_s: s.min_step_taken,
            ended,
            contact_events: s.events,
            event_evals: s.event_evals,
        }
    }
}

/// Outcome of a run: samples so far, final state, report, and the error if any.
#[derive(Debug, Clone)]
pub struct Run {
    /// Samples, evenly spaced.
    pub samples: Vec<Sample>,
    /// The free state y at each sample.
    pub states: Vec<Vec<f64>>,
    /// Free state y at the end.
    pub y_end: Vec<f64>,
    /// Report.
    pub report: RunReport,
    /// The failure, if the integrator stopped early.
    pub error: Option<DynamicsError>,
    /// The bristle tips' changes of state (touch-down, lift-off, stick, slip) at the
    /// events the integrator located, in time order (empty without
    /// `simulation.contact_events`).
    pub tip_events: Vec<TipEvent>,
    /// Each bristle tip's state at the start (empty without
    /// `simulation.contact_events`).
    pub initial_tip_states: Vec<TipState>,
}

impl Run {
    /// Each bristle tip's states over the run as (from s, to s, state) intervals, from
    /// the located events (empty without `simulation.contact_events`).
    pub fn tip_state_intervals(&self) -> Vec<Vec<(f64, f64, TipState)>> {
        let t_end = self.report.t_end_s;
        let mut out: Vec<Vec<(f64, f64, TipState)>> = self
            .initial_tip_states
            .iter()
            .map(|&s| vec![(0.0, t_end, s)])
            .collect();
        for e in &self.tip_events {
            if let Some(list) = out.get_mut(e.bristle) {
                if let Some(last) = list.last_mut() {
                    last.1 = e.t_s;
                }
                list.push((e.t_s, t_end, e.to));
            }
        }
        out
    }
}

/// Integrator settings from the scenario: per-component tolerances (positions and
/// angles for the coordinates, velocities and rates for their derivatives).
pub fn radau_settings(model: &Model, sim: &SimulationConfig) -> RadauSettings {
    let nf = model.n_free();
    let mut atol = vec![0.0; 2 * nf];
    for (k, &i) in model.free_coords.iter().enumerate() {
        let angular = i == 2
            || (i >= 3
                && i < model.n_body()
                && model.joints[i - 3].kind == crate::model::JointKind::Revolute)
            || i >= model.n_body();
        atol[k] = if angular {
            sim.atol_angle_rad
        } else {
            sim.atol_position_m
        };
        atol[nf + k] = if angular {
            sim.atol_rate_rad_s
        } else {
            sim.atol_velocity_m_s
        };
    }
    RadauSettings {
        rtol: sim.rtol,
        atol,
        initial_step: 1e-7,
        max_step: sim.max_step_s.unwrap_or(sim.sample_interval_s),
        max_steps: sim.max_steps.unwrap_or(RadauSettings::default().max_steps),
        // the structured Jacobian costs about twelve right-hand sides (86 us against
        // 7 us for the 16-bristle robot), so it is kept while Newton contracts by 0.03
        // or better rather than RADAU5's 0.001 for cheap ones: measured on the nine
        // gaits, the carangiform 5.6 -> 4.7 s and the graded pipe 2.3 -> 2.0 s, no gait
        // slower, travel per cycle within the tolerances' own spread
        jacobian_reuse_theta: sim.jacobian_reuse_theta.unwrap_or(JACOBIAN_REUSE_THETA),
        ..RadauSettings::default()
    }
}

thread_local! {
    /// The calling thread's stop flag (see [`set_thread_stop_flag`]).
    static STOP: RefCell<Option<Arc<AtomicBool>>> = const { RefCell::new(None) };
}

/// Make every [`simulate`] run on the calling thread stop within one integrator step
/// once `flag` is set: the run ends `"interrupted"` with the samples computed so far and
/// no error. `None` removes the flag; the previous one is returned. An embedding
/// that must abort a run on the user's request (the Python package's Ctrl-C) sets it
/// on its own thread, or on every worker of a thread pool it runs an optimisation
/// on, instead of a parameter threaded through every caller of [`simulate`].
pub fn set_thread_stop_flag(flag: Option<Arc<AtomicBool>>) -> Option<Arc<AtomicBool>> {
    STOP.with(|s| s.replace(flag))
}

fn stop_requested() -> bool {
    STOP.with(|s| {
        s.borrow()
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    })
}

/// Simulate from the free state `y0`. `progress(t)` is called after every step.
pub fn simulate(
    model: &Model,
    y0: &[f64],
    sim: &SimulationConfig,
    progress: impl FnMut(f64),
) -> Run {
    let n_samples = (sim.duration_s / sim.sample_interval_s).floor() as usize;
    let times: Vec<f64> = (0..=n_samples)
        .map(|i| i as f64 * sim.sample_interval_s)
        .filter(|t| *t <= sim.duration_s)
        .collect();
    simulate_at(model, y0, sim, &times, progress)
}

/// [`simulate`], sampled at the given `times` (sorted, within [0, duration_s]) by the
/// integrator's dense output instead of every `sample_interval_s`. The steps taken
/// are the same as [`simulate`]'s (`sample_interval_s` still caps the step when
/// `max_step_s` is unset): only where the samples fall differs. For comparing a run
/// with a measured trace at the measured times.
pub fn simulate_at(
    model: &Model,
    y0: &[f64],
    sim: &SimulationConfig,
    times: &[f64],
    mut progress: impl FnMut(f64),
) -> Run {
    let start = Instant::now();
    let (mut ode, settings, y_start) = prepare(model, y0, sim);
    let mut recorder = Recorder::new(model, sim, times.len());
    let result = integrate(
        &mut ode,
        0.0,
        &y_start,
        sim.duration_s,
        times,
        &settings,
        |t, y| recorder.record(t, y),
        |t, _y, _stats| progress(t),
    );
    let wall = start.elapsed().as_secs_f64();
    recorder.finish(result, &mut ode, wall)
}

/// The ODE, the integrator's settings and the initial state of a run from the free
/// state `y0`: the friction unknowns (held sticking) appended after it, and the kink
/// band tied to the tolerances.
fn prepare<'a>(
    model: &'a Model,
    y0: &[f64],
    sim: &SimulationConfig,
) -> (RobotOde<'a>, RadauSettings, Vec<f64>) {
    let mut settings = radau_settings(model, sim);
    let mut ode = RobotOde::new(model);
    ode.contact_events = sim.contact_events;
    ode.friction_unknowns = sim.friction_unknowns;
    let nf = model.n_free();
    // the friction unknowns (held sticking) after the free state
    let mut y_start = y0[..(2 * nf).min(y0.len())].to_vec();
    y_start.resize(ode.dim(), 0.0);
    settings.atol.resize(ode.dim(), FRICTION_ATOL_N);
    // a held piece may run past a kink by the integrator's own relative error in
    // friction (rtol mu_k N) and by the force of a position-tolerance-deep contact
    // in normal force, before leaving it is an event
    ode.kink_band = KinkBand {
        corner: sim.rtol,
        clamp_penetration_m: sim.atol_position_m,
    };
    (ode, settings, y_start)
}

/// A run's samples as the integrator hands them out, and its stop rules (the
/// thread's stop flag, [`SteadySlideStop`]).
struct Recorder<'a> {
    model: &'a Model,
    samples: Vec<Sample>,
    states: Vec<Vec<f64>>,
    /// A second ODE for the tip forces at the samples (the integrator's own is busy).
    probe: RobotOde<'a>,
    stop: Option<SteadySlideStop>,
    sliding_since: Option<f64>,
    stopped_steady: bool,
    interrupted: bool,
}

impl<'a> Recorder<'a> {
    fn new(model: &'a Model, sim: &SimulationConfig, n_times: usize) -> Self {
        // Scenario validation bounds the count by MAX_SAMPLES; the cap keeps an
        // unvalidated config from reserving more than that up front.
        let reserve = n_times.min(MAX_SAMPLES);
        Recorder {
            model,
            samples: Vec::with_capacity(reserve),
            states: Vec::with_capacity(reserve),
            probe: RobotOde::new(model),
            stop: sim.stop_on_steady_slide.clone(),
            sliding_since: None,
            stopped_steady: false,
            interrupted: false,
        }
    }

    /// Keep the sample at `(t, y)`; stop on the thread's flag or a steady slide.
    fn record(&mut self, t: f64, y: &[f64]) -> Control {
        if stop_requested() {
            self.interrupted = true;
            return Control::Stop;
        }
        let model = self.model;
        let y = &y[..2 * model.n_free()];
        let tips = self.probe.tips_at(t, y);
        self.states.push(y.to_vec());
        self.samples.push(Sample {
            t_s: t,
            segments: model.segment_states(t, y),
            tips: tips
                .iter()
                .map(|tp| TipSample {
                    normal_force_n: tp.normal_force_n,
                    friction_force_n: tp.friction_force_n,
                    tip_x_m: tp.tip_m[0],
                    tip_y_m: tp.tip_m[1],
                    tip_vx_m_s: tp.tip_velocity_m_s[0],
                })
                .collect(),
        });
        if self.slid_long_enough(t, y, &tips) {
            self.stopped_steady = true;
            return Control::Stop;
        }
        Control::Continue
    }

    /// [`SteadySlideStop`]: the watched tip has slid with the body long enough.
    fn slid_long_enough(&mut self, t: f64, y: &[f64], tips: &[TipForces]) -> bool {
        let Some(s) = &self.stop else {
            return false;
        };
        let Some(tp) = tips.get(s.bristle) else {
            return false;
        };
        // body x speed from the prescribed or free x coordinate
        let body_vx = {
            let (mut q, mut qd, mut qdd) = (Vec::new(), Vec::new(), Vec::new());
            self.model.expand(t, y, &mut q, &mut qd, &mut qdd);
            qd[0]
        };
        let slides = body_vx.abs() > 0.0
            && (tp.tip_velocity_m_s[0] * body_vx.signum()) > s.speed_fraction * body_vx.abs();
        if !slides {
            self.sliding_since = None;
            return false;
        }
        let since = *self.sliding_since.get_or_insert(t);
        t - since >= s.duration_s
    }

    /// The run from the integrator's result: samples, end state, report and why it
    /// ended.
    fn finish(
        mut self,
        result: Result<Solution, Failure>,
        ode: &mut RobotOde<'_>,
        wall: f64,
    ) -> Run {
        // a stop between samples ends the run through the integrator's own check
        if matches!(&result, Ok(sol) if sol.stopped) && !self.stopped_steady {
            self.interrupted = true;
        }
        let nf = self.model.n_free();
        let tip_events = std::mem::take(&mut ode.tip_events);
        let initial_tip_states = std::mem::take(&mut ode.initial_tip_states);
        let (y_end, report, error) = match result {
            Ok(sol) => {
                let ended = if self.interrupted {
                    "interrupted"
                } else if self.stopped_steady {
                    "steady_slide"
                } else {
                    "duration"
                };
                let report = RunReport::from_stats(&sol.stats, wall, sol.t, ended.into());
                (sol.y[..2 * nf].to_vec(), report, None)
            }
            Err(f) => {
                let err = DynamicsError::Integration {
                    t_s: f.t,
                    source: f.error.clone(),
                };
                let report = RunReport::from_stats(&f.stats, wall, f.t, err.to_string());
                (f.y[..2 * nf].to_vec(), report, Some(err))
            }
        };
        Run {
            samples: self.samples,
            states: self.states,
            y_end,
            report,
            error,
            tip_events,
            initial_tip_states,
        }
    }
}

/// Absolute tolerance of the friction unknowns (held sticking), N: the scale of their
/// Newton increments (they are not in the error estimate). Tips carry 1e-4 to 1e-1 N.
/// Measured on the nine gaits (2026-12-18): the uniform pipe takes 1136 steps and
/// 0.30 s at 1e-9 N, 940 and 0.21 s at 1e-8 N, 852 and 0.14 s at 1e-7 N and no fewer
/// at 1e-6 N; every moving robot's travel per cycle moves by under 2e-6 relative.
const FRICTION_ATOL_N: f64 = 1e-7;

/// The reference (root) segment's x at time `t_s`, m, linearly interpolated between
/// samples; None outside the sampled interval.
pub fn root_x_at(samples: &[Sample], t_s: f64) -> Option<f64> {
    let last = samples.last()?;
    if t_s < samples[0].t_s - 1e-12 || t_s > last.t_s + 1e-9 {
        return None;
    }
    let k = samples.partition_point(|s| s.t_s < t_s);
    if k == 0 {
        return Some(samples[0].segments[0][0]);
    }
    if k >= samples.len() {
        return Some(last.segments[0][0]);
    }
    let (a, b) = (&samples[k - 1], &samples[k]);
    let w = ((t_s - a.t_s) / (b.t_s - a.t_s)).clamp(0.0, 1.0);
    Some(a.segments[0][0] + w * (b.segments[0][0] - a.segments[0][0]))
}

/// The reference segment's forward travel in each whole gait cycle [kT, (k+1)T]
/// covered by the samples, m.
pub fn travel_per_cycle_m(samples: &[Sample], period_s: f64) -> Vec<f64> {
    let mut out = Vec::new();
    if !(period_s > 0.0) || samples.is_empty() {
        return out;
    }
    let t0 = samples[0].t_s;
    let mut k = 0usize;
    while let (Some(a), Some(b)) = (
        root_x_at(samples, t0 + k as f64 * period_s),
        root_x_at(samples, t0 + (k + 1) as f64 * period_s),
    ) {
        out.push(b - a);
        k += 1;
    }
    out
}

/// Mean forward speed of the reference segment over the run, m/s.
pub fn mean_speed_m_s(samples: &[Sample]) -> Option<f64> {
    let (a, b) = (samples.first()?, samples.last()?);
    let dt = b.t_s - a.t_s;
    (dt > 0.0).then(|| (b.segments[0][0] - a.segments[0][0]) / dt)
}

/// Each bristle's deepest penetration into its wall over a run, m: the largest
/// depth of any of its points (every joint and the tip; the root is on its
/// segment) below the lower wall or above the upper one, over the samples whose
/// states were kept. Negative when the bristle never touched (its closest approach).
pub fn deepest_penetration_m(model: &Model, samples: &[Sample], states: &[Vec<f64>]) -> Vec<f64> {
    let mut out = vec![f64::NEG_INFINITY; model.bristles.len()];
    for (s, y) in samples.iter().zip(states) {
        let (lower, upper) = model.walls(s.t_s);
        for (b, pts) in model.bristle_shapes(s.t_s, y).iter().enumerate() {
            let br = &model.bristles[b];
            let Some(wall) = br.wall(lower, upper) else {
                continue;
            };
            for p in pts.iter().skip(1) {
                out[b] = out[b].max(penetration(br.side, wall, *p, [0.0, 0.0]).0);
            }
        }
    }
    out
}

#[cfg(test)]
mod cycle_tests {
    use super::*;

    fn samples(xs: &[(f64, f64)]) -> Vec<Sample> {
        xs.iter()
            .map(|&(t, x)| Sample {
                t_s: t,
                segments: vec![[x, 0.0, 0.0]],
                tips: vec![],
            })
            .collect()
    }

    #[test]
    fn travel_per_cycle_interpolates_and_counts_whole_cycles() {
        // x = 2 t on [0, 5]: cycles of 2 s travel 4 each, and the half cycle is dropped.
        let s = samples(&[(0.0, 0.0), (1.5, 3.0), (2.5, 5.0), (5.0, 10.0)]);
        let c = travel_per_cycle_m(&s, 2.0);
        assert_eq!(c.len(), 2);
        assert!((c[0] - 4.0).abs() < 1e-12 && (c[1] - 4.0).abs() < 1e-12);
        assert!((mean_speed_m_s(&s).unwrap() - 2.0).abs() < 1e-12);
        assert!(root_x_at(&s, 5.5).is_none());
    }
}
