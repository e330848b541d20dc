//! The quasi-static path from the neutral state to steady sliding (MODEL.md, paper
//! section 3.1 and figure 12): the body moves at a fixed height, the tip first
//! sticks (its x held, F_x the reaction) until |F_x| reaches mu_k N, then slides
//! with F_x = -+mu_k N.
//!
//! The stick phase is followed by natural-parameter continuation in the body travel
//! s, with adaptive steps and a quadratic predictor: the tangent dz/ds (one solve
//! with the Jacobian already factored at the point) and the previous point. A stuck bristle is a conservative
//! system (the tip constraint does no work), so its equilibria are stable while the
//! bordered Jacobian keeps the sign it had at the neutral state; where the branch
//! ends (a fold: Newton fails or the sign flips as the step shrinks to the minimum)
//! the bristle snaps. The snap target is found by minimising the stuck-tip energy
//! just past the fold ([`crate::minimize`]), and continuation resumes from there.
//! The snap is assumed to happen with the tip still stuck (the paper's figure 13
//! shows only a slight tip movement during the S-to-C transition).
//!
//! With joint wall contact ([`crate::system`]) the touching joints are frictionless
//! while the tip sticks and slide with the body (F_j = -+mu_k N_j) once it slips, so
//! their friction switches on at the slip onset. The path follows the tip's
//! stick-slip only. Where the joints carry much of the load this is a limit: for the
//! Table 1 bristle the paths slide at 5.8 mm (joints about 60 % of the backward
//! load), the backward path ends `failed` at 5.5 and 5.0 mm (the sliding state does
//! not join the stuck branch), and at 4 mm and below the tip lifts off and rests
//! on its joints, which the paths report as `no_contact`. Over the paper's heights
//! no joint touches and none of this arises.

use foxtail_model::BristleSetup;
use serde::Serialize;

use crate::equilibrium::{build_equilibrium, Branch, Equilibrium, Ground, LoadCase};
use crate::minimize::{minimize, Energy, EnergyKind};
use crate::newton::{newton_solve, NewtonReport, NewtonWorkspace};
use crate::system::{EquilibriumSystem, TangentialMode};
use crate::StaticsSettings;

/// Direction the body slides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// +x.
    Forward,
    /// -x.
    Backward,
}

impl Direction {
    /// +1 forward, -1 backward.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Forward => 1.0,
            Direction::Backward => -1.0,
        }
    }

    /// The sliding load case reached in this direction.
    pub fn case(self) -> LoadCase {
        match self {
            Direction::Forward => LoadCase::Forward,
            Direction::Backward => LoadCase::Backward,
        }
    }
}

/// How a path ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PathStatus {
    /// The tip reached |F_x| = mu_k N and slides.
    Slid,
    /// The tip never touched the ground.
    NoContact,
    /// The tip left the ground while stuck.
    LiftOff,
    /// The body travelled the maximum distance without the tip slipping.
    NoSlip,
    /// While stuck, the reaction reached mu_k N against the direction of travel: the
    /// tip would slip the other way, which this quasi-static path does not follow.
    ReverseSlip,
    /// Continuation failed.
    Failed,
}

/// A snap-through event on the stick branch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Snap {
    /// Body travel at the snap, m.
    pub travel_m: f64,
    /// Branch before.
    pub from_branch: Branch,
    /// Branch after.
    pub to_branch: Branch,
    /// Potential energy released, J.
    pub energy_released_j: f64,
}

/// One accepted point of the stick phase.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PathPoint {
    /// Body travel, m.
    pub travel_m: f64,
    /// Normal force, N.
    pub normal_force_n: f64,
    /// Tangential tip force, N.
    pub friction_force_n: f64,
    /// Branch label.
    pub branch: Branch,
}

/// The quasi-static path from neutral to sliding in one direction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SlidePath {
    /// Direction of body motion.
    pub direction: Direction,
    /// How it ended.
    pub status: PathStatus,
    /// The sliding equilibrium reached (status `slid`), else the last state.
    pub equilibrium: Option<Equilibrium>,
    /// Body travel until the tip slipped, m.
    pub travel_to_slip_m: f64,
    /// Snap-throughs on the way.
    pub snaps: Vec<Snap>,
    /// Continuation steps accepted.
    pub steps: usize,
    /// Newton iterations in total.
    pub newton_iterations: usize,
    /// The stick-phase trace.
    pub trace: Vec<PathPoint>,
}

impl SlidePath {
    /// Normal force of the sliding state, N: its total over the tip and the joints
    /// ([`Equilibrium::total_normal_force_n`], the tip's alone where no joint
    /// touches); 0 without contact.
    pub fn normal_force_n(&self) -> f64 {
        match (&self.status, &self.equilibrium) {
            (PathStatus::Slid, Some(e)) => e.total_normal_force_n(),
            _ => 0.0,
        }
    }

    /// Branch of the final state.
    pub fn branch(&self) -> Branch {
        self.equilibrium
            .as_ref()
            .map(|e| e.branch)
            .unwrap_or(Branch::NoContact)
    }
}

fn normal_of(rep: &NewtonReport) -> f64 {
    rep.tip.normal_force_n
}

/// Follow the path from the neutral shape `neutral_theta` at `body_height_m`.
pub fn slide_from_neutral(
    setup: &BristleSetup,
    ground: Ground,
    body_height_m: f64,
    direction: Direction,
    neutral_theta: &[f64],
    settings: &StaticsSettings,
    ws: &mut NewtonWorkspace,
) -> SlidePath {
    let n = setup.linkage.n_links;
    let mu = setup.contact.mu_k;
    let sgn = direction.sign();
    let length = setup.geometry.length_m;
    let normal_mode = ground.normal_mode(body_height_m);
    let dx0 = setup.linkage.tip_offset_m(neutral_theta).0;
    let pinned = |s: f64| {
        EquilibriumSystem::new(
            setup,
            normal_mode,
            TangentialMode::Pinned {
                tip_dx_m: dx0 - sgn * s,
            },
        )
        .with_joint_wall_contact(settings.joint_wall_contact)
    };
    let slide_sys = EquilibriumSystem::new(
        setup,
        normal_mode,
        TangentialMode::Ratio(direction.case().friction_ratio(mu)),
    )
    .with_joint_wall_contact(settings.joint_wall_contact);
    let newton = settings.newton;
    let mut step_newton = settings.newton;
    // The stick-phase points only guide the continuation (the slip state is solved
    // to the full tolerance), and from the quadratic predictor below a step that
    // is not converging within a few iterations is too long: halving it is cheaper.
    step_newton.max_iterations = settings.path_step_max_iterations;
    step_newton.tolerance = step_newton.tolerance.max(settings.path_step_tolerance);
    let mut out = SlidePath {
        direction,
        status: PathStatus::Failed,
        equilibrium: None,
        travel_to_slip_m: 0.0,
        snaps: Vec::new(),
        steps: 0,
        newton_iterations: 0,
        trace: Vec::new(),
    };

    // Starting stick state.
    let sys0 = pinned(0.0);
    let dim = sys0.dim();
    let mut z = vec![0.0; dim];
    z[..n].copy_from_slice(neutral_theta);
    if dim > n + 1 {
        z[n + 1] = 1e-3;
    }
    let rep0 = newton_solve(&sys0, &mut z, ws, &newton);
    out.newton_iterations += rep0.iterations;
    if !rep0.converged {
        return out;
    }
    if normal_of(&rep0) <= 0.0 {
        out.status = PathStatus::NoContact;
        out.equilibrium = Some(build_equilibrium(
            &sys0,
            ground,
            direction.case(),
            &z,
            &rep0,
        ));
        return out;
    }
    let stable_sign = rep0.det_sign;
    // dz/ds on the stick branch: J dz/ds = -dR/ds, where only the tip constraint
    // row R_x = x_E - (x_E0 - sgn s) depends on s.
    let fx_row = sys0.fx_index().expect("the stick system pins the tip");
    let branch_tangent = |ws: &mut NewtonWorkspace, t: &mut Vec<f64>| {
        t.clear();
        t.resize(dim, 0.0);
        t[fx_row] = -sgn;
        ws.solve_at_last_point(t);
        if t.iter().any(|v| !v.is_finite()) {
            t.fill(0.0);
        }
    };
    let mut tangent = Vec::with_capacity(dim);
    let mut tangent_try = Vec::with_capacity(dim);
    branch_tangent(ws, &mut tangent);
    let excess = |rep: &NewtonReport| -sgn * rep.tip.friction_force_n - mu * rep.tip.normal_force_n;

    // Solve the sliding equilibrium from a guess; accept it as the slip onset when the
    // travel it implies (the tip is fixed while stuck, so s = sgn (dx0 - dx_E)) lies
    // in [s_lo, s_hi].
    let finish_slide = |z_guess: &[f64],
                        s_lo: f64,
                        s_hi: f64,
                        out: &mut SlidePath,
                        ws: &mut NewtonWorkspace|
     -> bool {
        let mut zs = vec![0.0; slide_sys.dim()];
        zs[..n].copy_from_slice(&z_guess[..n]);
        if slide_sys.dim() > n {
            zs[n] = *z_guess.last().unwrap();
        }
        let rep = newton_solve(&slide_sys, &mut zs, ws, &newton);
        out.newton_iterations += rep.iterations;
        let travel = sgn * (dx0 - rep.tip.tip_dx_m);
        let slack = 1e-3 * length;
        if rep.converged
            && rep.tip.normal_force_n > 0.0
            && travel >= s_lo - slack
            && travel <= s_hi + slack
        {
            out.status = PathStatus::Slid;
            out.travel_to_slip_m = travel.max(0.0);
            out.trace.push(PathPoint {
                travel_m: out.travel_to_slip_m,
                normal_force_n: rep.tip.normal_force_n,
                friction_force_n: rep.tip.friction_force_n,
                branch: Branch::classify(&zs[..n], rep.tip.tip_dx_m, rep.tip.normal_force_n),
            });
            out.equilibrium = Some(build_equilibrium(
                &slide_sys,
                ground,
                direction.case(),
                &zs,
                &rep,
            ));
            true
        } else {
            false
        }
    };

    if excess(&rep0) >= 0.0 {
        // mu_k = 0: slides at once.
        if finish_slide(&z, 0.0, 0.0, &mut out, ws) {
            return out;
        }
    }

    let ds_min = settings.path_min_step_lengths * length;
    let ds_max = settings.path_max_step_lengths * length;
    let s_max = settings.path_max_travel_lengths * length;
    let mut ds = settings.path_initial_step_lengths * length;
    let mut s = 0.0;
    let mut z_prev: Option<(Vec<f64>, f64)> = None;
    let mut rep_cur = rep0;
    let mut trial = vec![0.0; dim];
    let push_trace = |out: &mut SlidePath, s: f64, rep: &NewtonReport, z: &[f64]| {
        out.trace.push(PathPoint {
            travel_m: s,
            normal_force_n: rep.tip.normal_force_n,
            friction_force_n: rep.tip.friction_force_n,
            branch: Branch::classify(&z[..n], rep.tip.tip_dx_m, rep.tip.normal_force_n),
        });
    };
    push_trace(&mut out, 0.0, &rep_cur, &z);

    while s < s_max && out.steps < settings.path_max_steps {
        let s_try = s + ds;
        // Predictor: the quadratic through the previous point with the tangent at
        // this one (the tangent alone after a snap or at the start).
        trial.copy_from_slice(&z);
        for i in 0..dim {
            let curvature = z_prev.as_ref().map_or(0.0, |(zp, sp)| {
                let h = sp - s;
                (zp[i] - z[i] - tangent[i] * h) / (h * h)
            });
            trial[i] += tangent[i] * ds + curvature * ds * ds;
        }
        let sys = pinned(s_try);
        let rep = newton_solve(&sys, &mut trial, ws, &step_newton);
        out.newton_iterations += rep.iterations;
        if rep.converged {
            branch_tangent(ws, &mut tangent_try);
        }
        let jump = trial[..n]
            .iter()
            .zip(&z[..n])
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let good = rep.converged && rep.det_sign == stable_sign && jump < 0.35;
        if !good {
            if ds > ds_min {
                ds = (ds * 0.5).max(ds_min * 0.999);
                continue;
            }
            // The branch ends here. If the sliding state lies within this last step
            // (a stiff ground can leave almost no travel between neutral and slip),
            // the tip slips; otherwise the bristle snaps.
            if finish_slide(&z, s, s + 2.0 * ds, &mut out, ws) {
                return out;
            }
            let s_snap = s + settings.path_snap_overshoot_lengths * length;
            let from = Branch::classify(&z[..n], rep_cur.tip.tip_dx_m, rep_cur.tip.normal_force_n);
            let e_before = pinned(s_snap).energy_j(&z[..n], &rep_cur.tip);
            let energy = Energy {
                setup,
                kind: EnergyKind::Stick {
                    body_height_m,
                    tip_dx_m: dx0 - sgn * s_snap,
                    stick_n_per_m: settings.stick_stiffness_n_per_m,
                    rigid: ground == Ground::Rigid,
                    joint_wall_contact: settings.joint_wall_contact,
                },
            };
            let mut theta = z[..n].to_vec();
            let mrep = minimize(&energy, &mut theta, 1e-9, 400);
            let sys = pinned(s_snap);
            let mut zs = vec![0.0; dim];
            zs[..n].copy_from_slice(&theta);
            zs[n] = z[n];
            if dim > n + 1 {
                zs[n + 1] = z[n + 1];
            }
            let rep = newton_solve(&sys, &mut zs, ws, &settings.newton);
            if rep.converged {
                branch_tangent(ws, &mut tangent_try);
            }
            out.newton_iterations += rep.iterations + mrep.iterations;
            if !rep.converged || rep.det_sign != stable_sign || out.snaps.len() >= 8 {
                return out; // Failed
            }
            let to = Branch::classify(&zs[..n], rep.tip.tip_dx_m, rep.tip.normal_force_n);
            out.snaps.push(Snap {
                travel_m: s_snap,
                from_branch: from,
                to_branch: to,
                energy_released_j: e_before - sys.energy_j(&zs[..n], &rep.tip),
            });
            if rep.tip.normal_force_n <= 0.0 {
                out.status = PathStatus::LiftOff;
                out.equilibrium =
                    Some(build_equilibrium(&sys, ground, direction.case(), &zs, &rep));
                return out;
            }
            if excess(&rep) >= 0.0 {
                finish_slide(&zs, s, s_snap, &mut out, ws);
                return out;
            }
            z = zs;
            z_prev = None;
            std::mem::swap(&mut tangent, &mut tangent_try);
            s = s_snap;
            rep_cur = rep;
            ds = settings.path_initial_step_lengths * length;
            out.steps += 1;
            push_trace(&mut out, s, &rep_cur, &z);
            continue;
        }
        if sgn * rep.tip.friction_force_n > mu * rep.tip.normal_force_n
            && rep.tip.normal_force_n > 0.0
        {
            if ds > ds_min {
                ds = (ds * 0.25).max(ds_min * 0.999);
                continue;
            }
            out.status = PathStatus::ReverseSlip;
            out.equilibrium = Some(build_equilibrium(
                &sys,
                ground,
                direction.case(),
                &trial,
                &rep,
            ));
            return out;
        }
        let lifted = rep.tip.normal_force_n <= 0.0;
        let e1 = excess(&rep);
        if lifted || e1 >= 0.0 {
            // An event in this step: slip (F_x reached mu_k N) or lift-off. Slip
            // always comes first when N falls to zero with F_x != 0, so look for the
            // sliding state before concluding the tip lifted.
            let e0 = excess(&rep_cur);
            let t = if lifted {
                0.0
            } else {
                (-e0 / (e1 - e0)).clamp(0.0, 1.0)
            };
            let guess: Vec<f64> = z.iter().zip(&trial).map(|(a, b)| a + t * (b - a)).collect();
            if finish_slide(&guess, s, s_try, &mut out, ws)
                || finish_slide(&z, s, s_try, &mut out, ws)
            {
                return out;
            }
            if ds > ds_min {
                ds = (ds * 0.25).max(ds_min * 0.999);
                continue;
            }
            out.status = if lifted {
                PathStatus::LiftOff
            } else {
                PathStatus::Failed
            };
            out.equilibrium = Some(build_equilibrium(
                &sys,
                ground,
                direction.case(),
                &trial,
                &rep,
            ));
            return out;
        }
        z_prev = Some((z.clone(), s));
        z.copy_from_slice(&trial);
        std::mem::swap(&mut tangent, &mut tangent_try);
        s = s_try;
        rep_cur = rep;
        out.steps += 1;
        push_trace(&mut out, s, &rep_cur, &z);
        ds = (ds * 1.6).min(ds_max);
    }
    out.status = PathStatus::NoSlip;
    let sys = pinned(s);
    out.equilibrium = Some(build_equilibrium(
        &sys,
        ground,
        direction.case(),
        &z,
        &rep_cur,
    ));
    out
}
