//! A bristle config for the statics functions: the bundled Table 1, a JSON file or a
//! Python dict, with `--set`-style overrides and the optional `statics` section.
//!
//! This mirrors the CLI's `src/config.rs` line for line, messages included (the CLI
//! keeps its loader in the binary, so it cannot be called from here); when the loader
//! moves into a library crate, both should call it.

use std::path::Path;

use foxtail_model::config::BristleSetupConfig;
use foxtail_model::overrides;
use foxtail_model::TABLE1_JSON;
use foxtail_statics::{Ground, StaticsSettings};
use serde::Deserialize;
use serde_json::Value;

use crate::Failure;

/// Where a config comes from.
pub enum Source<'a> {
    /// The bundled Table 1.
    Table1,
    /// A JSON file.
    Path(&'a Path),
    /// JSON text (a Python dict, dumped), named for messages.
    Text { text: &'a str, name: &'a str },
}

/// Solver settings a config may carry under `"statics"`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct StaticsConfig {
    ground: Option<String>,
    newton_tolerance: Option<f64>,
    max_newton_iterations: Option<usize>,
    stick_stiffness_n_per_m: Option<f64>,
    critical_tolerance_mm: Option<f64>,
}

/// A loaded config.
pub struct Loaded {
    /// The bristle setup as written (paper units).
    pub setup: BristleSetupConfig,
    /// Solver settings.
    pub settings: StaticsSettings,
    /// Ground model.
    pub ground: Ground,
}

const SECTIONS: [&str; 5] = ["bristle", "material", "contact", "environment", "statics"];

fn bad(m: String) -> Failure {
    Failure::BadInput(m)
}

fn resolve_key(root: &Value, key: &str) -> Result<(String, String), Failure> {
    if let Some((section, leaf)) = key.split_once('.') {
        if root.get(section).and_then(|s| s.get(leaf)).is_some() || section == "statics" {
            return Ok((section.to_string(), leaf.to_string()));
        }
    } else {
        let hits: Vec<&str> = SECTIONS
            .iter()
            .copied()
            .filter(|s| root.get(*s).and_then(|v| v.get(key)).is_some())
            .collect();
        if hits.len() == 1 {
            return Ok((hits[0].to_string(), key.to_string()));
        }
    }
    let mut known: Vec<String> = Vec::new();
    for s in SECTIONS {
        if let Some(obj) = root.get(s).and_then(|v| v.as_object()) {
            known.extend(obj.keys().map(|k| format!("{s}.{k}")));
        }
    }
    Err(bad(format!(
        "unknown --set key `{key}`: use one of {}",
        known.join(", ")
    )))
}

/// Load a config and apply `sets` (`key=value`), as `foxtail --config F --set ...`.
pub fn load(source: Source, sets: &[String]) -> Result<Loaded, Failure> {
    let (text, name) = match source {
        Source::Table1 => (TABLE1_JSON.to_string(), "bundled table1.json".to_string()),
        Source::Path(p) => (
            std::fs::read_to_string(p)
                .map_err(|e| bad(format!("reading config {}: {e}", p.display())))?,
            p.display().to_string(),
        ),
        Source::Text { text, name } => (text.to_string(), name.to_string()),
    };
    let mut root: Value = serde_json::from_str(&text)
        .map_err(|e| bad(format!("config {name}: invalid JSON: {e}")))?;
    if !sets.is_empty() {
        let obj = root
            .as_object_mut()
            .ok_or_else(|| bad(format!("config {name}: top level must be a JSON object")))?;
        obj.entry("statics")
            .or_insert_with(|| Value::Object(Default::default()));
    }
    for s in sets {
        let (key, raw) = overrides::parse_assignment(s).map_err(|e| bad(e.to_string()))?;
        let (section, leaf) = resolve_key(&root, key)?;
        overrides::set_path(
            &mut root,
            &format!("{section}.{leaf}"),
            overrides::parse_value(raw),
            &["statics"],
        )
        .map_err(|e| bad(e.to_string()))?;
    }
    let name = if sets.is_empty() {
        name
    } else {
        format!("{name} with --set {}", sets.join(" --set "))
    };
    let statics_value = root.as_object_mut().and_then(|o| o.remove("statics"));
    let statics: StaticsConfig = match statics_value {
        Some(v) => {
            serde_json::from_value(v).map_err(|e| bad(format!("config {name}: statics: {e}")))?
        }
        None => StaticsConfig::default(),
    };
    let setup: BristleSetupConfig =
        serde_json::from_value(root).map_err(|e| bad(format!("config {name}: {e}")))?;
    setup
        .resolve()
        .map_err(|e| bad(format!("config {name}: {e}")))?;
    let mut settings = StaticsSettings::default();
    if let Some(t) = statics.newton_tolerance {
        if !(t > 0.0 && t < 1e-2) {
            return Err(bad(format!(
                "statics.newton_tolerance = {t}: must be in (0, 1e-2)"
            )));
        }
        settings.newton.tolerance = t;
    }
    if let Some(m) = statics.max_newton_iterations {
        if m == 0 {
            return Err(bad("statics.max_newton_iterations must be >= 1".into()));
        }
        settings.newton.max_iterations = m;
    }
    if let Some(k) = statics.stick_stiffness_n_per_m {
        if !(k > 0.0 && k.is_finite()) {
            return Err(bad(format!(
                "statics.stick_stiffness_n_per_m = {k}: must be > 0"
            )));
        }
        settings.stick_stiffness_n_per_m = k;
    }
    if let Some(t) = statics.critical_tolerance_mm {
        if !(t > 0.0 && t.is_finite()) {
            return Err(bad(format!(
                "statics.critical_tolerance_mm = {t}: must be > 0"
            )));
        }
        settings.critical_tolerance_m = t * 1e-3;
    }
    let ground = match statics.ground.as_deref() {
        None | Some("penalty") => Ground::Penalty,
        Some("rigid") => Ground::Rigid,
        Some(other) => {
            return Err(bad(format!(
                "statics.ground = `{other}`: use \"penalty\" or \"rigid\""
            )))
        }
    };
    Ok(Loaded {
        setup,
        settings,
        ground,
    })
}
