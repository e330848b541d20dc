//! Loading a bristle config for the statics: the bundled Table 1, a JSON file or JSON
//! text, with `--set key=value` overrides and the optional `"statics"` section of
//! solver settings. The CLI's statics commands and the Python package both load
//! through [`load_config`], so their messages are the same.
//!
//! A `--set` key is a dotted path (`bristle.n_links`) or a bare leaf that names a
//! field of exactly one section (`mu_k` is `contact.mu_k`). Every value is checked
//! once, here, and a bad one is reported with the field's name.

use std::path::{Path, PathBuf};

use foxtail_model::config::BristleSetupConfig;
use foxtail_model::overrides::{self, OverrideError};
use foxtail_model::{ModelError, TABLE1_JSON};
use serde::Deserialize;
use serde_json::Value;
use thiserror::Error;

use crate::{Ground, StaticsSettings};

/// Where a config comes from.
#[derive(Debug, Clone, Copy)]
pub enum ConfigSource<'a> {
    /// The bundled Table 1 (`configs/table1.json`).
    Table1,
    /// A JSON file.
    Path(&'a Path),
    /// JSON text, with the name messages call it by.
    Text {
        /// The JSON.
        text: &'a str,
        /// How messages name it (`<dict>` for a Python dict).
        name: &'a str,
    },
}

/// Solver settings a config may carry under `"statics"`; every field is optional and
/// falls back to [`StaticsSettings::default`].
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct StaticsConfig {
    /// Ground model: "penalty" (compliant, K_G) or "rigid". Default "penalty".
    pub ground: Option<String>,
    /// Newton tolerance on the scaled residual, in (0, 1e-2). Default 1e-10.
    pub newton_tolerance: Option<f64>,
    /// Newton iteration cap, at least 1. Default 50.
    pub max_newton_iterations: Option<usize>,
    /// Regularising tangential stiffness of a stuck tip in snap searches, N/m.
    /// Default 1e6.
    pub stick_stiffness_n_per_m: Option<f64>,
    /// Bisection tolerance for critical points, mm. Default 0.001.
    pub critical_tolerance_mm: Option<f64>,
    /// Whether the joints between links touch the ground too (the dynamics'
    /// `simulation.joint_wall_contact`). Default true.
    pub joint_wall_contact: Option<bool>,
}

/// A loaded, validated config.
#[derive(Debug, Clone)]
pub struct LoadedConfig {
    /// The bristle setup as written (paper units), overrides applied.
    pub setup: BristleSetupConfig,
    /// Solver settings.
    pub settings: StaticsSettings,
    /// Ground model.
    pub ground: Ground,
}

/// A config that could not be loaded; every message names the config and the field.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("reading config {}: {message}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        message: String,
    },
    /// The text is not JSON.
    #[error("config {name}: invalid JSON: {message}")]
    Json {
        /// The config's name.
        name: String,
        /// serde_json's message, with line and column.
        message: String,
    },
    /// The JSON is not an object, so `--set` has nowhere to go.
    #[error("config {name}: top level must be a JSON object")]
    NotObject {
        /// The config's name.
        name: String,
    },
    /// A `--set` key names no field, or names a bare leaf found in several sections.
    #[error("unknown --set key `{key}`: use one of {}", known.join(", "))]
    UnknownKey {
        /// The key as given.
        key: String,
        /// Every `section.field` the config has.
        known: Vec<String>,
    },
    /// A `--set` assignment could not be applied.
    #[error(transparent)]
    Override(#[from] OverrideError),
    /// A field is missing, unknown or of the wrong type (serde's message names it).
    #[error("config {name}: {section}{message}")]
    Fields {
        /// The config's name, with its overrides.
        name: String,
        /// `"statics: "` for the statics section, else empty.
        section: &'static str,
        /// serde_json's message.
        message: String,
    },
    /// The bristle setup is physically invalid.
    #[error("config {name}: {source}")]
    Setup {
        /// The config's name, with its overrides.
        name: String,
        /// What the model rejected.
        source: ModelError,
    },
    /// A statics setting is out of range.
    #[error("statics.{field} = {value}: {requirement}")]
    InvalidSetting {
        /// The field of the `statics` section.
        field: &'static str,
        /// The value given.
        value: String,
        /// What it must satisfy.
        requirement: &'static str,
    },
}

/// The sections whose leaves `--set` accepts without a section name.
const SECTIONS: [&str; 5] = ["bristle", "material", "contact", "environment", "statics"];

/// `section.leaf` for a `--set` key, or why there is none.
fn resolve_key(root: &Value, key: &str) -> Result<(String, String), ConfigError> {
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
    Err(ConfigError::UnknownKey {
        key: key.to_string(),
        known,
    })
}

fn invalid(field: &'static str, value: impl ToString, requirement: &'static str) -> ConfigError {
    ConfigError::InvalidSetting {
        field,
        value: value.to_string(),
        requirement,
    }
}

/// Load a config and apply `sets` (`key=value`), as `foxtail --config F --set ...`.
pub fn load_config(source: ConfigSource, sets: &[String]) -> Result<LoadedConfig, ConfigError> {
    let (text, name) = match source {
        ConfigSource::Table1 => (TABLE1_JSON.to_string(), "bundled table1.json".to_string()),
        ConfigSource::Path(p) => (
            std::fs::read_to_string(p).map_err(|e| ConfigError::Read {
                path: p.to_path_buf(),
                message: e.to_string(),
            })?,
            p.display().to_string(),
        ),
        ConfigSource::Text { text, name } => (text.to_string(), name.to_string()),
    };
    let mut root: Value = serde_json::from_str(&text).map_err(|e| ConfigError::Json {
        name: name.clone(),
        message: e.to_string(),
    })?;
    if !sets.is_empty() {
        let obj = root
            .as_object_mut()
            .ok_or_else(|| ConfigError::NotObject { name: name.clone() })?;
        // the statics section's fields are all optional: `--set` may add them
        obj.entry("statics")
            .or_insert_with(|| Value::Object(Default::default()));
    }
    for s in sets {
        let (key, raw) = overrides::parse_assignment(s)?;
        let (section, leaf) = resolve_key(&root, key)?;
        overrides::set_path(
            &mut root,
            &format!("{section}.{leaf}"),
            overrides::parse_value(raw),
            &["statics"],
        )?;
    }
    // the values checked below may have come from the overrides: say so
    let name = if sets.is_empty() {
        name
    } else {
        format!("{name} with --set {}", sets.join(" --set "))
    };
    let fields = |section, e: serde_json::Error| ConfigError::Fields {
        name: name.clone(),
        section,
        message: e.to_string(),
    };
    let statics: StaticsConfig = match root.as_object_mut().and_then(|o| o.remove("statics")) {
        Some(v) => serde_json::from_value(v).map_err(|e| fields("statics: ", e))?,
        None => StaticsConfig::default(),
    };
    let setup: BristleSetupConfig = serde_json::from_value(root).map_err(|e| fields("", e))?;
    setup.resolve().map_err(|source| ConfigError::Setup {
        name: name.clone(),
        source,
    })?;
    let mut settings = StaticsSettings::default();
    if let Some(t) = statics.newton_tolerance {
        if !(t > 0.0 && t < 1e-2) {
            return Err(invalid("newton_tolerance", t, "must be in (0, 1e-2)"));
        }
        settings.newton.tolerance = t;
    }
    if let Some(m) = statics.max_newton_iterations {
        if m == 0 {
            return Err(invalid("max_newton_iterations", m, "must be >= 1"));
        }
        settings.newton.max_iterations = m;
    }
    if let Some(k) = statics.stick_stiffness_n_per_m {
        if !(k > 0.0 && k.is_finite()) {
            return Err(invalid("stick_stiffness_n_per_m", k, "must be > 0"));
        }
        settings.stick_stiffness_n_per_m = k;
    }
    if let Some(t) = statics.critical_tolerance_mm {
        if !(t > 0.0 && t.is_finite()) {
            return Err(invalid("critical_tolerance_mm", t, "must be > 0"));
        }
        settings.critical_tolerance_m = t * 1e-3;
    }
    if let Some(on) = statics.joint_wall_contact {
        settings.joint_wall_contact = on;
    }
    let ground = match statics.ground.as_deref() {
        None | Some("penalty") => Ground::Penalty,
        Some("rigid") => Ground::Rigid,
        Some(other) => {
            return Err(invalid(
                "ground",
                format!("`{other}`"),
                "use \"penalty\" or \"rigid\"",
            ))
        }
    };
    Ok(LoadedConfig {
        setup,
        settings,
        ground,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sets(s: &[&str]) -> Vec<String> {
        s.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn a_bare_leaf_sets_its_one_section() {
        let c = load_config(
            ConfigSource::Table1,
            &sets(&["mu_k=0.3", "statics.ground=rigid"]),
        )
        .unwrap();
        assert_eq!(c.setup.contact.mu_k, 0.3);
        assert_eq!(c.ground, Ground::Rigid);
        assert!(c.settings.joint_wall_contact);
        let c = load_config(
            ConfigSource::Table1,
            &sets(&["statics.joint_wall_contact=false"]),
        )
        .unwrap();
        assert!(!c.settings.joint_wall_contact);
    }

    #[test]
    fn bad_values_name_their_field() {
        let e = load_config(
            ConfigSource::Table1,
            &sets(&["statics.newton_tolerance=0.5"]),
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "statics.newton_tolerance = 0.5: must be in (0, 1e-2)"
        );
        let e = load_config(ConfigSource::Table1, &sets(&["n_links=0"])).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("config bundled table1.json with --set n_links=0: ")
                && e.to_string().contains("n_links"),
            "{e}"
        );
        let e = load_config(ConfigSource::Table1, &sets(&["mu=1"])).unwrap_err();
        assert!(e
            .to_string()
            .starts_with("unknown --set key `mu`: use one of "));
        let e = load_config(
            ConfigSource::Text {
                text: "{\"bristle\": 1",
                name: "<dict>",
            },
            &[],
        )
        .unwrap_err();
        assert!(
            e.to_string().starts_with("config <dict>: invalid JSON: "),
            "{e}"
        );
    }
}
