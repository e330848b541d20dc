//! What the executor tests (`executors.rs`, `slurm.rs`) share: running the binary,
//! a fresh folder per test, and a run's answer with its wall times set aside.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

/// The CLI binary the tests drive.
pub const BIN: &str = env!("CARGO_BIN_EXE_foxtail");
/// A cheap optimisation (few links, a short scenario) for the executor tests.
pub const CONFIG: &str = "configs/optimize/cluster-test.json";

/// The root package's folder (the repository): where configs/, results/ and scripts/
/// are.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Run the CLI with `args`.
pub fn foxtail(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("run foxtail")
}

/// An empty folder for one test, named after the calling test file, the process and
/// `name` (the test files share one binary, so `name` need only be unique in its file).
#[track_caller]
pub fn tempdir(name: &str) -> PathBuf {
    let file = std::panic::Location::caller().file();
    let stem = Path::new(file)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("test");
    let d = std::env::temp_dir().join(format!("foxtail-{stem}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A run's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A JSON value with every `wall_time_s` field removed (the only thing that differs
/// between two runs of the same designs).
pub fn without_wall_times(v: &Value) -> Value {
    match v {
        Value::Object(o) => Value::Object(
            o.iter()
                .filter(|(k, _)| !k.contains("wall_time"))
                .map(|(k, x)| (k.clone(), without_wall_times(x)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(without_wall_times).collect()),
        x => x.clone(),
    }
}

/// A JSON file.
pub fn read(p: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

/// The run's history and recommended design (its `design` block but the search
/// statistics), wall times removed.
pub fn answer(dir: &Path) -> (Value, Value) {
    let h = without_wall_times(&read(&dir.join("history.json")));
    let mut rec = read(&dir.join("recommended.json"));
    rec["design"].as_object_mut().unwrap().remove("search");
    (h, without_wall_times(&rec))
}
