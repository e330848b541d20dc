//! Checks and verdicts. A check compares one quantity computed from a study's data
//! with what the paper says (a value, a direction, a bound) by a stated rule; a
//! study's verdict is "reproduced" when all its checks pass, otherwise "differs",
//! with each failing check saying by how much. No verdict is written by hand: every
//! one comes from a rule here applied to computed numbers.

use serde::Serialize;

/// One quantity set against the paper's claim.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    /// What is measured, e.g. "critical height, rigid ground".
    pub quantity: String,
    /// Our value, as a number (None for checks of a shape or an order).
    pub value: Option<f64>,
    /// Our value as shown in the report, with its unit.
    pub ours: String,
    /// What the paper says, as shown in the report.
    pub paper: String,
    /// The rule that decides, e.g. "within 0.01 mm".
    pub rule: String,
    /// Whether the rule holds.
    pub pass: bool,
    /// How far ours is from the paper, when it differs (computed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub differs_by: Option<String>,
    /// The reason for a difference, where we know it (from the study config).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// A value shown with five significant digits (at most six decimals), with its unit.
pub fn fmt(v: f64, unit: &str) -> String {
    let s = if !v.is_finite() {
        format!("{v}")
    } else if v == 0.0 {
        "0".to_string()
    } else {
        let mag = v.abs().log10().floor() as i32;
        let decimals = (4 - mag).clamp(0, 6) as usize;
        format!("{v:.decimals$}")
    };
    if unit.is_empty() {
        s
    } else {
        format!("{s} {unit}")
    }
}

impl Check {
    fn new(quantity: &str, value: Option<f64>, ours: String, paper: &str, rule: String) -> Check {
        Check {
            quantity: quantity.to_string(),
            value,
            ours,
            paper: paper.to_string(),
            rule,
            pass: false,
            differs_by: None,
            reason: None,
        }
    }

    /// `ours` within `tol` of the paper's `target` (same unit).
    pub fn within(quantity: &str, ours: f64, target: f64, tol: f64, unit: &str) -> Check {
        let mut c = Check::new(
            quantity,
            Some(ours),
            fmt(ours, unit),
            &fmt(target, unit),
            format!("within {}", fmt(tol, unit)),
        );
        let d = ours - target;
        c.pass = d.abs() <= tol;
        if !c.pass {
            let signed = if d > 0.0 {
                format!("+{}", fmt(d, unit))
            } else {
                fmt(d, unit)
            };
            c.differs_by = Some(if target != 0.0 {
                format!("{signed} ({:+.1} %)", 100.0 * d / target)
            } else {
                signed
            });
        }
        c
    }

    /// `ours` at most `max`; `paper` says what the paper claims in words.
    pub fn at_most(quantity: &str, ours: f64, max: f64, unit: &str, paper: &str) -> Check {
        let mut c = Check::new(
            quantity,
            Some(ours),
            fmt(ours, unit),
            paper,
            format!("at most {}", fmt(max, unit)),
        );
        c.pass = ours <= max;
        if !c.pass {
            c.differs_by = Some(if max > 0.0 {
                format!("{:.1}x the bound", ours / max)
            } else {
                format!("{} above the bound", fmt(ours - max, unit))
            });
        }
        c
    }

    /// `ours` at least `min`.
    pub fn at_least(quantity: &str, ours: f64, min: f64, unit: &str, paper: &str) -> Check {
        let mut c = Check::new(
            quantity,
            Some(ours),
            fmt(ours, unit),
            paper,
            format!("at least {}", fmt(min, unit)),
        );
        c.pass = ours >= min;
        if !c.pass {
            c.differs_by = Some(if min > 0.0 && ours > 0.0 {
                format!("{:.2}x the bound", ours / min)
            } else {
                format!("{} below the bound", fmt(min - ours, unit))
            });
        }
        c
    }

    /// `ours` inside `[lo, hi]`.
    pub fn between(quantity: &str, ours: f64, lo: f64, hi: f64, unit: &str, paper: &str) -> Check {
        let mut c = Check::new(
            quantity,
            Some(ours),
            fmt(ours, unit),
            paper,
            format!("between {} and {}", fmt(lo, unit), fmt(hi, unit)),
        );
        c.pass = (lo..=hi).contains(&ours);
        if !c.pass {
            let mid = 0.5 * (lo + hi);
            c.differs_by = Some(if mid != 0.0 && ours.is_finite() {
                format!("{:.2}x the middle of the range", ours / mid)
            } else {
                fmt(ours - mid, unit)
            });
        }
        c
    }

    /// A qualitative property (an order, a shape): `ours` describes what we found.
    pub fn holds(quantity: &str, pass: bool, ours: String, paper: &str, rule: &str) -> Check {
        let mut c = Check::new(quantity, None, ours, paper, rule.to_string());
        c.pass = pass;
        if !pass {
            c.differs_by = Some("the property does not hold".into());
        }
        c
    }
}

/// A study's verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Every check passes.
    Reproduced,
    /// At least one check fails.
    Differs,
}

impl Verdict {
    /// Reproduced when `checks` is non-empty and every check passes.
    pub fn of(checks: &[Check]) -> Verdict {
        if !checks.is_empty() && checks.iter().all(|c| c.pass) {
            Verdict::Reproduced
        } else {
            Verdict::Differs
        }
    }

    /// The word the report prints.
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Differs => "differs",
        }
    }
}

/// The fraction of consecutive steps of `ys` that move in the direction of `sign`
/// (+1 rising, -1 falling); steps within `flat` count as following.
pub fn monotone_fraction(ys: &[f64], sign: f64, flat: f64) -> f64 {
    if ys.len() < 2 {
        return 1.0;
    }
    let ok = ys
        .windows(2)
        .filter(|w| sign * (w[1] - w[0]) >= -flat)
        .count();
    ok as f64 / (ys.len() - 1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn within_passes_inside_and_says_by_how_much_outside() {
        let c = Check::within("h", 13.990, 13.99, 0.01, "mm");
        assert!(c.pass);
        let c = Check::within("h", 14.1, 13.99, 0.01, "mm");
        assert!(!c.pass);
        assert_eq!(c.differs_by.unwrap(), "+0.11000 mm (+0.8 %)");
    }

    #[test]
    fn a_study_without_checks_is_not_reproduced() {
        assert_eq!(Verdict::of(&[]), Verdict::Differs);
        let c = Check::at_most("x", 1.0, 2.0, "", "small");
        assert_eq!(Verdict::of(std::slice::from_ref(&c)), Verdict::Reproduced);
        let bad = Check::at_least("y", 0.0, 1.0, "mm", "forward");
        assert_eq!(Verdict::of(&[c, bad]), Verdict::Differs);
    }

    #[test]
    fn monotone_fraction_counts_steps() {
        assert_eq!(monotone_fraction(&[1.0, 2.0, 3.0], 1.0, 0.0), 1.0);
        assert_eq!(monotone_fraction(&[1.0, 2.0, 1.5], 1.0, 0.0), 0.5);
        assert_eq!(monotone_fraction(&[3.0, 2.0, 1.0], -1.0, 0.0), 1.0);
    }

    #[test]
    fn fmt_keeps_five_significant_digits() {
        assert_eq!(fmt(13.98953, "mm"), "13.990 mm");
        assert_eq!(fmt(0.267944, ""), "0.26794");
        assert_eq!(fmt(166.921, ""), "166.92");
    }
}
