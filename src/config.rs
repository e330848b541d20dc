//! Loading a bristle config: the bundled Table 1 or a JSON file, `--set` overrides,
//! and the optional `statics` section of solver settings.

use std::path::Path;

use anyhow::Context;
use foxtail_model::config::BristleSetupConfig;
use foxtail_model::overrides;
use foxtail_model::TABLE1_JSON;
use foxtail_statics::{Ground, StaticsSettings};
use serde::Deserialize;
use serde_json::Value;

use crate::UsageError;

/// Solver settings a config may carry under `"statics"`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct StaticsConfig {
    /// Ground model: "penalty" (compliant, K_G) or "rigid".
    pub ground: Option<String>,
    /// Newton tolerance on the scaled residual (default 1e-10).
    pub newton_tolerance: Option<f64>,
    /// Newton iteration cap (default 50).
    pub max_newton_iterations: Option<usize>,
    /// Regularising tangential stiffness of a stuck tip in snap searches, N/m (default 1e6).
    pub stick_stiffness_n_per_m: Option<f64>,
    /// Bisection tolerance for critical points, mm (default 0.001).
    pub critical_tolerance_mm: Option<f64>,
}

/// A loaded config.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The bristle setup as written (paper units).
    pub setup: BristleSetupConfig,
    /// Solver settings.
    pub settings: StaticsSettings,
    /// Ground model.
    pub ground: Ground,
}

/// Leaf names accepted by `--set` without their section.
const SECTIONS: [&str; 5] = ["bristle", "material", "contact", "environment", "statics"];

fn resolve_key(root: &Value, key: &str) -> Result<(String, String), UsageError> {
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
    Err(UsageError(format!(
        "unknown --set key `{key}`: use one of {}",
        known.join(", ")
    )))
}

/// Load the config at `path` (or the bundled Table 1), apply `--set key=value`.
pub fn load(path: Option<&Path>, sets: &[String]) -> anyhow::Result<Loaded> {
    let text = match path {
        Some(p) => {
            std::fs::read_to_string(p).with_context(|| format!("reading config {}", p.display()))?
        }
        None => TABLE1_JSON.to_string(),
    };
    let name = path
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "bundled table1.json".into());
    let mut root: Value = serde_json::from_str(&text)
        .map_err(|e| UsageError(format!("config {name}: invalid JSON: {e}")))?;
    if !sets.is_empty() {
        let obj = root
            .as_object_mut()
            .ok_or_else(|| UsageError(format!("config {name}: top level must be a JSON object")))?;
        // the statics section's fields are all optional: `--set` may add them
        obj.entry("statics")
            .or_insert_with(|| Value::Object(Default::default()));
    }
    for s in sets {
        let (key, raw) = overrides::parse_assignment(s).map_err(|e| UsageError(e.to_string()))?;
        let (section, leaf) = resolve_key(&root, key)?;
        overrides::set_path(
            &mut root,
            &format!("{section}.{leaf}"),
            overrides::parse_value(raw),
            &["statics"],
        )
        .map_err(|e| UsageError(e.to_string()))?;
    }
    // the values checked below may have come from the overrides: say so
    let name = if sets.is_empty() {
        name
    } else {
        format!("{name} with --set {}", sets.join(" --set "))
    };
    let statics_value = root.as_object_mut().and_then(|o| o.remove("statics"));
    let statics: StaticsConfig = match statics_value {
        Some(v) => serde_json::from_value(v)
            .map_err(|e| UsageError(format!("config {name}: statics: {e}")))?,
        None => StaticsConfig::default(),
    };
    let setup: BristleSetupConfig =
        serde_json::from_value(root).map_err(|e| UsageError(format!("config {name}: {e}")))?;
    // Validate once, at load, so the message names the field.
    setup
        .resolve()
        .map_err(|e| UsageError(format!("config {name}: {e}")))?;
    let mut settings = StaticsSettings::default();
    if let Some(t) = statics.newton_tolerance {
        if !(t > 0.0 && t < 1e-2) {
            return Err(UsageError(format!(
                "statics.newton_tolerance = {t}: must be in (0, 1e-2)"
            ))
            .into());
        }
        settings.newton.tolerance = t;
    }
    if let Some(m) = statics.max_newton_iterations {
        if m == 0 {
            return Err(UsageError("statics.max_newton_iterations must be >= 1".into()).into());
        }
        settings.newton.max_iterations = m;
    }
    if let Some(k) = statics.stick_stiffness_n_per_m {
        if !(k > 0.0 && k.is_finite()) {
            return Err(UsageError(format!(
                "statics.stick_stiffness_n_per_m = {k}: must be > 0"
            ))
            .into());
        }
        settings.stick_stiffness_n_per_m = k;
    }
    if let Some(t) = statics.critical_tolerance_mm {
        if !(t > 0.0 && t.is_finite()) {
            return Err(
                UsageError(format!("statics.critical_tolerance_mm = {t}: must be > 0")).into(),
            );
        }
        settings.critical_tolerance_m = t * 1e-3;
    }
    let ground = match statics.ground.as_deref() {
        None | Some("penalty") => Ground::Penalty,
        Some("rigid") => Ground::Rigid,
        Some(other) => {
            return Err(UsageError(format!(
                "statics.ground = `{other}`: use \"penalty\" or \"rigid\""
            ))
            .into())
        }
    };
    Ok(Loaded {
        setup,
        settings,
        ground,
    })
}
