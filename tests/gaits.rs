//! The paper's section 4 locomotion cases, end to end: each bundled
//! `configs/scenarios/gait-*.json` runs through the `foxtail` binary for two gait
//! cycles, and the physical claim the paper makes about it is checked on the
//! written summary and time series (travel per cycle, the direction of each phase,
//! which bristles advance when). The thresholds are set by the physics the paper
//! describes (a direction, a ratio, "nearly no travel"), not fitted to our output.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A finished run: summary.json and timeseries.csv columns.
struct Run {
    summary: serde_json::Value,
    columns: HashMap<String, Vec<f64>>,
    dir: PathBuf,
}

impl Run {
    fn col(&self, name: &str) -> &[f64] {
        self.columns
            .get(name)
            .unwrap_or_else(|| panic!("timeseries.csv has no column {name}"))
    }

    /// Value of a column at time t (nearest sample).
    fn at(&self, name: &str, t: f64) -> f64 {
        let ts = self.col("t_s");
        let k = ts
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - t).abs().total_cmp(&(b.1 - t).abs()))
            .map(|(k, _)| k)
            .unwrap();
        self.col(name)[k]
    }

    fn travel_per_cycle_mm(&self) -> Vec<f64> {
        self.summary["travel_per_cycle_m"]
            .as_array()
            .expect("travel_per_cycle_m is a list")
            .iter()
            .map(|v| v.as_f64().unwrap() * 1e3)
            .collect()
    }
}

fn run_gait(name: &str, cycles: usize) -> Run {
    run_gait_with(name, cycles, &[], name)
}

fn run_gait_with(name: &str, cycles: usize, sets: &[&str], tag: &str) -> Run {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = root.join(format!("configs/scenarios/gait-{name}.json"));
    let dir = std::env::temp_dir().join(format!("foxtail-gait-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_foxtail"));
    cmd.arg("simulate")
        .arg(&file)
        .arg("--out")
        .arg(&dir)
        .arg("--set")
        .arg(format!("simulation.duration_s={}", 2.0 * cycles as f64));
    for s in sets {
        cmd.arg("--set").arg(s);
    }
    let out = cmd.output().expect("run foxtail");
    assert!(
        out.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert!(summary["error"].is_null(), "{name}: {}", summary["error"]);
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut columns: HashMap<String, Vec<f64>> =
        header.iter().map(|h| (h.clone(), Vec::new())).collect();
    for line in lines {
        for (h, v) in header.iter().zip(line.split(',')) {
            let x: f64 = v.parse().unwrap();
            assert!(x.is_finite(), "{name}: {h} = {v}");
            columns.get_mut(h).unwrap().push(x);
        }
    }
    let run = Run {
        summary,
        columns,
        dir,
    };
    assert_eq!(run.travel_per_cycle_mm().len(), cycles, "{name}");
    assert_eq!(run.summary["gait_period_s"], 2.0);
    assert!(run.summary["mean_speed_m_s"].as_f64().is_some());
    for f in [
        "animation.svg",
        "gait.svg",
        "positions.svg",
        "friction_force.svg",
    ] {
        let text = std::fs::read_to_string(run.dir.join(f)).unwrap();
        assert!(text.contains("<svg"), "{name}: {f}");
    }
    run
}

#[test]
fn horizontal_force_slides_forward_and_holds_backward() {
    let fwd = run_gait("horizontal-force", 2);
    let back = run_gait("horizontal-force-backward", 2);
    let f: f64 = fwd.travel_per_cycle_mm().iter().sum();
    let b: f64 = back.travel_per_cycle_mm().iter().sum();
    for c in fwd.travel_per_cycle_mm() {
        assert!(c > 1.0, "forward tap moves {c} mm per cycle");
    }
    assert!(f >= 10.0 * b.abs(), "forward {f} mm vs backward {b} mm");
    // the backward tap leaves the robot (nearly) where it was
    assert!(b.abs() < 0.01, "backward travel {b} mm");
}

#[test]
fn vertical_force_walks_forward_step_by_step() {
    let r = run_gait("vertical-force", 2);
    for c in r.travel_per_cycle_mm() {
        assert!(c > 0.1, "cycle travel {c} mm");
    }
    // step-wise: the body never slides back by more than a tenth of its travel
    let x = r.col("body_x_mm");
    let mut peak = f64::NEG_INFINITY;
    for &v in x {
        peak = peak.max(v);
        assert!(
            peak - v < 0.1 * x.last().unwrap(),
            "slid back from {peak} to {v}"
        );
    }
    // both sides carry friction: the up and down strokes load different bristles
    let up: f64 = (1..=8)
        .map(|i| r.at(&format!("U{i}_friction_n"), 0.5).abs())
        .sum();
    let down: f64 = (1..=8)
        .map(|i| r.at(&format!("L{i}_friction_n"), 1.5).abs())
        .sum();
    assert!(up > 0.0 && down > 0.0);
}

#[test]
fn pipe_height_change_needs_bristle_diversity() {
    let uniform = run_gait("pipe-height-uniform", 2);
    let graded = run_gait("pipe-height-graded", 2);
    let squeeze_travel = uniform.at("body_x_mm", 0.9) - uniform.at("body_x_mm", 0.0);
    for c in uniform.travel_per_cycle_mm() {
        // the body moves while squeezed but comes back: no net travel
        assert!(
            c.abs() < 0.02 * squeeze_travel.abs().max(0.1),
            "uniform cycle {c} mm"
        );
    }
    for c in graded.travel_per_cycle_mm() {
        assert!(c > 0.5, "graded cycle {c} mm");
    }
}

#[test]
fn inchworm_front_advances_on_extension_and_rear_on_contraction() {
    let r = run_gait("inchworm", 2);
    let travel = r.travel_per_cycle_mm();
    for &c in &travel {
        // forward every cycle, at most the 3 mm stroke
        assert!(c > 1.0 && c < 3.0 + 1e-3, "cycle travel {c} mm");
    }
    for k in 0..2 {
        let t0 = 2.0 * k as f64;
        let (front, rear) = ("L5_tip_x_mm", "L1_tip_x_mm");
        // extension (d_B opens, t0..t0+1): the front tips advance, the rear ones hold
        let df = r.at(front, t0 + 1.0) - r.at(front, t0);
        let dr = r.at(rear, t0 + 1.0) - r.at(rear, t0);
        assert!(
            df > 1.0 && dr.abs() < 0.2 * df,
            "extension: front {df}, rear {dr}"
        );
        // contraction (t0+1..t0+2): the rear tips advance, the front ones hold
        let df = r.at(front, t0 + 2.0) - r.at(front, t0 + 1.0);
        let dr = r.at(rear, t0 + 2.0) - r.at(rear, t0 + 1.0);
        assert!(
            dr > 1.0 && df.abs() < 0.2 * dr,
            "contraction: front {df}, rear {dr}"
        );
    }
}

#[test]
fn phase_difference_advances_on_spreading_and_retreats_less_on_return() {
    let r = run_gait("phase-difference", 2);
    for k in 0..2 {
        let t0 = 2.0 * k as f64;
        let advance = r.at("main_x_mm", t0 + 1.0) - r.at("main_x_mm", t0);
        let retreat = r.at("main_x_mm", t0 + 2.0) - r.at("main_x_mm", t0 + 1.0);
        assert!(advance > 0.0, "spreading moved {advance} mm");
        assert!(retreat < 0.0, "returning moved {retreat} mm");
        assert!(advance + retreat > 0.2, "net {} mm", advance + retreat);
    }
}

#[test]
fn carangiform_travels_forward_under_the_travelling_bend() {
    let r = run_gait("carangiform", 2);
    for c in r.travel_per_cycle_mm() {
        assert!(c > 1.0, "cycle travel {c} mm");
    }
    // continuous: the body is ahead of where it was half a cycle earlier, all along
    let ts = r.col("t_s").to_vec();
    for &t in ts.iter().filter(|&&t| t >= 1.0) {
        let gain = r.at("s1_x_mm", t) - r.at("s1_x_mm", t - 1.0);
        assert!(
            gain > 0.0,
            "lost {gain} mm over the half cycle before t = {t}"
        );
    }
}

#[test]
fn heavy_inchworm_still_walks_but_tilts_and_travels_less() {
    // x80 (the paper's): the robot first sinks and pitches onto the wall (a forward
    // lurch in cycle 1), then crawls; compare the second cycle with the light robot's.
    let light = run_gait("inchworm", 2);
    let heavy = run_gait("inchworm-heavy", 2);
    let max_tilt = |r: &Run| {
        r.col("rear_angle_deg")
            .iter()
            .fold(0.0f64, |m, a| m.max(a.abs()))
    };
    let (tl, th) = (light.travel_per_cycle_mm(), heavy.travel_per_cycle_mm());
    let ratio = th[1] / tl[1];
    eprintln!(
        "heavy travel per cycle {th:?} mm, light {tl:?} mm; second-cycle ratio {ratio:.3}; \
         tilt {:.3} deg vs {:.3} deg",
        max_tilt(&heavy),
        max_tilt(&light)
    );
    assert!(
        th[1] > 0.05,
        "the heavy robot must still move forward: {th:?} mm"
    );
    assert!(
        ratio < 0.5,
        "heavy travels {ratio} x the light one per cycle"
    );
    assert!(
        max_tilt(&heavy) > 10.0 && max_tilt(&heavy) > 5.0 * max_tilt(&light),
        "heavy tilt {} deg vs light {} deg",
        max_tilt(&heavy),
        max_tilt(&light)
    );
    // the body rests on the wall, it does not pass through it: the lowest corner of
    // either 14 x 8.5 mm segment stays within 0.2 mm of the wall (four times the
    // static penetration of the whole weight on one corner, 0.46 N / K_G = 0.05 mm)
    let mut lowest = f64::INFINITY;
    for seg in ["rear", "front"] {
        let (ys, angles) = (
            heavy.col(&format!("{seg}_y_mm")),
            heavy.col(&format!("{seg}_angle_deg")),
        );
        for (y, a) in ys.iter().zip(angles) {
            let (s, c) = a.to_radians().sin_cos();
            for (cx, cy) in [(-7.0, -4.25), (7.0, -4.25)] {
                lowest = lowest.min(y + cx * s + cy * c);
            }
        }
    }
    eprintln!("heavy: lowest body corner y = {lowest:.4} mm");
    assert!(
        lowest > -0.2,
        "a body corner went {lowest} mm into the wall"
    );
}

#[test]
fn gait_travel_is_converged_in_the_tolerances() {
    // Halving every tolerance changes the inchworm's travel per cycle by under 1 %.
    let base = run_gait_with("inchworm", 1, &[], "inchworm-tol-base");
    let tight = run_gait_with(
        "inchworm",
        1,
        &[
            "simulation.rtol=5e-6",
            "simulation.atol_angle_rad=5e-8",
            "simulation.atol_position_m=5e-10",
            "simulation.atol_rate_rad_s=5e-6",
            "simulation.atol_velocity_m_s=5e-8",
        ],
        "inchworm-tol-tight",
    );
    let (a, b) = (
        base.travel_per_cycle_mm()[0],
        tight.travel_per_cycle_mm()[0],
    );
    assert!((a - b).abs() < 0.01 * b.abs(), "{a} mm vs {b} mm");
}
