//! The statics functions: `equilibrium`, `fr_sweep`, `fr_map`; the same library
//! calls and JSON as the CLI's `src/statics_cmd.rs`.

use std::path::Path;

use foxtail_model::config::BristleSetupConfig;
use foxtail_model::TABLE1_JSON;
use foxtail_statics::output::{
    check_sweep_value, equilibrium_study, height_spec, map_json, sweep_json, HeightOptionNames,
};
use foxtail_statics::sweep::{
    force_ratio_map, linspace as crate_linspace, sweep_1d, HeightSpec, SweepParam, SweepPoint,
};
use foxtail_statics::{load_config, ConfigSource, Ground, LoadedConfig, StaticsError};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::json;

use crate::interrupt::interruptible_statics;
use crate::Failure;

/// The bundled Table 1 config, as JSON text.
#[pyfunction]
pub fn table1_json() -> &'static str {
    TABLE1_JSON
}

/// The sweep parameters' names.
#[pyfunction]
pub fn sweep_params() -> Vec<&'static str> {
    SweepParam::ALL.map(|p| p.name()).to_vec()
}

/// `k` evenly spaced values from `a` to `b`, exactly as the CLI's ranges.
#[pyfunction]
pub fn linspace<'py>(py: Python<'py>, a: f64, b: f64, k: usize) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, crate_linspace(a, b, k))
}

/// Statics errors that come from the input are bad input; a solver that did not
/// converge is a solver failure (the CLI's `classify`).
fn classify(e: StaticsError) -> Failure {
    if e.is_bad_input() {
        Failure::BadInput(e.to_string())
    } else {
        Failure::Solver(e.to_string())
    }
}

/// The config and height options every statics function takes.
pub struct Common {
    config_path: Option<String>,
    config_json: Option<String>,
    sets: Vec<String>,
    ground: Option<String>,
    height_mm: Option<f64>,
    fy_n: Option<f64>,
}

impl Common {
    fn load(&self) -> Result<LoadedConfig, Failure> {
        let source = match (&self.config_path, &self.config_json) {
            (Some(p), _) => ConfigSource::Path(Path::new(p)),
            (None, Some(t)) => ConfigSource::Text {
                text: t,
                name: "<dict>",
            },
            (None, None) => ConfigSource::Table1,
        };
        let mut loaded =
            load_config(source, &self.sets).map_err(|e| Failure::BadInput(e.to_string()))?;
        match self.ground.as_deref() {
            None => {}
            Some("penalty") => loaded.ground = Ground::Penalty,
            Some("rigid") => loaded.ground = Ground::Rigid,
            Some(o) => {
                return Err(Failure::BadInput(format!(
                    "ground `{o}`: use penalty or rigid"
                )))
            }
        }
        Ok(loaded)
    }

    /// The CLI's `height_spec`.
    fn height_spec(&self) -> Result<HeightSpec, Failure> {
        let names = HeightOptionNames {
            height_mm: "height_mm",
            fy_n: "fy_n",
            fy_example: "fy_n=-0.001",
        };
        height_spec(self.height_mm, self.fy_n, names).map_err(|e| Failure::BadInput(e.to_string()))
    }
}

/// `foxtail equilibrium --json`: the JSON text it prints.
#[pyfunction]
#[pyo3(signature = (config_path, config_json, sets, ground, height_mm, fy_n))]
pub fn equilibrium(
    py: Python<'_>,
    config_path: Option<String>,
    config_json: Option<String>,
    sets: Vec<String>,
    ground: Option<String>,
    height_mm: Option<f64>,
    fy_n: Option<f64>,
) -> PyResult<String> {
    let common = Common {
        config_path,
        config_json,
        sets,
        ground,
        height_mm,
        fy_n,
    };
    interruptible_statics(py, move |_on_point| {
        let loaded = common.load()?;
        let spec = common.height_spec()?;
        let study = equilibrium_study(&loaded, spec).map_err(classify)?;
        Ok(study.to_json(&loaded).to_string())
    })
}

fn parse_param(name: &str) -> Result<SweepParam, Failure> {
    SweepParam::parse(name).ok_or_else(|| {
        Failure::BadInput(format!(
            "unknown parameter `{name}`: use one of {}",
            SweepParam::ALL.map(|p| p.name()).join(", ")
        ))
    })
}

/// Check that every value of a parameter gives a valid config (the CLI's
/// `validate_range`, on each value instead of the two ends of a range: Python may
/// pass any values). `what` names the argument in messages.
fn validate_values(
    base: &BristleSetupConfig,
    param: SweepParam,
    values: &[f64],
    what: &str,
) -> Result<(), Failure> {
    let bad = Failure::BadInput;
    if values.is_empty() {
        return Err(bad(format!("{what}: give at least one value")));
    }
    for &v in values {
        if !v.is_finite() {
            return Err(bad(format!(
                "{what}: {} {v} is not a finite number",
                param.name()
            )));
        }
        check_sweep_value(base, param, v).map_err(|e| bad(format!("{what}: {e}")))?;
    }
    Ok(())
}

fn branch_name<T: serde::Serialize>(b: &Option<T>) -> Option<String> {
    b.as_ref()
        .and_then(|b| json!(b).as_str().map(str::to_string))
}

/// The points' columns as numpy arrays (NaN where a value is missing).
fn point_columns<'py>(
    py: Python<'py>,
    points: &[SweepPoint],
    out: &Bound<'py, PyDict>,
) -> PyResult<()> {
    let col = |f: &dyn Fn(&SweepPoint) -> Option<f64>| -> Vec<f64> {
        points.iter().map(|p| f(p).unwrap_or(f64::NAN)).collect()
    };
    out.set_item("height_mm", PyArray1::from_vec(py, col(&|p| p.height_mm)))?;
    out.set_item(
        "normal_force_neutral_n",
        PyArray1::from_vec(py, col(&|p| p.normal_force_neutral_n)),
    )?;
    out.set_item(
        "normal_force_forward_n",
        PyArray1::from_vec(py, col(&|p| p.normal_force_forward_n)),
    )?;
    out.set_item(
        "normal_force_backward_n",
        PyArray1::from_vec(py, col(&|p| p.normal_force_backward_n)),
    )?;
    out.set_item(
        "force_ratio",
        PyArray1::from_vec(py, col(&|p| p.force_ratio)),
    )?;
    out.set_item(
        "converged",
        PyArray1::from_vec(py, points.iter().map(|p| p.converged).collect()),
    )?;
    out.set_item(
        "forward_branch",
        points
            .iter()
            .map(|p| branch_name(&p.forward_branch))
            .collect::<Vec<_>>(),
    )?;
    out.set_item(
        "backward_branch",
        points
            .iter()
            .map(|p| branch_name(&p.backward_branch))
            .collect::<Vec<_>>(),
    )?;
    out.set_item(
        "error",
        points.iter().map(|p| p.error.clone()).collect::<Vec<_>>(),
    )?;
    Ok(())
}

/// `foxtail fr-sweep`: a dict of numpy columns plus `json`, the text
/// `foxtail fr-sweep --json` prints for the same values.
#[pyfunction]
#[pyo3(signature = (config_path, config_json, sets, ground, height_mm, fy_n, param, values))]
#[allow(clippy::too_many_arguments)]
pub fn fr_sweep<'py>(
    py: Python<'py>,
    config_path: Option<String>,
    config_json: Option<String>,
    sets: Vec<String>,
    ground: Option<String>,
    height_mm: Option<f64>,
    fy_n: Option<f64>,
    param: String,
    values: Vec<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let common = Common {
        config_path,
        config_json,
        sets,
        ground,
        height_mm,
        fy_n,
    };
    let (report, text) = interruptible_statics(py, move |on_point| {
        let loaded = common.load()?;
        let param = parse_param(&param)?;
        validate_values(&loaded.setup, param, &values, "values")?;
        let spec = common.height_spec()?;
        let report = sweep_1d(
            &loaded.setup,
            param,
            &values,
            spec,
            loaded.ground,
            &loaded.settings,
            on_point,
        );
        let text = sweep_json(&report, &loaded.setup).to_string();
        Ok((report, text))
    })?;
    let out = PyDict::new(py);
    out.set_item("param", report.param.name())?;
    out.set_item(
        "values",
        PyArray1::from_vec(py, report.points.iter().map(|p| p.value).collect()),
    )?;
    point_columns(py, &report.points, &out)?;
    out.set_item("json", text)?;
    Ok(out)
}

/// `foxtail fr-map`: a dict of flat numpy columns in the map's row-major order
/// (index j * len(xs) + i is (xs[i], ys[j])) plus `json`, the text
/// `foxtail fr-map --json` prints without its wall time.
#[pyfunction]
#[pyo3(signature = (config_path, config_json, sets, ground, height_mm, fy_n, x, y, serial))]
#[allow(clippy::too_many_arguments)]
pub fn fr_map<'py>(
    py: Python<'py>,
    config_path: Option<String>,
    config_json: Option<String>,
    sets: Vec<String>,
    ground: Option<String>,
    height_mm: Option<f64>,
    fy_n: Option<f64>,
    x: (String, f64, f64, usize),
    y: (String, f64, f64, usize),
    serial: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let common = Common {
        config_path,
        config_json,
        sets,
        ground,
        height_mm,
        fy_n,
    };
    let (map, text) = interruptible_statics(py, move |on_point| {
        let loaded = common.load()?;
        let axis = |(name, a, b, k): &(String, f64, f64, usize),
                    what: &str|
         -> Result<(SweepParam, Vec<f64>), Failure> {
            let p = parse_param(name)?;
            if *k == 0 {
                return Err(Failure::BadInput(format!(
                    "{what}=({name}, {a}, {b}, {k}): the number of steps must be >= 1"
                )));
            }
            let values = crate_linspace(*a, *b, *k);
            validate_values(&loaded.setup, p, &values, what)?;
            Ok((p, values))
        };
        let (xp, xs) = axis(&x, "x")?;
        let (yp, ys) = axis(&y, "y")?;
        if xp == yp {
            return Err(Failure::BadInput(format!(
                "x and y both sweep `{}`: choose two different parameters",
                xp.name()
            )));
        }
        let spec = common.height_spec()?;
        let map = force_ratio_map(
            &loaded.setup,
            xp,
            &xs,
            yp,
            &ys,
            spec,
            loaded.ground,
            &loaded.settings,
            !serial,
            on_point,
        );
        let text = map_json(&map, &loaded.setup, None).to_string();
        Ok((map, text))
    })?;
    let out = PyDict::new(py);
    out.set_item("x_param", map.x_param.name())?;
    out.set_item("y_param", map.y_param.name())?;
    out.set_item("xs", PyArray1::from_vec(py, map.xs.clone()))?;
    out.set_item("ys", PyArray1::from_vec(py, map.ys.clone()))?;
    point_columns(py, &map.points, &out)?;
    out.set_item("json", text)?;
    Ok(out)
}
