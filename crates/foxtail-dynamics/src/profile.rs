//! Prescribed functions of time: positions, angles, forces and wall heights.
//!
//! Each profile gives its value and first and second time derivatives in closed
//! form, because a prescribed coordinate enters the equations of motion through
//! q_p(t), q_p_dot(t) and q_p_ddot(t). Values are in the unit of the field that holds
//! the profile (mm, deg, N); the caller scales.

use serde::{Deserialize, Serialize};

/// A scalar function of time t (s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Profile {
    /// A constant.
    Constant(f64),
    /// value + rate t.
    Linear {
        /// Value at t = 0.
        value: f64,
        /// Rate, per second.
        rate: f64,
    },
    /// offset + amplitude sin(2 pi t / period_s + phase_deg).
    Sine {
        /// Mean value.
        #[serde(default)]
        offset: f64,
        /// Amplitude.
        amplitude: f64,
        /// Period, s.
        period_s: f64,
        /// Phase, degrees.
        #[serde(default)]
        phase_deg: f64,
    },
    /// A smooth press-hold-release pulse, repeated every `period_s` (or once if
    /// `period_s` is absent): from `base` it rises to `peak` over `rise_s` (a
    /// C2 quintic smoothstep), holds for `hold_s`, falls back over `fall_s`, and rests
    /// at `base` until the period ends. Starts after `delay_s`.
    Pulse {
        /// Value at rest.
        #[serde(default)]
        base: f64,
        /// Value held at the top.
        peak: f64,
        /// Delay before the first pulse, s.
        #[serde(default)]
        delay_s: f64,
        /// Rise time, s.
        rise_s: f64,
        /// Hold time, s.
        #[serde(default)]
        hold_s: f64,
        /// Fall time, s.
        fall_s: f64,
        /// Repetition period, s (absent: a single pulse).
        #[serde(default)]
        period_s: Option<f64>,
    },
}

/// Value and derivatives of a profile at one time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ProfileValue {
    /// f(t).
    pub value: f64,
    /// df/dt.
    pub rate: f64,
    /// d2f/dt2.
    pub accel: f64,
}

/// Quintic smoothstep s(u) = 10u^3 - 15u^4 + 6u^5 and its first two derivatives in u.
fn smoothstep(u: f64) -> (f64, f64, f64) {
    if u <= 0.0 {
        (0.0, 0.0, 0.0)
    } else if u >= 1.0 {
        (1.0, 0.0, 0.0)
    } else {
        let u2 = u * u;
        (
            u2 * u * (10.0 - 15.0 * u + 6.0 * u2),
            30.0 * u2 * (1.0 - u) * (1.0 - u),
            60.0 * u * (1.0 - u) * (1.0 - 2.0 * u),
        )
    }
}

impl Profile {
    /// The same profile moved by `offset` (a wall moved, a pipe widened).
    pub fn shifted(&self, offset: f64) -> Profile {
        let mut p = self.clone();
        match &mut p {
            Profile::Constant(c) => *c += offset,
            Profile::Linear { value, .. } => *value += offset,
            Profile::Sine { offset: o, .. } => *o += offset,
            Profile::Pulse { base, peak, .. } => {
                *base += offset;
                *peak += offset;
            }
        }
        p
    }

    /// Evaluate at time `t_s`.
    pub fn eval(&self, t_s: f64) -> ProfileValue {
        match *self {
            Profile::Constant(v) => ProfileValue {
                value: v,
                rate: 0.0,
                accel: 0.0,
            },
            Profile::Linear { value, rate } => ProfileValue {
                value: value + rate * t_s,
                rate,
                accel: 0.0,
            },
            Profile::Sine {
                offset,
                amplitude,
                period_s,
                phase_deg,
            } => {
                let w = std::f64::consts::TAU / period_s;
                let arg = w * t_s + phase_deg.to_radians();
                ProfileValue {
                    value: offset + amplitude * arg.sin(),
                    rate: amplitude * w * arg.cos(),
                    accel: -amplitude * w * w * arg.sin(),
                }
            }
            Profile::Pulse {
                base,
                peak,
                delay_s,
                rise_s,
                hold_s,
                fall_s,
                period_s,
            } => {
                let mut tau = t_s - delay_s;
                if tau < 0.0 {
                    return ProfileValue {
                        value: base,
                        rate: 0.0,
                        accel: 0.0,
                    };
                }
                if let Some(p) = period_s {
                    tau = tau.rem_euclid(p);
                }
                let amp = peak - base;
                let (s, ds, dds, scale) = if tau < rise_s {
                    let (s, ds, dds) = smoothstep(tau / rise_s);
                    (s, ds / rise_s, dds / (rise_s * rise_s), 1.0)
                } else if tau < rise_s + hold_s {
                    (1.0, 0.0, 0.0, 1.0)
                } else if tau < rise_s + hold_s + fall_s {
                    let (s, ds, dds) = smoothstep((tau - rise_s - hold_s) / fall_s);
                    (1.0 - s, -ds / fall_s, -dds / (fall_s * fall_s), 1.0)
                } else {
                    (0.0, 0.0, 0.0, 1.0)
                };
                ProfileValue {
                    value: base + amp * s * scale,
                    rate: amp * ds,
                    accel: amp * dds,
                }
            }
        }
    }

    /// Check the parameters; `field` names the config field for the message.
    pub fn validate(&self, field: &str) -> Result<(), crate::DynamicsError> {
        let bad = |what: &str| crate::DynamicsError::InvalidConfig {
            field: field.to_string(),
            reason: what.to_string(),
        };
        let finite = |v: f64| v.is_finite();
        match *self {
            Profile::Constant(v) if !finite(v) => Err(bad("must be finite")),
            Profile::Linear { value, rate } if !finite(value) || !finite(rate) => {
                Err(bad("value and rate must be finite"))
            }
            Profile::Sine { period_s, .. } if !(period_s > 0.0) => Err(bad("period_s must be > 0")),
            Profile::Pulse {
                rise_s,
                fall_s,
                hold_s,
                delay_s,
                period_s,
                ..
            } => {
                if !(rise_s > 0.0 && fall_s > 0.0 && hold_s >= 0.0 && delay_s >= 0.0) {
                    return Err(bad(
                        "rise_s and fall_s must be > 0, hold_s and delay_s >= 0",
                    ));
                }
                if let Some(p) = period_s {
                    if !(p >= rise_s + hold_s + fall_s) {
                        return Err(bad("period_s must be at least rise_s + hold_s + fall_s"));
                    }
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        let profiles = [
            Profile::Linear {
                value: 1.0,
                rate: -2.0,
            },
            Profile::Sine {
                offset: 0.5,
                amplitude: 2.0,
                period_s: 0.7,
                phase_deg: 30.0,
            },
            Profile::Pulse {
                base: 0.1,
                peak: 1.0,
                delay_s: 0.1,
                rise_s: 0.3,
                hold_s: 0.2,
                fall_s: 0.4,
                period_s: Some(1.5),
            },
        ];
        for p in &profiles {
            for &t in &[0.05, 0.23, 0.51, 0.77, 0.95, 1.7] {
                let h = 1e-6;
                let (a, b, c) = (p.eval(t - h), p.eval(t), p.eval(t + h));
                assert!(
                    ((c.value - a.value) / (2.0 * h) - b.rate).abs() < 1e-5 * (1.0 + b.rate.abs()),
                    "{p:?} t={t}"
                );
                assert!(
                    ((c.rate - a.rate) / (2.0 * h) - b.accel).abs() < 1e-4 * (1.0 + b.accel.abs()),
                    "{p:?} t={t}"
                );
            }
        }
    }

    #[test]
    fn pulse_is_continuous_and_periodic() {
        let p = Profile::Pulse {
            base: 0.0,
            peak: 2.0,
            delay_s: 0.0,
            rise_s: 0.5,
            hold_s: 0.5,
            fall_s: 0.5,
            period_s: Some(2.0),
        };
        assert_eq!(p.eval(0.75).value, 2.0);
        assert!((p.eval(0.3).value - p.eval(2.3).value).abs() < 1e-12);
        assert_eq!(p.eval(1.9).value, 0.0);
    }
}
