//! The step trace (`FOXTAIL_STEP_TRACE`, `crates/foxtail-dynamics/src/radau/trace.rs`)
//! and its summary (`scripts/step_trace.py`, README "Where the attempts go"): a traced
//! run writes the same files as an untraced one, and the summary counts the attempts
//! and events that the run's own report counts, and matches every event to a tip
//! switch of `summary.json`. The per-group errors (`FOXTAIL_STEP_TRACE_GROUPS`) make
//! up each attempt's error, and the multirate bound of one group that is every state is
//! exactly 1x.

use crate::common::{foxtail, root, stderr, tempdir, BIN};
use std::process::Command;

/// The number after `label` in `text` (the first one).
fn number_after(text: &str, label: &str) -> usize {
    let at = text
        .find(label)
        .unwrap_or_else(|| panic!("no {label:?} in\n{text}"));
    text[at + label.len()..]
        .trim_start()
        .chars()
        .take_while(|c| c.is_ascii_digit())
        .collect::<String>()
        .parse()
        .unwrap_or_else(|_| panic!("no number after {label:?} in\n{text}"))
}

#[test]
fn a_traced_drag_is_unchanged_and_its_summary_counts_what_the_run_reports() {
    let dir = tempdir("drag");
    let scenario = root().join("configs/scenarios/backward-drag-reference.json");
    let (plain, traced, trace) = (dir.join("plain"), dir.join("traced"), dir.join("trace.csv"));
    let groups = dir.join("groups.csv");
    let out = foxtail(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--out",
        plain.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = Command::new(BIN)
        .args([
            "simulate",
            scenario.to_str().unwrap(),
            "--out",
            traced.to_str().unwrap(),
        ])
        .env("FOXTAIL_STEP_TRACE", &trace)
        .env("FOXTAIL_STEP_TRACE_GROUPS", &groups)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(
        std::fs::read(plain.join("timeseries.csv")).unwrap(),
        std::fs::read(traced.join("timeseries.csv")).unwrap(),
        "the trace changed the run"
    );
    let summary = traced.join("summary.json");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let report = &report["report"];
    let out = Command::new("python3")
        .arg(root().join("scripts/step_trace.py"))
        .arg(&trace)
        .arg("--summary")
        .arg(&summary)
        .arg("--groups")
        .arg(&groups)
        .output()
        .expect("python3 runs scripts/step_trace.py");
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    let count = |key: &str| report[key].as_u64().unwrap() as usize;
    assert_eq!(number_after(&text, "accepted"), count("steps"), "{text}");
    assert_eq!(
        number_after(&text, "rejected"),
        count("rejected_steps"),
        "{text}"
    );
    let events = number_after(&text, "events");
    assert_eq!(events, count("contact_events"), "{text}");
    // the drag sticks and then slides backward: two tip switches, both matched
    assert!(events >= 2, "{text}");
    let matched: usize = ["stick: ", "slip_backward: ", "slip_forward: ", "other: "]
        .iter()
        .filter(|k| text.contains(&format!("  {k}")))
        .map(|k| number_after(&text, &format!("  {k}")))
        .sum();
    assert_eq!(matched, events, "{text}");
    assert!(
        !text.contains("  other: "),
        "an event not matched to a tip switch: {text}"
    );

    // the drag's body is held: its one group, the bristle, is every state, so the
    // groups' errors are the attempts' own and a multirate method saves nothing
    let lines = std::fs::read_to_string(&groups).unwrap();
    let mut lines = lines.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(head[0], "groups", "{head:?}");
    assert_eq!(head.len(), 3, "one group: {head:?}");
    let mut attempts = 0;
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!((f[0], f[1]), ("attempt", head[1]), "{l}");
        let (err, nd): (f64, usize) = (f[5].parse().unwrap(), f[6].parse().unwrap());
        assert_eq!(head[2], format!("bristle[{nd}]"), "{l}");
        let rms: f64 = f[7].parse().unwrap();
        // err is at least 1e-10 (RADAU5's floor on the norm)
        assert!((rms.max(1e-10) - err).abs() <= 1e-12 * err, "{l}");
        attempts += 1;
    }
    assert_eq!(attempts, count("steps") + count("rejected_steps"));
    assert!(
        text.contains("multirate bound, own norm: 1.000 of the single-rate cost (1.00x)"),
        "{text}"
    );
}
