//! The force ratio FR = N_backward / N_forward at one body height (paper section
//! 3.1, MODEL.md), the reference height at which the neutral state carries a given
//! vertical force, and the critical height where the backward path changes branch.

use foxtail_model::BristleSetup;
use serde::Serialize;

use crate::equilibrium::{
    branch_search, extend_branch_search, solve_equilibrium, Branch, Equilibrium, Ground, LoadCase,
};
use crate::minimize::{minimize, Energy, EnergyKind};
use crate::newton::{newton_solve, NewtonWorkspace};
use crate::path::{slide_from_neutral, Direction, PathStatus, SlidePath};
use crate::system::{EquilibriumSystem, NormalMode, TangentialMode};
use crate::{StaticsError, StaticsSettings};

/// The force ratio at one height.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForceRatioReport {
    /// Body height, m.
    pub body_height_m: f64,
    /// Ground model used.
    pub ground: Ground,
    /// The neutral (no horizontal load) equilibrium the paths start from.
    pub neutral: Equilibrium,
    /// Path to forward sliding.
    pub forward: SlidePath,
    /// Path to backward sliding.
    pub backward: SlidePath,
    /// N_backward / N_forward, when both slide in contact. N is each sliding
    /// state's total normal force, tip and joints ([`SlidePath::normal_force_n`]):
    /// the vertical force the body feels, which the force ratio compares (MODEL.md).
    /// Where no joint touches it is the tip's alone, as in the paper.
    pub force_ratio: Option<f64>,
}

impl ForceRatioReport {
    /// Whether both paths reached sliding.
    pub fn converged(&self) -> bool {
        self.forward.status == PathStatus::Slid && self.backward.status == PathStatus::Slid
    }
}

/// The state a path ended in, when it is a sliding equilibrium.
fn slid(p: &SlidePath) -> Option<&Equilibrium> {
    p.equilibrium
        .as_ref()
        .filter(|_| p.status == PathStatus::Slid)
}

fn check_height(setup: &BristleSetup, body_height_m: f64) -> Result<(), StaticsError> {
    if body_height_m.is_nan() || body_height_m <= setup.ground_height_m {
        return Err(StaticsError::HeightBelowGround {
            height_mm: body_height_m * 1e3,
            ground_mm: setup.ground_height_m * 1e3,
        });
    }
    if body_height_m > setup.reach_height_m() {
        return Err(StaticsError::HeightAboveReach {
            height_mm: body_height_m * 1e3,
            reach_mm: setup.reach_height_m() * 1e3,
        });
    }
    Ok(())
}

/// The neutral equilibrium on the unbuckled branch at `body_height_m`: Newton from
/// `start` (a continuation predictor, e.g. the previous sweep point) or else from
/// the straight shape that just touches the ground; accepted only if the total
/// potential's Hessian says it is stable. Otherwise the conservative neutral energy
/// (springs, gravity, contact spring) is minimised from the touching shape and
/// Newton polishes the minimum. Starting from the rest shape instead can land, at
/// low heights, on the unstable straight-down state that the compliant ground
/// carries with a penetration of millimetres.
pub fn neutral_equilibrium(
    setup: &BristleSetup,
    ground: Ground,
    body_height_m: f64,
    start: Option<&[f64]>,
    settings: &StaticsSettings,
    ws: &mut NewtonWorkspace,
) -> Result<Equilibrium, StaticsError> {
    check_height(setup, body_height_m)?;
    let n = setup.linkage.n_links;
    let reach =
        ((body_height_m - setup.ground_height_m) / setup.geometry.length_m).clamp(-1.0, 1.0);
    let touching = vec![reach.acos().max(setup.geometry.theta_ref_rad); n];
    let mut last_err = None;
    for s in [start.filter(|s| s.len() == n), Some(&touching[..])]
        .into_iter()
        .flatten()
    {
        match solve_equilibrium(
            setup,
            ground,
            body_height_m,
            LoadCase::Neutral,
            s,
            &settings.newton,
            settings.joint_wall_contact,
            ws,
        ) {
            Ok(e) if e.stability.stable => return Ok(e),
            Ok(_) => {}
            Err(e) => last_err = Some(e),
        }
    }
    let energy = Energy {
        setup,
        kind: EnergyKind::Stick {
            body_height_m,
            tip_dx_m: 0.0,
            stick_n_per_m: 0.0,
            rigid: false,
            joint_wall_contact: settings.joint_wall_contact,
        },
    };
    let mut theta = touching.clone();
    minimize(&energy, &mut theta, 1e-9, 500);
    solve_equilibrium(
        setup,
        ground,
        body_height_m,
        LoadCase::Neutral,
        &theta,
        &settings.newton,
        settings.joint_wall_contact,
        ws,
    )
    .map_err(|e| last_err.unwrap_or(e))
}

/// The force ratio at a height: neutral state, then both quasi-static paths.
pub fn force_ratio_at_height(
    setup: &BristleSetup,
    ground: Ground,
    body_height_m: f64,
    neutral_start: Option<&[f64]>,
    settings: &StaticsSettings,
    ws: &mut NewtonWorkspace,
) -> Result<ForceRatioReport, StaticsError> {
    let neutral = neutral_equilibrium(setup, ground, body_height_m, neutral_start, settings, ws)?;
    let mut slide = |direction| {
        slide_from_neutral(
            setup,
            ground,
            body_height_m,
            direction,
            &neutral.angles_rad,
            settings,
            ws,
        )
    };
    let forward = slide(Direction::Forward);
    let backward = slide(Direction::Backward);
    Ok(ForceRatioReport::from_paths(
        body_height_m,
        ground,
        neutral,
        forward,
        backward,
    ))
}

impl ForceRatioReport {
    fn from_paths(
        body_height_m: f64,
        ground: Ground,
        neutral: Equilibrium,
        forward: SlidePath,
        backward: SlidePath,
    ) -> ForceRatioReport {
        let (nf, nb) = (forward.normal_force_n(), backward.normal_force_n());
        let force_ratio = if forward.status == PathStatus::Slid
            && backward.status == PathStatus::Slid
            && nf > 0.0
        {
            Some(nb / nf)
        } else {
            None
        };
        ForceRatioReport {
            body_height_m,
            ground,
            neutral,
            forward,
            backward,
            force_ratio,
        }
    }
}

/// Everything `foxtail equilibrium` reports at one height.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EquilibriumReport {
    /// The force ratio and the paths.
    pub force_ratio: ForceRatioReport,
    /// Every distinct equilibrium found in the three cases.
    pub branches: Vec<Equilibrium>,
}

/// Force ratio plus a branch search in all three cases.
///
/// The work splits into independent parts: [`force_ratio_at_height`] (the neutral
/// state and the two paths from it), and the branch search of each case from the
/// standard start shapes. They run as rayon tasks, each on its thread's own
/// Newton workspace. The states the paths reached (known equilibria of their
/// cases) are then added to their cases' searches. The result does not depend on
/// how the tasks were scheduled.
pub fn equilibrium_report(
    setup: &BristleSetup,
    ground: Ground,
    body_height_m: f64,
    settings: &StaticsSettings,
    ws: &mut NewtonWorkspace,
) -> Result<EquilibriumReport, StaticsError> {
    thread_local! {
        static WORKSPACE: std::cell::RefCell<NewtonWorkspace> = Default::default();
    }
    fn with_ws<R>(f: impl FnOnce(&mut NewtonWorkspace) -> R) -> R {
        WORKSPACE.with(|w| f(&mut w.borrow_mut()))
    }
    check_height(setup, body_height_m)?;
    // Branch-search starts converge within a few iterations or not at all; a tight
    // cap keeps failing starts cheap.
    let mut search = settings.newton;
    search.max_iterations = search.max_iterations.min(25);
    search.give_up_after = Some(10);
    search.max_backtracks = 10;
    let search_case = |case: LoadCase| {
        with_ws(|ws| {
            branch_search(
                setup,
                ground,
                body_height_m,
                case,
                &[],
                &search,
                settings.distinct_tolerance_rad,
                settings.joint_wall_contact,
                ws,
            )
        })
    };
    // The neutral state and the two paths run as one task, beside the three searches:
    // they are shorter together than a search pair, so splitting them gains nothing.
    let (paths, (mut found_forward, (mut found_backward, mut found_neutral))) = rayon::join(
        || with_ws(|ws| force_ratio_at_height(setup, ground, body_height_m, None, settings, ws)),
        || {
            rayon::join(
                || search_case(LoadCase::Forward),
                || {
                    rayon::join(
                        || search_case(LoadCase::Backward),
                        || search_case(LoadCase::Neutral),
                    )
                },
            )
        },
    );
    let force_ratio = paths?;
    let mut add_own = |case: LoadCase, own: Option<&Equilibrium>, found: &mut Vec<Equilibrium>| {
        extend_branch_search(
            setup,
            ground,
            body_height_m,
            case,
            own.map(|e| e.angles_rad.as_slice()),
            &search,
            settings.distinct_tolerance_rad,
            settings.joint_wall_contact,
            ws,
            found,
        )
    };
    add_own(
        LoadCase::Neutral,
        Some(&force_ratio.neutral),
        &mut found_neutral,
    );
    add_own(
        LoadCase::Forward,
        slid(&force_ratio.forward),
        &mut found_forward,
    );
    add_own(
        LoadCase::Backward,
        slid(&force_ratio.backward),
        &mut found_backward,
    );
    let mut branches = found_neutral;
    branches.extend(found_forward);
    branches.extend(found_backward);
    Ok(EquilibriumReport {
        force_ratio,
        branches,
    })
}

/// Body height at which the neutral unbuckled equilibrium carries normal force
/// `normal_force_n` (the paper's "F_y = -0.001 N" is 0.001 N). Solved exactly on the
/// dead-load formulation: with N given, the shape follows and the height is
/// y_B = y_G - y_E,offset - N/K_G (rigid ground: without the last term).
pub fn reference_height_m(
    setup: &BristleSetup,
    ground: Ground,
    normal_force_n: f64,
    settings: &StaticsSettings,
    ws: &mut NewtonWorkspace,
) -> Result<f64, StaticsError> {
    if normal_force_n.is_nan() || normal_force_n <= 0.0 {
        return Err(StaticsError::NonPressingForce {
            fy_n: -normal_force_n,
        });
    }
    let n = setup.linkage.n_links;
    let sys = EquilibriumSystem::new(
        setup,
        NormalMode::Dead { normal_force_n },
        TangentialMode::Ratio(0.0),
    )
    .with_joint_wall_contact(settings.joint_wall_contact);
    let mut z = vec![setup.geometry.theta_ref_rad; n];
    let rep = newton_solve(&sys, &mut z, ws, &settings.newton);
    if !rep.converged {
        return Err(StaticsError::NotConverged {
            what: "reference height",
            iterations: rep.iterations,
            residual: rep.residual,
        });
    }
    let h = sys.body_height_m(&rep.tip);
    Ok(match ground {
        Ground::Penalty => h,
        Ground::Rigid => h + setup.contact.penetration_for_force_m(normal_force_n),
    })
}

/// A located change of the backward path's landing branch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CriticalPoint {
    /// Parameter value (for heights: m) where the branch changes.
    pub value: f64,
    /// Branch just below `value`.
    pub from_branch: Branch,
    /// Branch just above `value`.
    pub to_branch: Branch,
}

/// Bisect on body height between `lo_m` and `hi_m` (whose backward paths land on
/// different branches) until the bracket is below `settings.critical_tolerance_m`.
pub fn critical_height_m(
    setup: &BristleSetup,
    ground: Ground,
    lo_m: f64,
    hi_m: f64,
    settings: &StaticsSettings,
    ws: &mut NewtonWorkspace,
) -> Result<Option<CriticalPoint>, StaticsError> {
    let land = |h: f64, ws: &mut NewtonWorkspace| -> Result<Branch, StaticsError> {
        Ok(force_ratio_at_height(setup, ground, h, None, settings, ws)?
            .backward
            .branch())
    };
    let (mut lo, mut hi) = (lo_m, hi_m);
    let b_lo = land(lo, ws)?;
    let b_hi = land(hi, ws)?;
    if b_lo == b_hi {
        return Ok(None);
    }
    while hi - lo > settings.critical_tolerance_m {
        let mid = 0.5 * (lo + hi);
        if land(mid, ws)? == b_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(Some(CriticalPoint {
        value: 0.5 * (lo + hi),
        from_branch: b_lo,
        to_branch: b_hi,
    }))
}
