//! The study configs in `configs/paper/`, one file per figure or group of figures.
//! Each names the paper's claim in one sentence and the numbers its check uses (the
//! paper's value, the tolerance that counts as agreement); unknown fields are
//! rejected and every value is validated at load, naming the field.

use std::path::Path;

use serde::Deserialize;

use crate::PaperError;

/// One study: a figure (or a group) of the paper.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyConfig {
    /// Identifier used by `--only` and as the output folder, e.g. `fig08`.
    pub id: String,
    /// The paper's figure numbers this study regenerates.
    pub figures: Vec<u32>,
    /// Title.
    pub title: String,
    /// The paper's claim, in one sentence.
    pub claim: String,
    /// Why ours differs, where we know it; attached to every failing check.
    #[serde(default)]
    pub reason_if_differs: Option<String>,
    /// The computation.
    pub study: StudyKind,
}

/// The computations, by kind.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum StudyKind {
    /// Figure 6: linkage-spring against cantilever deflection.
    Cantilever(CantileverStudy),
    /// Figure 8: forces and FR against body height.
    HeightSweep(HeightSweepStudy),
    /// Figure 9: FR against link count.
    LinkCount(LinkCountStudy),
    /// Figures 10, 11: FR against one parameter at a time.
    ParamSweeps(ParamSweepsStudy),
    /// The rigid- and compliant-ground landmarks side by side.
    Landmarks(LandmarksStudy),
    /// Figures 12 to 14: a backward drag.
    Drag(DragStudy),
    /// Figures 15 to 17: press and release.
    PressRelease(PressReleaseStudy),
    /// Figure 18: press depth against body travel.
    PressDepth(PressDepthStudy),
    /// Figure 19: bristle count.
    BristleCount(BristleCountStudy),
    /// Section 4: the robots.
    Gait(GaitStudy),
}

/// Figure 6.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CantileverStudy {
    /// Link counts compared.
    pub link_counts: Vec<usize>,
    /// The tip load, as the beam's tip deflection over its length (small: linear theory).
    pub tip_deflection_over_length: f64,
    /// Relative tolerance on the tip deflection against P L^3 / (3 E I).
    pub tip_tolerance_rel: f64,
}

/// Figure 8.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeightSweepStudy {
    /// First body height, mm.
    pub from_mm: f64,
    /// Last body height, mm.
    pub to_mm: f64,
    /// Number of heights.
    pub steps: usize,
    /// The paper's critical height, mm (figure 8: 13.99 mm).
    pub paper_critical_height_mm: f64,
    /// Agreement tolerance on the critical height, mm.
    pub critical_tolerance_mm: f64,
    /// The normal force that defines the reference height, N (0.001).
    pub reference_force_n: f64,
    /// The paper's reference height, mm ("about 14.5").
    pub paper_reference_height_mm: f64,
    /// Agreement tolerance on the reference height, mm.
    pub reference_tolerance_mm: f64,
    /// Least ratio of the backward normal force just below the critical height to
    /// just above it (the abrupt change the paper attributes to buckling).
    pub min_normal_jump: f64,
}

/// Figure 9.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkCountStudy {
    /// Largest link count (from 1).
    pub max_links: usize,
    /// Reference normal forces of the cases, N (paper: 0.001 buckling, 0.045 not).
    pub reference_forces_n: Vec<f64>,
    /// FR is "nearly constant" from this link count on.
    pub flat_from: usize,
    /// Largest relative deviation from the last link count's FR that counts as flat.
    pub flatness_limit: f64,
}

/// One parameter sweep of figures 10 and 11.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamSweep {
    /// Parameter: length_mm, stiffness_ratio, theta_ref_deg or mu_k.
    pub param: String,
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values.
    pub steps: usize,
    /// The paper's trend of FR along the parameter: `rising` or `falling`
    /// (checked as the fraction of steps that follow it), if it states one.
    #[serde(default)]
    pub fr_trend: Option<String>,
    /// Least fraction of steps that follow the trend.
    #[serde(default = "default_trend_fraction")]
    pub min_trend_fraction: f64,
    /// Where the backward path changes branch, by the paper's formula:
    /// `atan_mu_k` (critical angle, deg) or `tan_theta_ref` (critical mu_k).
    #[serde(default)]
    pub critical: Option<String>,
    /// Agreement tolerance on the critical value, in the parameter's unit.
    #[serde(default)]
    pub critical_tolerance: f64,
}

fn default_trend_fraction() -> f64 {
    0.8
}

/// Figures 10 and 11.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamSweepsStudy {
    /// Reference normal force that sets each point's height, N.
    pub reference_force_n: f64,
    /// The sweeps, one panel pair each.
    pub sweeps: Vec<ParamSweep>,
}

/// The landmarks table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LandmarksStudy {
    /// Reference normal force, N.
    pub reference_force_n: f64,
    /// Bracket of the critical height, mm.
    pub height_bracket_mm: [f64; 2],
    /// Bracket of the critical reference angle, deg.
    pub theta_bracket_deg: [f64; 2],
    /// Bracket of the critical friction coefficient.
    pub mu_bracket: [f64; 2],
    /// The paper's critical height, mm, and its tolerance.
    pub paper_critical_height_mm: f64,
    /// Tolerance, mm.
    pub critical_tolerance_mm: f64,
    /// Tolerance on the critical angle, deg.
    pub angle_tolerance_deg: f64,
    /// Tolerance on the critical mu_k.
    pub mu_tolerance: f64,
}

/// A backward drag (figures 12 to 14).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DragStudy {
    /// Scenario file.
    pub scenario: String,
    /// The branch the bristle slides on: `buckled` or `unbuckled`.
    pub sliding_branch: String,
    /// The paper shows an S shape snapping to a C before sliding.
    #[serde(default)]
    pub s_to_c_snap: bool,
    /// Relative tolerance of the sliding normal force against the statics.
    pub normal_force_tolerance_rel: f64,
    /// The tip stays within this of its start until the bristle has folded, mm
    /// (figure 12: "the bristle end remains stationary until complete buckling").
    #[serde(default)]
    pub tip_still_mm: Option<f64>,
}

/// Figures 15 to 17.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressReleaseStudy {
    /// The graded (13/15/17 mm) scenario.
    pub scenario: String,
    /// Controls the paper says barely move: identical bristles, a single bristle.
    pub controls: Vec<String>,
    /// Largest control travel as a fraction of the graded travel ("minimal").
    pub control_max_fraction: f64,
    /// Frames of the strip (figure 15): (time s, caption).
    pub strip: Vec<(f64, String)>,
}

/// Figure 18.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressDepthStudy {
    /// The single-bristle scenario.
    pub scenario: String,
    /// Bristle lengths, mm.
    pub lengths_mm: Vec<f64>,
    /// Peak pressing forces, N (negative presses down).
    pub peak_forces_n: Vec<f64>,
    /// Simulated time per run, s.
    pub duration_s: f64,
    /// The body starts with the tip this far above the ground, mm.
    pub start_gap_mm: f64,
    /// Distance from the body centre to the bristle root, mm.
    pub root_offset_mm: f64,
    /// The curve is "nonlinear" when its largest and smallest chord slopes differ
    /// by at least this factor.
    pub min_slope_ratio: f64,
    /// The bristle length of the illustration (figure 18a: that bristle at the
    /// deepest point of each press), mm; one of `lengths_mm`. Default: the middle one.
    #[serde(default)]
    pub strip_length_mm: Option<f64>,
}

impl PressDepthStudy {
    /// Index into `lengths_mm` of the illustrated bristle.
    pub fn strip_length_index(&self) -> Option<usize> {
        match self.strip_length_mm {
            Some(l) => self.lengths_mm.iter().position(|&x| x == l),
            None => (!self.lengths_mm.is_empty()).then_some(self.lengths_mm.len() / 2),
        }
    }
}

/// Figure 19.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BristleCountStudy {
    /// Scenario files with 1, 2, ... bristles.
    pub scenarios: Vec<String>,
    /// Simulated time per run, s.
    pub duration_s: f64,
    /// Largest single-bristle travel as a fraction of the largest count's ("no forward motion").
    pub single_max_fraction: f64,
}

/// One run of a gait study.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitRun {
    /// Label used by the checks.
    pub label: String,
    /// Scenario file.
    pub scenario: String,
}

/// A check of a gait study.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "check", rename_all = "snake_case", deny_unknown_fields)]
pub enum GaitCheck {
    /// The steady travel per cycle (mean over the cycles after the first) of `run`
    /// is at least `min_mm`.
    Travels {
        /// Run label.
        run: String,
        /// Least steady travel per cycle, mm.
        min_mm: f64,
        /// The paper's words.
        paper: String,
    },
    /// |steady travel of `run`| / steady travel of `reference` within [lo, hi].
    TravelRatio {
        /// Run label.
        run: String,
        /// Reference run label.
        reference: String,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
        /// The paper's words.
        paper: String,
    },
    /// Over `[from_s, to_s]`, the x of `what` (`body`, a segment name, or
    /// `tip:<bristle>`) moves as `expect`: `advances` (by at least `threshold_mm`),
    /// `holds` (within it) or `retreats`.
    Window {
        /// Run label.
        run: String,
        /// What moves.
        what: String,
        /// Window start, s.
        from_s: f64,
        /// Window end, s.
        to_s: f64,
        /// advances, holds or retreats.
        expect: String,
        /// Threshold, mm.
        threshold_mm: f64,
        /// The paper's words.
        paper: String,
    },
    /// The body's retreat over `[t1, t2]` as a fraction of its advance over
    /// `[t0, t1]` (in steady cycle `cycle`, windows relative to its start) is at
    /// most `max_fraction` ("slightly retreats").
    RetreatFraction {
        /// Run label.
        run: String,
        /// Cycle index (0 = first).
        cycle: usize,
        /// Window boundaries within the cycle, s.
        t0_s: f64,
        /// Boundary.
        t1_s: f64,
        /// Boundary.
        t2_s: f64,
        /// Largest fraction.
        max_fraction: f64,
        /// The paper's words.
        paper: String,
    },
    /// The largest backward excursion of the body within any steady cycle, as a
    /// fraction of the steady travel per cycle, is at most `max_fraction`
    /// ("continuously advances").
    Continuous {
        /// Run label.
        run: String,
        /// Largest fraction.
        max_fraction: f64,
        /// The paper's words.
        paper: String,
    },
    /// The time-mean tip friction of group `group` (of `study.friction_groups`)
    /// over `[from_s, to_s]` has the sign `expect` (`positive` or `negative`) with
    /// a magnitude of at least `min_abs_n` (figure 31: which bristles hold).
    FrictionSign {
        /// Run label.
        run: String,
        /// Group label.
        group: String,
        /// Window start, s.
        from_s: f64,
        /// Window end, s.
        to_s: f64,
        /// positive or negative.
        expect: String,
        /// Least magnitude of the mean, N.
        min_abs_n: f64,
        /// The paper's words.
        paper: String,
    },
    /// Over the steady cycles (after the first), the correlation coefficient of
    /// the tip friction of groups `a` and `b` is at most `max_correlation` (figure
    /// 34: one rises as the other falls).
    FrictionCorrelation {
        /// Run label.
        run: String,
        /// Group label.
        a: String,
        /// Group label.
        b: String,
        /// Largest correlation coefficient.
        max_correlation: f64,
        /// The paper's words.
        paper: String,
    },
    /// Over the steady cycles, the tip friction of group `group` changes sign at
    /// least `min_per_cycle` times per cycle on average (a change counts once the
    /// force passes a tenth of its steady peak magnitude on the other side;
    /// figure 34: it alternately increases and decreases).
    FrictionSignChanges {
        /// Run label.
        run: String,
        /// Group label.
        group: String,
        /// Least mean number of sign changes per steady cycle.
        min_per_cycle: f64,
        /// The paper's words.
        paper: String,
    },
}

/// Tip friction summed over groups of bristles (figures 31 and 34 group the
/// bristles by index along the body, upper and lower together).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionGroups {
    /// The paper's figure number.
    pub figure: u32,
    /// The run label the figure draws.
    pub run: String,
    /// The groups.
    pub groups: Vec<FrictionGroup>,
}

/// One group of bristles.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionGroup {
    /// Label, e.g. "bristles 7, 8".
    pub label: String,
    /// Bristle names, as the scenario names them (e.g. `L7`, `U7`).
    pub bristles: Vec<String>,
}

/// A section 4 robot study.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitStudy {
    /// The runs.
    pub runs: Vec<GaitRun>,
    /// The checks.
    pub checks: Vec<GaitCheck>,
    /// An optional strip of frames: the run label and (time s, caption) frames.
    #[serde(default)]
    pub strip: Option<GaitStrip>,
    /// Tip friction grouped by bristle index (figures 31, 34), drawn and checked.
    #[serde(default)]
    pub friction_groups: Option<FrictionGroups>,
    /// Run every scenario a second time with these `--set` overrides and report its
    /// steady travel beside (no checks use it): the contact law a result replaced.
    #[serde(default)]
    pub compare_law: Option<CompareLaw>,
}

/// A second contact law every run of a gait study is repeated with.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompareLaw {
    /// What the law is, for the tables (e.g. "0.1 mm/s, corners rounded 20 %").
    pub label: String,
    /// The `--set` overrides that select it.
    pub sets: Vec<String>,
}

/// Frames of a strip.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitStrip {
    /// The paper's figure number of the illustration.
    pub figure: u32,
    /// Run label.
    pub run: String,
    /// (time s, caption).
    pub frames: Vec<(f64, String)>,
}

fn bad(path: &str, message: String) -> PaperError {
    PaperError::Config {
        path: path.to_string(),
        message,
    }
}

impl StudyConfig {
    /// Parse and validate one config.
    pub fn from_json(text: &str, path: &str) -> Result<StudyConfig, PaperError> {
        let cfg: StudyConfig =
            serde_json::from_str(text).map_err(|e| bad(path, format!("invalid config: {e}")))?;
        cfg.validate(path)?;
        Ok(cfg)
    }

    /// Load every `*.json` in `dir`, sorted by id; ids must be unique.
    pub fn load_dir(dir: &Path) -> Result<Vec<StudyConfig>, PaperError> {
        let read_err = |e: std::io::Error| PaperError::Read {
            path: dir.display().to_string(),
            message: e.to_string(),
        };
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .map_err(read_err)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        files.sort();
        let mut out: Vec<StudyConfig> = Vec::new();
        for f in files {
            let text = std::fs::read_to_string(&f).map_err(|e| PaperError::Read {
                path: f.display().to_string(),
                message: e.to_string(),
            })?;
            let cfg = StudyConfig::from_json(&text, &f.display().to_string())?;
            if out.iter().any(|c| c.id == cfg.id) {
                return Err(bad(
                    &f.display().to_string(),
                    format!(
                        "id `{}` is used by another study; ids must be unique",
                        cfg.id
                    ),
                ));
            }
            out.push(cfg);
        }
        out.sort_by(|a, b| a.id.cmp(&b.id));
        Ok(out)
    }

    fn validate(&self, path: &str) -> Result<(), PaperError> {
        let err = |field: &str, why: &str| Err(bad(path, format!("`{field}` {why}")));
        if self.id.is_empty()
            || !self
                .id
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return err("id", "must be a non-empty name of letters, digits, - and _");
        }
        let positive = |v: f64| v.is_finite() && v > 0.0;
        match &self.study {
            StudyKind::Cantilever(s) => {
                if s.link_counts.is_empty() || s.link_counts.contains(&0) {
                    return err("study.link_counts", "must list link counts of at least 1");
                }
                if !positive(s.tip_deflection_over_length) || !positive(s.tip_tolerance_rel) {
                    return err(
                        "study.tip_deflection_over_length",
                        "and `tip_tolerance_rel` must be positive",
                    );
                }
            }
            StudyKind::HeightSweep(s) => {
                if s.steps < 2 || !(s.from_mm < s.to_mm) {
                    return err(
                        "study.steps",
                        "must be at least 2, with from_mm below to_mm",
                    );
                }
            }
            StudyKind::LinkCount(s) => {
                if s.max_links < 2 || s.flat_from == 0 || s.flat_from > s.max_links {
                    return err(
                        "study.flat_from",
                        "must lie between 1 and max_links (at least 2)",
                    );
                }
                if s.reference_forces_n.iter().any(|f| !positive(*f)) {
                    return err("study.reference_forces_n", "must be positive forces, N");
                }
            }
            StudyKind::ParamSweeps(s) => {
                for (i, sw) in s.sweeps.iter().enumerate() {
                    if foxtail_statics::sweep::SweepParam::parse(&sw.param).is_none()
                        || sw.param == "height_mm"
                        || sw.param == "n_links"
                    {
                        return err(
                            &format!("study.sweeps[{i}].param"),
                            "must be length_mm, stiffness_ratio, theta_ref_deg or mu_k",
                        );
                    }
                    if sw.steps < 2 {
                        return err(&format!("study.sweeps[{i}].steps"), "must be at least 2");
                    }
                    if let Some(t) = &sw.fr_trend {
                        if t != "rising" && t != "falling" {
                            return err(
                                &format!("study.sweeps[{i}].fr_trend"),
                                "must be rising or falling",
                            );
                        }
                    }
                    if let Some(c) = &sw.critical {
                        if c != "atan_mu_k" && c != "tan_theta_ref" {
                            return err(
                                &format!("study.sweeps[{i}].critical"),
                                "must be atan_mu_k or tan_theta_ref",
                            );
                        }
                    }
                }
            }
            StudyKind::Drag(s) => {
                if s.sliding_branch != "buckled" && s.sliding_branch != "unbuckled" {
                    return err("study.sliding_branch", "must be buckled or unbuckled");
                }
            }
            StudyKind::PressDepth(s) => {
                if s.lengths_mm.iter().any(|l| !positive(*l)) || s.peak_forces_n.len() < 3 {
                    return err(
                        "study.peak_forces_n",
                        "needs at least 3 forces (a curve), and lengths must be positive",
                    );
                }
                if s.strip_length_index().is_none() {
                    return err("study.strip_length_mm", "must be one of `lengths_mm`");
                }
            }
            StudyKind::BristleCount(s) => {
                if s.scenarios.len() < 3 {
                    return err("study.scenarios", "needs at least 3 bristle counts");
                }
            }
            StudyKind::Gait(s) => {
                let known = |l: &str| s.runs.iter().any(|r| r.label == l);
                for c in &s.checks {
                    let runs: Vec<&str> = match c {
                        GaitCheck::Travels { run, .. }
                        | GaitCheck::Window { run, .. }
                        | GaitCheck::RetreatFraction { run, .. }
                        | GaitCheck::Continuous { run, .. }
                        | GaitCheck::FrictionSign { run, .. }
                        | GaitCheck::FrictionCorrelation { run, .. }
                        | GaitCheck::FrictionSignChanges { run, .. } => vec![run],
                        GaitCheck::TravelRatio { run, reference, .. } => vec![run, reference],
                    };
                    for r in runs {
                        if !known(r) {
                            return err(
                                "study.checks",
                                &format!("name run `{r}`, which `study.runs` does not list"),
                            );
                        }
                    }
                    let groups: Vec<&str> = match c {
                        GaitCheck::FrictionSign { group, .. }
                        | GaitCheck::FrictionSignChanges { group, .. } => vec![group],
                        GaitCheck::FrictionCorrelation { a, b, .. } => vec![a, b],
                        _ => vec![],
                    };
                    for g in groups {
                        let defined = s
                            .friction_groups
                            .as_ref()
                            .is_some_and(|fg| fg.groups.iter().any(|x| x.label == g));
                        if !defined {
                            return err(
                                "study.checks",
                                &format!(
                                    "name friction group `{g}`, which `study.friction_groups` \
                                     does not define"
                                ),
                            );
                        }
                    }
                    if let GaitCheck::FrictionSign { expect, .. } = c {
                        if expect != "positive" && expect != "negative" {
                            return err(
                                "study.checks[].expect",
                                "must be positive or negative (friction_sign)",
                            );
                        }
                    }
                    if let GaitCheck::Window { expect, .. } = c {
                        if !["advances", "holds", "retreats"].contains(&expect.as_str()) {
                            return err(
                                "study.checks[].expect",
                                "must be advances, holds or retreats",
                            );
                        }
                    }
                }
                if let Some(c) = &s.compare_law {
                    if c.sets.is_empty() {
                        return err("study.compare_law.sets", "must list at least one override");
                    }
                }
                if let Some(st) = &s.strip {
                    if !known(&st.run) {
                        return err("study.strip.run", "must name one of `study.runs`");
                    }
                }
                if let Some(fg) = &s.friction_groups {
                    if !known(&fg.run) {
                        return err("study.friction_groups.run", "must name one of `study.runs`");
                    }
                    if fg.groups.is_empty() || fg.groups.iter().any(|g| g.bristles.is_empty()) {
                        return err(
                            "study.friction_groups.groups",
                            "must list groups of at least one bristle each",
                        );
                    }
                }
            }
            StudyKind::Landmarks(_) | StudyKind::PressRelease(_) => {}
        }
        Ok(())
    }

    /// How many units of work the study reports through `tick` (for one overall
    /// progress bar): sweep points and simulations.
    pub fn work_units(&self) -> u64 {
        (match &self.study {
            StudyKind::Cantilever(s) => s.link_counts.len(),
            StudyKind::HeightSweep(s) => 2 * s.steps,
            StudyKind::LinkCount(s) => s.max_links * s.reference_forces_n.len(),
            StudyKind::ParamSweeps(s) => s.sweeps.iter().map(|w| w.steps).sum(),
            StudyKind::Landmarks(_) => 2,
            StudyKind::Drag(_) => 1,
            StudyKind::PressRelease(s) => 1 + s.controls.len(),
            StudyKind::PressDepth(s) => s.lengths_mm.len() * s.peak_forces_n.len(),
            StudyKind::BristleCount(s) => s.scenarios.len(),
            StudyKind::Gait(s) => s.runs.len() * (1 + usize::from(s.compare_law.is_some())),
        }) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fig(name: &str) -> String {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/paper");
        std::fs::read_to_string(root.join(name)).expect("bundled config")
    }

    #[test]
    fn the_bundled_friction_group_configs_load() {
        for f in ["fig30-phase-difference.json", "fig33-carangiform.json"] {
            let cfg = StudyConfig::from_json(&fig(f), f).expect(f);
            let StudyKind::Gait(g) = cfg.study else {
                panic!("{f}: not a gait study")
            };
            assert!(g.friction_groups.is_some(), "{f}");
        }
    }

    #[test]
    fn a_check_naming_an_undefined_friction_group_names_the_field() {
        let text = fig("fig30-phase-difference.json").replacen(
            "\"group\": \"bristles 7, 8\"",
            "\"group\": \"bristles 9\"",
            1,
        );
        let e = StudyConfig::from_json(&text, "x.json").expect_err("undefined group");
        let msg = e.to_string();
        assert!(
            msg.contains("bristles 9") && msg.contains("study.checks"),
            "{msg}"
        );
        let text = fig("fig30-phase-difference.json").replacen(
            "\"expect\": \"positive\"",
            "\"expect\": \"up\"",
            1,
        );
        let msg = StudyConfig::from_json(&text, "x.json")
            .expect_err("bad expect")
            .to_string();
        assert!(msg.contains("expect"), "{msg}");
    }

    #[test]
    fn the_press_depth_strip_length_must_be_a_studied_length() {
        let text = fig("fig18-press-depth.json")
            .replace("\"strip_length_mm\": 15.0", "\"strip_length_mm\": 16.0");
        let msg = StudyConfig::from_json(&text, "x.json")
            .expect_err("16 mm is not studied")
            .to_string();
        assert!(msg.contains("strip_length_mm"), "{msg}");
    }
}
