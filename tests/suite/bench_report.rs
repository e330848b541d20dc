//! The README's Speed table is what `scripts/bench_report.py` makes of the committed
//! `results/bench/benchmarks.json`: the check passes on the tree, fails on a table
//! edited by hand, and a criterion estimate is carried into the file and the table
//! unchanged (median and 95 % interval, converted from ns).

use crate::common::{root, tempdir};
use std::process::{Command, Output};

fn report(args: &[&str]) -> Output {
    Command::new("python3")
        .arg(root().join("scripts/bench_report.py"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("python3 runs scripts/bench_report.py (the README's Speed table needs it)")
}

#[test]
fn the_readme_speed_table_is_generated_from_the_committed_file() {
    let out = report(&["--check"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // a number edited by hand in the table fails the check
    let dir = tempdir("edited");
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let begin = readme.find("<!-- bench_report: begin").expect("markers");
    let row = begin + readme[begin..].find(" us |").expect("a measured row in us");
    let edited = format!("{}9{}", &readme[..row], &readme[row..]);
    std::fs::write(dir.join("README.md"), edited).unwrap();
    let out = report(&[
        "--check",
        "--readme",
        dir.join("README.md").to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "a hand-edited table passed the check"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_criterion_estimate_reaches_the_file_and_the_table() {
    let dir = tempdir("estimate");
    let new = dir.join("criterion/rhs_robot_16x5/new");
    std::fs::create_dir_all(&new).unwrap();
    std::fs::write(
        new.join("benchmark.json"),
        r#"{"group_id":"rhs_robot_16x5","function_id":null,"value_str":null,
            "throughput":null,"full_id":"rhs_robot_16x5","directory_name":"rhs_robot_16x5",
            "title":"rhs_robot_16x5"}"#,
    )
    .unwrap();
    std::fs::write(
        new.join("estimates.json"),
        r#"{"median":{"confidence_interval":{"confidence_level":0.95,
            "lower_bound":4230.0,"upper_bound":4410.0},"point_estimate":4330.0,
            "standard_error":20.0}}"#,
    )
    .unwrap();
    std::fs::write(
        new.join("sample.json"),
        r#"{"iters":[1,2,3],"times":[1,2,3]}"#,
    )
    .unwrap();
    std::fs::copy(root().join("README.md"), dir.join("README.md")).unwrap();
    let json = dir.join("benchmarks.json");
    let out = report(&[
        "--no-run",
        "--profile",
        "bench",
        "--criterion-dir",
        dir.join("criterion").to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
        "--readme",
        dir.join("README.md").to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let b = &doc["benchmarks"][0];
    assert_eq!(b["benchmark"], "rhs_robot_16x5");
    assert!((b["median_s"].as_f64().unwrap() - 4.33e-6).abs() < 1e-18);
    assert!((b["interval_s"][0].as_f64().unwrap() - 4.23e-6).abs() < 1e-18);
    assert!((b["interval_s"][1].as_f64().unwrap() - 4.41e-6).abs() < 1e-18);
    assert_eq!(b["samples"], 3);
    let readme = std::fs::read_to_string(dir.join("README.md")).unwrap();
    let line = readme
        .lines()
        .find(|l| l.starts_with("| `rhs_robot_16x5`"))
        .expect("the rhs row");
    assert!(
        line.contains("| 4.33 us | 4.23 us to 4.41 us | 5 us |"),
        "{line}"
    );
    // and the rewritten README passes its own check
    let out = report(&[
        "--check",
        "--json",
        json.to_str().unwrap(),
        "--readme",
        dir.join("README.md").to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
