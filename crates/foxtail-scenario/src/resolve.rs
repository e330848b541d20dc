//! The statics-based starts of a scenario: `hold_at_reference` and `static_neutral`.

use foxtail_dynamics::scenario::{Built, LinearDof, Scenario};
use foxtail_dynamics::sim::initial_state;
use foxtail_dynamics::DynamicsError;
use foxtail_statics::force_ratio::neutral_equilibrium;
use foxtail_statics::{reference_height_m, Ground, NewtonWorkspace, StaticsSettings};

use crate::ScenarioError;

/// A scenario resolved into a model and its initial state.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The model and its initial coordinates (static starts filled in).
    pub built: Built,
    /// The initial state vector the integrator starts from (free coordinates and rates).
    pub y0: Vec<f64>,
    /// Under `hold_at_reference`: the first bristle's root height above its wall, m
    /// (the statics' body height; the body's own y is this minus the anchor's y).
    pub reference_root_height_m: Option<f64>,
}

/// Build `sc`, resolving `hold_at_reference` (from bristle 0's statics, its anchor's
/// offset included) and every `static_neutral` bristle: each starts in the neutral
/// equilibrium of one bristle whose root is as far from its wall as this one's is at
/// t = 0 (the rest shape if the straight bristle does not reach the wall).
pub fn resolve(sc: &Scenario) -> Result<Resolved, ScenarioError> {
    let st = StaticsSettings::default();
    let mut ws = NewtonWorkspace::default();
    let setup_of = |b: usize| {
        sc.bristle_setup_config(b)
            .resolve()
            .map_err(|e| ScenarioError::Invalid(DynamicsError::Model(e)))
    };
    let reference_root_height_m = match &sc.root.y {
        LinearDof::HoldAtReference { fy_n } => {
            if sc.bristles.is_empty() {
                return Err(DynamicsError::InvalidConfig {
                    field: "root.y.hold_at_reference".into(),
                    reason: "needs at least one bristle (its statics sets the height)".into(),
                }
                .into());
            }
            if !(*fy_n < 0.0) {
                return Err(DynamicsError::InvalidConfig {
                    field: "root.y.hold_at_reference.fy_n".into(),
                    reason: format!("{fy_n} must be negative (pressing down), e.g. -0.001"),
                }
                .into());
            }
            let h = reference_height_m(&setup_of(0)?, Ground::Penalty, -fy_n, &st, &mut ws)
                .map_err(|source| ScenarioError::Statics {
                    field: "root.y.hold_at_reference".into(),
                    source,
                })?;
            Some(h)
        }
        _ => None,
    };
    let hold = reference_root_height_m.map(|h| h - sc.bristles[0].anchor_mm[1] * 1e-3);
    let mut built = sc.build(hold)?;
    for r in sc.static_neutral_requests(&built)? {
        let Some(gap_m) = r.gap_m else { continue };
        let field = format!("bristles[{}].initial", r.bristle);
        let setup = r
            .setup
            .resolve()
            .map_err(|e| DynamicsError::InvalidConfig {
                field: field.clone(),
                reason: format!("static_neutral: {e}"),
            })?;
        let eq = neutral_equilibrium(&setup, Ground::Penalty, gap_m, None, &st, &mut ws).map_err(
            |source| ScenarioError::Statics {
                field: format!("{field} (static_neutral)"),
                source,
            },
        )?;
        let br = &built.model.bristles[r.bristle];
        built.q0[br.offset..br.offset + eq.angles_rad.len()].copy_from_slice(&eq.angles_rad);
    }
    let y0 = initial_state(&built.model, &built.q0);
    Ok(Resolved {
        built,
        y0,
        reference_root_height_m,
    })
}
