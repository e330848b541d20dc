//! Wall contact at a bristle tip: the linear Kelvin-Voigt normal force (paper eq. 1)
//! and the regularised Coulomb friction (paper eq. 2), as pure functions.
//!
//! Both are written for a penetration `d` (positive into the wall) and a tangential
//! slip velocity `v` of the tip relative to the wall, so the same functions serve the
//! lower wall (d = y_G - y_E) and the upper wall (d = y_E - H).

use crate::error::{non_negative, positive, ModelError};

/// Parameters of the ground (or pipe-wall) contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw {
    /// Contact stiffness K_G, N/m. Table 1: 1e4.
    pub stiffness_n_per_m: f64,
    /// Contact damping B_G, N s/m. Table 1: 75.
    pub damping_n_s_per_m: f64,
    /// Coulomb coefficient mu_k (static = kinetic), dimensionless. Table 1: 0.4.
    pub mu_k: f64,
    /// Characteristic velocity gamma of the friction regularisation, m/s. Table 1: 1e-6.
    pub characteristic_velocity_m_s: f64,
    /// Half-width e of the rounding of sat's corners at |v| = gamma, as a fraction of
    /// gamma (0 = the exact clamp of eq. 2, the default; MODEL.md choice). With e > 0
    /// the law is C1: quadratic blends on 1 - e < |s| < 1 + e. See [`rounded_saturate`].
    pub corner_rounding: f64,
    /// Penetration over which the damping term fades in, m (0 = eq. 1 exactly, the
    /// default). Eq. 1 switches B_G d_dot on at full strength the instant a moving tip
    /// touches (d = 0+, N jumps to B_G d_dot); with `delta > 0` the damping is scaled by
    /// min(1, d / delta), so N is continuous at touch-down. See
    /// [`Self::with_damping_onset`].
    pub damping_onset_m: f64,
}

impl Default for ContactLaw {
    fn default() -> Self {
        ContactLaw {
            stiffness_n_per_m: 1.0e4,
            damping_n_s_per_m: 75.0,
            mu_k: 0.4,
            characteristic_velocity_m_s: 1.0e-6,
            corner_rounding: 0.0,
            damping_onset_m: 0.0,
        }
    }
}

impl ContactLaw {
    /// Build a contact law, rejecting non-physical values.
    pub fn new(
        stiffness_n_per_m: f64,
        damping_n_s_per_m: f64,
        mu_k: f64,
        characteristic_velocity_m_s: f64,
    ) -> Result<Self, ModelError> {
        let law = ContactLaw {
            stiffness_n_per_m: positive("contact.ground_stiffness_n_per_m", stiffness_n_per_m)?,
            damping_n_s_per_m: non_negative("contact.ground_damping_n_s_per_m", damping_n_s_per_m)?,
            mu_k: non_negative("contact.mu_k", mu_k)?,
            characteristic_velocity_m_s: positive(
                "contact.characteristic_velocity_mm_s",
                characteristic_velocity_m_s,
            )?,
            corner_rounding: 0.0,
            damping_onset_m: 0.0,
        };
        if law.mu_k > 10.0 {
            return Err(ModelError::out_of_range(
                "contact.mu_k",
                mu_k,
                "must be between 0 and 10 (a Coulomb coefficient)",
            ));
        }
        Ok(law)
    }

    /// Normal force N, N, for penetration `d_m` (m) and penetration rate `d_rate_m_s`
    /// (m/s): N = K_G d + B_G d_dot for d > 0, else 0 (eq. 1), clamped at N >= 0 so a
    /// wall never pulls (MODEL.md choice).
    #[inline]
    pub fn normal_force_n(&self, d_m: f64, d_rate_m_s: f64) -> f64 {
        if d_m > 0.0 {
            let damping = self.damping_n_s_per_m * self.damping_fade(d_m);
            (self.stiffness_n_per_m * d_m + damping * d_rate_m_s).max(0.0)
        } else {
            0.0
        }
    }

    /// Partial derivatives (dN/dd, dN/dd_rate) of [`Self::normal_force_n`], for Jacobians.
    #[inline]
    pub fn normal_force_partials(&self, d_m: f64, d_rate_m_s: f64) -> (f64, f64) {
        let fade = self.damping_fade(d_m);
        let b = self.damping_n_s_per_m;
        if d_m > 0.0 && self.stiffness_n_per_m * d_m + b * fade * d_rate_m_s > 0.0 {
            let dfade = if d_m < self.damping_onset_m {
                1.0 / self.damping_onset_m
            } else {
                0.0
            };
            (self.stiffness_n_per_m + b * dfade * d_rate_m_s, b * fade)
        } else {
            (0.0, 0.0)
        }
    }

    /// The damping's fade-in factor clamp(d / delta, 0, 1) (1 when delta = 0).
    #[inline]
    fn damping_fade(&self, d_m: f64) -> f64 {
        if self.damping_onset_m > 0.0 && d_m < self.damping_onset_m {
            // 0 out of the wall (only a pressing piece extended past d = 0 asks)
            d_m.max(0.0) / self.damping_onset_m
        } else {
            1.0
        }
    }

    /// The same law with the damping faded in over the first `delta_m` of penetration
    /// (0 <= delta); rejects negative or non-finite values.
    pub fn with_damping_onset(mut self, delta_m: f64) -> Result<Self, ModelError> {
        // the config's field is in mm: name and show the value that way
        self.damping_onset_m =
            non_negative("contact.damping_onset_mm", delta_m * 1e3).map(|_| delta_m)?;
        Ok(self)
    }

    /// Elastic normal force only (no rate term): the static contact law K_G max(d, 0).
    #[inline]
    pub fn static_normal_force_n(&self, d_m: f64) -> f64 {
        self.stiffness_n_per_m * d_m.max(0.0)
    }

    /// Slope of [`Self::static_normal_force_n`], N/m: K_G inside the wall, 0 outside.
    #[inline]
    pub fn static_stiffness_n_per_m(&self, d_m: f64) -> f64 {
        if d_m > 0.0 {
            self.stiffness_n_per_m
        } else {
            0.0
        }
    }

    /// Energy stored in eq. 1's contact spring at penetration `d_m`, J: K_G/2 max(d, 0)^2,
    /// the potential of [`Self::static_normal_force_n`] (the damper stores none).
    #[inline]
    pub fn elastic_energy_j(&self, d_m: f64) -> f64 {
        0.5 * self.stiffness_n_per_m * d_m.max(0.0).powi(2)
    }

    /// Friction force along the wall on the tip, N, for slip velocity `v_m_s` of the
    /// tip relative to the wall and normal force `normal_n` (eq. 2):
    /// F_R = -mu_k N sat(v / gamma), sat(s) = clamp(s, -1, 1).
    #[inline]
    pub fn friction_force_n(&self, normal_n: f64, v_m_s: f64) -> f64 {
        let s = v_m_s / self.characteristic_velocity_m_s;
        -self.mu_k * normal_n * rounded_saturate(s, self.corner_rounding).0
    }

    /// The same law with its corners rounded over a half-width `e` (fraction of gamma,
    /// 0 <= e < 1); rejects values out of range.
    pub fn with_corner_rounding(mut self, e: f64) -> Result<Self, ModelError> {
        if !(e.is_finite() && (0.0..1.0).contains(&e)) {
            return Err(ModelError::out_of_range(
                "contact.friction_corner_rounding",
                e,
                "must be in [0, 1) (a fraction of the characteristic velocity)",
            ));
        }
        self.corner_rounding = e;
        Ok(self)
    }

    /// Partial derivatives (dF/dN, dF/dv) of [`Self::friction_force_n`].
    #[inline]
    pub fn friction_force_partials(&self, normal_n: f64, v_m_s: f64) -> (f64, f64) {
        let s = v_m_s / self.characteristic_velocity_m_s;
        let (f, df) = rounded_saturate(s, self.corner_rounding);
        (
            -self.mu_k * f,
            -self.mu_k * normal_n * df / self.characteristic_velocity_m_s,
        )
    }

    /// Penetration a contact force `normal_n` needs on the elastic contact: N / K_G.
    #[inline]
    pub fn penetration_for_force_m(&self, normal_n: f64) -> f64 {
        normal_n / self.stiffness_n_per_m
    }
}

/// Which smooth piece of eq. 1 a contact point is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NormalMode {
    /// Clear of the wall (d <= 0): N = 0.
    #[default]
    Clear,
    /// In the wall but separating faster than the spring pushes (d > 0 and
    /// K_G d + B_G d_dot <= 0): the clamp holds N = 0 (a wall never pulls).
    Clamped,
    /// Pressing: N = K_G d + B_G d_dot > 0 (eq. 1).
    Pressing,
}

/// Which smooth piece of eq. 2's sat a pressing contact point is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FrictionMode {
    /// |v| < gamma: sat(v / gamma) = v / gamma, the tip held by a stiff linear damper.
    #[default]
    Stick,
    /// v >= gamma: sat = 1, the full Coulomb force against forward slip.
    SlipForward,
    /// v <= -gamma: sat = -1.
    SlipBackward,
    /// The corners are rounded ([`ContactLaw::corner_rounding`] > 0): one C1 piece, no
    /// friction switching.
    Rounded,
    /// Riding a corner: eq. 2 across its kink, for a point whose slip speed hovers at
    /// |v| = gamma (a tip loaded at the friction limit creeps there and its ripple
    /// would cross the corner many times a microsecond); the kink is rounded over the
    /// integrator's kink band ([`ContactLaw::forces_in_mode_banded`]), which departs
    /// from eq. 2 by a quarter of what the band already allows. Never chosen by
    /// [`ContactLaw::classify`]; the integrator's caller sets it on a point that
    /// chatters, and the point leaves it once |v| is `CORNER_ZONE` away from gamma.
    Corner,
}

/// Half-width of the zone about |v| = gamma a [`FrictionMode::Corner`] point stays in,
/// in units of gamma: it leaves once stuck below 0.5 gamma or sliding above 1.5 gamma.
pub const CORNER_ZONE: f64 = 0.5;

/// The smooth piece of eq. 1 and eq. 2 a contact point is on. Held fixed over an
/// integrator step, it makes the contact force a smooth function of the state (each
/// piece extended beyond its region by the same formula), so no step straddles a kink
/// or a jump; switching functions ([`ContactLaw::switching`]) tell where the piece
/// stops being the law. The physics is eq. 1 and eq. 2 exactly: wherever the mode is
/// the one [`ContactLaw::classify`] gives, [`ContactLaw::forces_in_mode`] equals
/// [`ContactLaw::normal_force_n`] and [`ContactLaw::friction_force_n`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ContactMode {
    /// The normal force's piece.
    pub normal: NormalMode,
    /// The friction's piece (meaningful only while pressing).
    pub friction: FrictionMode,
}

/// Number of switching functions of one contact point ([`ContactLaw::switching`]).
pub const SWITCHING_PER_POINT: usize = 3;

impl ContactLaw {
    /// The elastic plus damping term of eq. 1 before the clamp, N (with the optional
    /// damping onset).
    #[inline]
    fn spring_damper_n(&self, d_m: f64, d_rate_m_s: f64) -> f64 {
        self.stiffness_n_per_m * d_m + self.damping_n_s_per_m * self.damping_fade(d_m) * d_rate_m_s
    }

    /// The mode the law is in at penetration `d_m`, penetration rate `d_rate_m_s` and
    /// slip velocity `v_m_s`.
    pub fn classify(&self, d_m: f64, d_rate_m_s: f64, v_m_s: f64) -> ContactMode {
        let normal = if d_m <= 0.0 {
            NormalMode::Clear
        } else if self.spring_damper_n(d_m, d_rate_m_s) > 0.0 {
            NormalMode::Pressing
        } else {
            NormalMode::Clamped
        };
        let s = v_m_s / self.characteristic_velocity_m_s;
        let friction = if self.corner_rounding > 0.0 {
            FrictionMode::Rounded
        } else if s >= 1.0 {
            FrictionMode::SlipForward
        } else if s <= -1.0 {
            FrictionMode::SlipBackward
        } else {
            FrictionMode::Stick
        };
        ContactMode { normal, friction }
    }

    /// Normal and friction force (N, N) of eq. 1 and 2 on the piece `mode`, extended
    /// smoothly beyond it: a pressing point keeps N = K_G d + B_G d_dot even where that
    /// turns negative, a sticking one keeps sat(s) = s past |s| = 1.
    #[inline]
    pub fn forces_in_mode(
        &self,
        mode: ContactMode,
        d_m: f64,
        d_rate_m_s: f64,
        v_m_s: f64,
    ) -> (f64, f64) {
        self.forces_in_mode_banded(mode, d_m, d_rate_m_s, v_m_s, 0.0)
    }

    /// [`Self::forces_in_mode`] with a [`FrictionMode::Corner`] point's kink of sat
    /// rounded over `corner_band` (units of gamma; [`KinkBand::corner`]): within the
    /// band the law is resolved only to the band anyway (a held stick or slip piece may
    /// run past the corner by as much, differing from eq. 2 by up to `corner_band`
    /// mu_k N), and the rounding departs from eq. 2 by at most a quarter of that. A
    /// stiff stick damper meeting an exact kink inside a step is where the integrator's
    /// steps underflowed (the robust vertical-force design at a tenth of gamma). Zero
    /// gives eq. 2 with its kink.
    #[inline]
    pub fn forces_in_mode_banded(
        &self,
        mode: ContactMode,
        d_m: f64,
        d_rate_m_s: f64,
        v_m_s: f64,
        corner_band: f64,
    ) -> (f64, f64) {
        if mode.normal != NormalMode::Pressing {
            return (0.0, 0.0);
        }
        let normal = self.spring_damper_n(d_m, d_rate_m_s);
        let s = v_m_s / self.characteristic_velocity_m_s;
        let sat = match mode.friction {
            FrictionMode::Stick => s,
            FrictionMode::SlipForward => 1.0,
            FrictionMode::SlipBackward => -1.0,
            FrictionMode::Rounded => rounded_saturate(s, self.corner_rounding).0,
            FrictionMode::Corner => rounded_saturate(s, self.corner_rounding.max(corner_band)).0,
        };
        (normal, -self.mu_k * normal * sat)
    }

    /// The switching functions of the piece `mode` at (d, d_dot, v), written so that
    /// every one is >= 0 while `mode` is the law's mode there (or within `band` of it,
    /// at a kink) and one turns negative where the point leaves it: touch-down (d = 0,
    /// from a clear point), the clamp engaging or releasing (K_G d + B_G d_dot = 0)
    /// and lift-off (d = 0, from a clamped point), and the corners of sat (v =
    /// +-gamma, in units of gamma). Unused entries are 1.
    pub fn switching(
        &self,
        mode: ContactMode,
        d_m: f64,
        d_rate_m_s: f64,
        v_m_s: f64,
        band: KinkBand,
    ) -> [f64; SWITCHING_PER_POINT] {
        let mut g = [1.0; SWITCHING_PER_POINT];
        // the normal force's functions in N (d in units of K_G d)
        let kd = self.stiffness_n_per_m * d_m;
        let p = self.spring_damper_n(d_m, d_rate_m_s);
        let clamp_n = self.stiffness_n_per_m * band.clamp_penetration_m;
        let e = band.corner;
        match mode.normal {
            NormalMode::Clear => g[0] = -kd,
            NormalMode::Clamped => {
                g[0] = kd;
                g[1] = clamp_n - p;
            }
            NormalMode::Pressing => {
                // the clamp engaging; d = 0 too, which a pressing point reaches only
                // through p = 0 but which keeps the piece honest after any jump
                g[0] = (p + clamp_n).min(kd);
                let s = v_m_s / self.characteristic_velocity_m_s;
                match mode.friction {
                    FrictionMode::Stick => {
                        g[1] = 1.0 + e - s;
                        g[2] = 1.0 + e + s;
                    }
                    FrictionMode::SlipForward => g[1] = s - 1.0 + e,
                    FrictionMode::SlipBackward => g[1] = -1.0 + e - s,
                    FrictionMode::Rounded => {}
                    FrictionMode::Corner => g[1] = CORNER_ZONE - (s.abs() - 1.0).abs(),
                }
            }
        }
        g
    }
}

/// How far past a *kink* of eq. 1 or 2 (a point where the force is continuous but its
/// slope is not) a held piece may run before leaving it counts as an event: past the
/// corners |v| = gamma of sat by `corner` (units of gamma), past the clamp N = 0 by the
/// force of a `clamp_penetration_m` deep contact (K_G times it). Within the band the
/// held piece differs from the law by at most `corner` mu_k N in friction and K_G
/// `clamp_penetration_m` in normal force; the touch-down (where eq. 1 jumps by
/// B_G d_dot) has no band. A tip loaded at the friction limit creeps at |v| = gamma,
/// and a lightly pressed one in the wall rides N = 0: both sit on a kink, and without
/// a band every ripple of their motion would be an event (Zeno-like restarts, millions
/// in a press-release run). Zero (the default) switches at the kinks exactly.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KinkBand {
    /// Half-width of the band about |v| = gamma, in units of gamma.
    pub corner: f64,
    /// The band about the clamp, as a penetration, m (force K_G times it).
    pub clamp_penetration_m: f64,
}

/// sat(s) = clamp(s, -1, 1), the regularised sign of eq. 2.
#[inline]
pub fn saturate(s: f64) -> f64 {
    s.clamp(-1.0, 1.0)
}

/// sat with its corners rounded, and its derivative: identical to [`saturate`] for
/// |s| <= 1 - e and |s| >= 1 + e; in between, the quadratic
/// |s| - (|s| - 1 + e)^2 / (4 e), which meets both pieces with matching slope (C1).
/// It departs from the clamp by at most e / 4 (at |s| = 1). e = 0 gives the clamp.
#[inline]
pub fn rounded_saturate(s: f64, e: f64) -> (f64, f64) {
    let a = s.abs();
    if a <= 1.0 - e {
        (s, 1.0)
    } else if a >= 1.0 + e {
        (s.signum(), 0.0)
    } else {
        let u = a - 1.0 + e;
        (s.signum() * (a - u * u / (4.0 * e)), 1.0 - u / (2.0 * e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damping_onset_makes_touch_down_continuous_and_leaves_deeper_contact_alone() {
        let exact = ContactLaw::default();
        let faded = exact.with_damping_onset(1e-7).unwrap();
        let v = 0.1; // a tip arriving at 0.1 m/s
                     // eq. 1 jumps to B_G v = 7.5 N at d = 0+; the faded law starts from 0
        assert!((exact.normal_force_n(1e-12, v) - 7.5).abs() < 1e-6);
        assert!(faded.normal_force_n(1e-12, v) < 1e-3);
        // beyond delta the two are identical
        for d in [1e-7, 2e-7, 1e-6, 1e-5] {
            assert_eq!(exact.normal_force_n(d, v), faded.normal_force_n(d, v));
        }
        // halfway: elastic part plus half the damping
        let n = faded.normal_force_n(5e-8, v);
        assert!((n - (1e4 * 5e-8 + 0.5 * 75.0 * v)).abs() < 1e-12, "{n}");
        // partials against central differences, inside and beyond the fade
        for (d, r) in [(3e-8, 0.05), (4e-7, -0.01)] {
            let (dn_dd, dn_dr) = faded.normal_force_partials(d, r);
            let (hd, hr) = (1e-11, 1e-6);
            let fd_d =
                (faded.normal_force_n(d + hd, r) - faded.normal_force_n(d - hd, r)) / (2.0 * hd);
            let fd_r =
                (faded.normal_force_n(d, r + hr) - faded.normal_force_n(d, r - hr)) / (2.0 * hr);
            assert!(
                (dn_dd - fd_d).abs() < 1e-6 * fd_d.abs().max(1.0),
                "{dn_dd} vs {fd_d}"
            );
            assert!(
                (dn_dr - fd_r).abs() < 1e-6 * fd_r.abs().max(1.0),
                "{dn_dr} vs {fd_r}"
            );
        }
        assert!(exact.with_damping_onset(-1.0).is_err());
        assert!(exact.with_damping_onset(f64::NAN).is_err());
    }

    #[test]
    fn wall_never_pulls_and_is_zero_out_of_contact() {
        let law = ContactLaw::default();
        assert_eq!(law.normal_force_n(-1e-6, 0.0), 0.0);
        assert_eq!(law.normal_force_n(1e-6, -1.0), 0.0);
        assert!((law.normal_force_n(1e-6, 0.0) - 1e-2).abs() < 1e-15);
    }

    #[test]
    fn friction_opposes_slip_and_saturates() {
        let law = ContactLaw::default();
        assert!((law.friction_force_n(1.0, 1.0) + 0.4).abs() < 1e-15);
        assert!((law.friction_force_n(1.0, -1.0) - 0.4).abs() < 1e-15);
        // Half the characteristic velocity gives half the Coulomb force.
        assert!((law.friction_force_n(1.0, 0.5e-6) + 0.2).abs() < 1e-12);
    }

    #[test]
    fn partials_match_finite_differences() {
        let law = ContactLaw::default();
        let (n, v) = (0.3, 0.3e-6);
        let h = 1e-12;
        let (dn, dv) = law.friction_force_partials(n, v);
        let fd_n = (law.friction_force_n(n + 1e-6, v) - law.friction_force_n(n - 1e-6, v)) / 2e-6;
        let fd_v = (law.friction_force_n(n, v + h) - law.friction_force_n(n, v - h)) / (2.0 * h);
        assert!((dn - fd_n).abs() < 1e-9);
        assert!((dv - fd_v).abs() / dv.abs() < 1e-4);
    }

    #[test]
    fn rounded_corners_are_c1_and_exact_outside_the_blend() {
        let e = 0.2;
        for &s in &[-3.0, -1.2, -0.8, -0.1, 0.0, 0.5, 0.8, 1.2, 2.0] {
            assert_eq!(rounded_saturate(s, e).0, saturate(s), "s = {s}");
        }
        // value and slope continuous at both blend ends
        for &edge in &[1.0 - e, 1.0 + e] {
            let (a, da) = rounded_saturate(edge - 1e-9, e);
            let (b, db) = rounded_saturate(edge + 1e-9, e);
            assert!(
                (a - b).abs() < 1e-8 && (da - db).abs() < 1e-7,
                "edge {edge}"
            );
        }
        // largest departure e/4 at |s| = 1, odd symmetry, monotone
        assert!((rounded_saturate(1.0, e).0 - (1.0 - e / 4.0)).abs() < 1e-15);
        assert_eq!(rounded_saturate(-1.1, e).0, -rounded_saturate(1.1, e).0);
        let mut prev = -2.0;
        for k in 0..=400 {
            let v = rounded_saturate(-2.0 + 0.01 * k as f64, e).0;
            assert!(v >= prev);
            prev = v;
        }
        // the derivative matches finite differences inside the blend
        let law = ContactLaw::default().with_corner_rounding(e).unwrap();
        let v = 1.05e-6;
        let h = 1e-12;
        let fd =
            (law.friction_force_n(0.01, v + h) - law.friction_force_n(0.01, v - h)) / (2.0 * h);
        let (_, dfdv) = law.friction_force_partials(0.01, v);
        assert!((fd - dfdv).abs() < 1e-6 * dfdv.abs(), "{fd} vs {dfdv}");
        assert!(ContactLaw::default().with_corner_rounding(1.0).is_err());
    }

    #[test]
    fn modes_give_the_law_where_they_hold_and_switch_where_it_changes_piece() {
        let exact = ContactLaw::default();
        let onset = exact.with_damping_onset(1e-7).unwrap();
        let rounded = exact.with_corner_rounding(0.2).unwrap();
        let ds = [-1e-6, -1e-9, 0.0, 2e-8, 1e-7, 3e-6];
        let rates = [-0.05, -1e-3, 0.0, 1e-4, 0.02];
        let vs = [-3e-6, -1e-6, -0.4e-6, 0.0, 0.7e-6, 1e-6, 2e-6, 0.1];
        let mut seen = std::collections::HashSet::new();
        for law in [exact, onset, rounded] {
            for &d in &ds {
                for &r in &rates {
                    for &v in &vs {
                        let mode = law.classify(d, r, v);
                        seen.insert(format!("{mode:?}"));
                        // on its own piece the mode is eq. 1 and eq. 2 exactly
                        let (n, f) = law.forces_in_mode(mode, d, r, v);
                        let n_law = law.normal_force_n(d, r);
                        assert_eq!(n, n_law, "{mode:?} d {d} r {r}");
                        let f_law = law.friction_force_n(n_law, v);
                        assert!((f - f_law).abs() <= 1e-15 * f_law.abs(), "{f} vs {f_law}");
                        // and none of its switching functions is negative there
                        let g = law.switching(mode, d, r, v, KinkBand::default());
                        assert!(g.iter().all(|g| *g >= 0.0), "{mode:?}: {g:?}");
                        // every other mode is told apart by a negative function
                        // unless it gives the same forces (a clamped and a clear point)
                        for other in all_modes() {
                            if other == mode {
                                continue;
                            }
                            let same = law.forces_in_mode(other, d, r, v) == (n, f);
                            let g = law.switching(other, d, r, v, KinkBand::default());
                            let flagged = g.iter().any(|g| *g < 0.0);
                            // (on a piece's boundary, d = 0 exactly, either side holds)
                            let boundary = g.contains(&0.0);
                            assert!(
                                same || flagged || boundary,
                                "{other:?} at {mode:?}: d {d} r {r} v {v}"
                            );
                        }
                    }
                }
            }
        }
        // the grid reaches every piece
        assert!(seen.len() >= 7, "{seen:?}");
        // the switching functions cross zero where the law changes piece
        let g = exact.switching(ContactMode::default(), 1e-9, 0.0, 0.0, KinkBand::default());
        assert!(g[0] < 0.0, "touch-down: {g:?}");
        let stick = ContactMode {
            normal: NormalMode::Pressing,
            friction: FrictionMode::Stick,
        };
        assert!(exact.switching(stick, 1e-6, 0.0, 1.01e-6, KinkBand::default())[1] < 0.0);
        assert!(exact.switching(stick, 1e-6, 0.0, -1.01e-6, KinkBand::default())[2] < 0.0);
        assert!(
            exact.switching(stick, 1e-6, -1.0, 0.0, KinkBand::default())[0] < 0.0,
            "clamp"
        );
    }

    #[test]
    fn a_kink_band_delays_the_switch_by_its_width_and_no_more() {
        let law = ContactLaw::default();
        let band = KinkBand {
            corner: 1e-3,
            clamp_penetration_m: 1e-9,
        };
        let stick = ContactMode {
            normal: NormalMode::Pressing,
            friction: FrictionMode::Stick,
        };
        let slip = ContactMode {
            friction: FrictionMode::SlipForward,
            ..stick
        };
        let g = |m, d, r, s: f64| law.switching(m, d, r, s * 1e-6, band);
        // stick holds to s = 1 + band, slip down to s = 1 - band
        assert!(g(stick, 1e-6, 0.0, 1.0009)[1] > 0.0);
        assert!(g(stick, 1e-6, 0.0, 1.0011)[1] < 0.0);
        assert!(g(slip, 1e-6, 0.0, 0.9991)[1] > 0.0);
        assert!(g(slip, 1e-6, 0.0, 0.9989)[1] < 0.0);
        // the clamp: pressing holds to N = -K_G 1e-9 = -1e-5 N, clamped to +1e-5 N
        let clamped = ContactMode {
            normal: NormalMode::Clamped,
            ..stick
        };
        let rate = |n: f64| (n - 1e4 * 1e-6) / 75.0; // d_dot giving N = n at d = 1 um
        assert!(g(stick, 1e-6, rate(-0.9e-5), 0.0)[0] > 0.0);
        assert!(g(stick, 1e-6, rate(-1.1e-5), 0.0)[0] < 0.0);
        assert!(g(clamped, 1e-6, rate(0.9e-5), 0.0)[1] > 0.0);
        assert!(g(clamped, 1e-6, rate(1.1e-5), 0.0)[1] < 0.0);
        // no band at touch-down
        assert!(g(ContactMode::default(), 1e-12, 0.0, 0.0)[0] < 0.0);
        // the held piece's force error within the band is at most the band's
        let (_, f_held) = law.forces_in_mode(stick, 1e-6, 0.0, 1.001e-6);
        let f_law = law.friction_force_n(law.normal_force_n(1e-6, 0.0), 1.001e-6);
        assert!((f_held - f_law).abs() <= 1.0001e-3 * f_law.abs());
    }

    fn all_modes() -> Vec<ContactMode> {
        let mut out = vec![];
        for normal in [NormalMode::Clear, NormalMode::Clamped, NormalMode::Pressing] {
            for friction in [
                FrictionMode::Stick,
                FrictionMode::SlipForward,
                FrictionMode::SlipBackward,
                FrictionMode::Rounded,
                FrictionMode::Corner,
            ] {
                out.push(ContactMode { normal, friction });
            }
        }
        out
    }

    #[test]
    fn rejects_negative_friction() {
        assert!(matches!(
            ContactLaw::new(1e4, 75.0, -0.1, 1e-6),
            Err(ModelError::OutOfRange { ref field, .. }) if field == "contact.mu_k"
        ));
    }
}
