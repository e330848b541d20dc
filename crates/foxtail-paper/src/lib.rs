//! The paper's studies as code (Lee et al., Biomimetics 2024): for every figure the
//! paper reports, the computation that regenerates it from a config in
//! `configs/paper/`, the quantity that bears on the paper's claim, and a verdict
//! computed from it (reproduced, or differs and by how much). Nothing here draws or
//! writes files: a study returns its numbers, its figures as data
//! ([`figure::FigureSpec`]) and its runs, and the CLI renders them.
//!
//! - [`config`]: the study configs, validated at load.
//! - [`check`]: checks and verdicts: the rules that turn a number into a verdict.
//! - [`figure`]: figures as data: line panels, bristle shapes, robot strips.
//! - [`statics_studies`]: figures 6, 8 to 11 and the landmarks table (statics crate).
//! - [`dynamics_studies`]: figures 12 to 19 and the section 4 robots (dynamics crate).

pub mod check;
pub mod config;
pub mod dynamics_studies;
mod error;
pub mod figure;
pub mod statics_studies;

use std::path::Path;

pub use check::{Check, Verdict};
pub use config::{StudyConfig, StudyKind};
pub use error::PaperError;
pub use figure::{FigureSpec, LineSpec, PanelSpec, ShapesSpec, StripFrame, StripSpec, Table};

use foxtail_dynamics::scenario::{Built, Scenario};
use foxtail_dynamics::sim::Run;

/// A scenario that a study ran, kept for its figures (strips, animations).
#[derive(Debug)]
pub struct ScenarioRun {
    /// Short label used in figures and file names (e.g. `forward`).
    pub label: String,
    /// Scenario file, relative to the repository root.
    pub file: String,
    /// The scenario as run (after the study's overrides).
    pub scenario: Scenario,
    /// The model it built.
    pub built: Built,
    /// Under `hold_at_reference`: the first bristle's root height above its wall, m
    /// (from the scenario's resolution; see `foxtail_scenario::Resolved`).
    pub reference_root_height_m: Option<f64>,
    /// The run.
    pub run: Run,
}

/// What one study produced.
#[derive(Debug, Default)]
pub struct StudyOutput {
    /// The checks of the paper's claim; the verdict is computed from them.
    pub checks: Vec<Check>,
    /// Line figures.
    pub figures: Vec<FigureSpec>,
    /// Bristle-shape figures.
    pub shapes: Vec<ShapesSpec>,
    /// Strips of robot frames (the paper's phase illustrations).
    pub strips: Vec<StripSpec>,
    /// Tables written as CSV beside the figures.
    pub tables: Vec<Table>,
    /// The study's key numbers (what the README and the tests quote), by name.
    pub numbers: serde_json::Map<String, serde_json::Value>,
    /// The scenario runs behind the figures.
    pub runs: Vec<ScenarioRun>,
}

impl StudyOutput {
    /// The verdict of the study: reproduced when every check passes.
    pub fn verdict(&self) -> Verdict {
        Verdict::of(&self.checks)
    }

    /// Record a key number.
    pub fn number(&mut self, name: &str, value: impl Into<serde_json::Value>) {
        self.numbers.insert(name.to_string(), value.into());
    }
}

/// Run one study. `root` is the repository root (scenario paths in the configs are
/// relative to it); `tick` is called once per unit of work ([`StudyConfig::work_units`]).
pub fn run_study(
    cfg: &StudyConfig,
    root: &Path,
    tick: &(dyn Fn() + Sync),
) -> Result<StudyOutput, PaperError> {
    let mut out = match &cfg.study {
        StudyKind::Cantilever(s) => statics_studies::cantilever(s, tick)?,
        StudyKind::HeightSweep(s) => statics_studies::height_sweep(s, tick)?,
        StudyKind::LinkCount(s) => statics_studies::link_count(s, tick)?,
        StudyKind::ParamSweeps(s) => statics_studies::param_sweeps(s, tick)?,
        StudyKind::Landmarks(s) => statics_studies::landmarks(s, tick)?,
        StudyKind::Drag(s) => dynamics_studies::drag(s, root, tick)?,
        StudyKind::PressRelease(s) => dynamics_studies::press_release(s, root, tick)?,
        StudyKind::PressDepth(s) => dynamics_studies::press_depth(s, root, tick)?,
        StudyKind::BristleCount(s) => dynamics_studies::bristle_count(s, root, tick)?,
        StudyKind::Gait(s) => dynamics_studies::gait(s, root, tick)?,
    };
    if let Some(reason) = &cfg.reason_if_differs {
        for c in out.checks.iter_mut().filter(|c| !c.pass) {
            c.reason.get_or_insert_with(|| reason.clone());
        }
    }
    Ok(out)
}
