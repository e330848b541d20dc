//! Loading a scenario file with `--set` overrides.

use std::path::Path;

use foxtail_dynamics::scenario::Scenario;
use foxtail_model::overrides;
use serde_json::Value;

use crate::ScenarioError;

/// A parsed scenario and its resolved JSON form (defaults filled in, overrides
/// applied): what `summary.json` records as the config that ran.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    /// The scenario.
    pub scenario: Scenario,
    /// The scenario as run, as JSON.
    pub json: Value,
}

/// Read and parse the scenario at `path`, then apply `sets` (`key=value`).
pub fn load_file(path: &Path, sets: &[String]) -> Result<LoadedScenario, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Read {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    load_text(&text, &path.display().to_string(), sets)
}

/// Parse scenario `text` (from `origin`, for messages), then apply `sets`.
pub fn load_text(
    text: &str,
    origin: &str,
    sets: &[String],
) -> Result<LoadedScenario, ScenarioError> {
    let to_json = |sc: &Scenario| {
        serde_json::to_value(sc).map_err(|e| ScenarioError::Parse {
            origin: origin.to_string(),
            message: format!("serialising: {e}"),
        })
    };
    // Parsed once as written (unknown fields are caught here, defaults filled in), then
    // overridden in its resolved form: `--set` reaches every field a scenario has,
    // including the optional ones the file leaves out (`simulation.max_step_s`), and
    // the returned JSON is the scenario as run.
    let as_written = serde_json::from_str::<Scenario>(text);
    if let (Ok(sc), true) = (&as_written, sets.is_empty()) {
        return Ok(LoadedScenario {
            json: to_json(sc)?,
            scenario: sc.clone(),
        });
    }
    let mut v = match &as_written {
        Ok(sc) => to_json(sc)?,
        // a file that only parses with its overrides (a value of the wrong type that a
        // `--set` replaces) is overridden as written
        Err(_) => serde_json::from_str(text).map_err(|e| ScenarioError::Parse {
            origin: origin.to_string(),
            message: format!("invalid JSON: {e}"),
        })?,
    };
    overrides::apply_all(&mut v, sets, &[]).map_err(|source| ScenarioError::Override {
        origin: origin.to_string(),
        source,
    })?;
    let scenario: Scenario = serde_json::from_value(v.clone()).map_err(|e| {
        // the file's own error carries its line and column
        let message = match &as_written {
            Err(e0) => e0.to_string(),
            Ok(_) => format!("{e} (after --set {})", sets.join(", --set ")),
        };
        ScenarioError::Parse {
            origin: origin.to_string(),
            message,
        }
    })?;
    Ok(LoadedScenario { scenario, json: v })
}
