//! The thrust to PWM duty-cycle curve of the thruster regulators, and its inverse.
//!
//! The paper commands each thruster by a duty cycle from 6.1 % (full reverse) to 8.8 % (full
//! forward), neutral in between. Around neutral the regulator has a dead band of half-width
//! `deadband_pct`; beyond it the thrust follows `|f| / f_max = s^curve_exponent`, with `s` in
//! `[0, 1]` the duty beyond the dead band as a fraction of the remaining span on that side
//! ([`crate::model::PwmParams`]). Both functions clamp: thrust to `[-f_rev, f_fwd]`, duty to
//! `[full reverse, full forward]`.

use crate::model::ThrusterParams;

/// The duty cycle (percent) that commands `thrust_n` newtons. Zero thrust gives neutral; any
/// other thrust gives a duty outside the dead band, so that [`thrust_from_duty`] inverts it.
/// Thrust beyond the limits is clamped; NaN gives neutral (the safe command).
pub fn duty_from_thrust(thruster: &ThrusterParams, thrust_n: f64) -> f64 {
    let pwm = &thruster.pwm;
    let neutral = pwm.duty_neutral_pct;
    let db = pwm.deadband_pct;
    if thrust_n.is_nan() || thrust_n == 0.0 {
        return neutral;
    }
    let inverse_curve = |ratio: f64| shape(ratio, 1.0 / pwm.curve_exponent);
    if thrust_n > 0.0 {
        let s = inverse_curve(thrust_n / thruster.max_forward_n);
        neutral + db + s * (pwm.duty_full_forward_pct - neutral - db)
    } else {
        let s = inverse_curve(-thrust_n / thruster.max_reverse_n);
        neutral - db - s * (neutral - db - pwm.duty_full_reverse_pct)
    }
}

/// The thrust (newtons, negative for reverse) a duty cycle (percent) produces: zero inside the
/// dead band, full forward or reverse at and beyond the end points. NaN gives zero.
pub fn thrust_from_duty(thruster: &ThrusterParams, duty_pct: f64) -> f64 {
    let pwm = &thruster.pwm;
    if duty_pct.is_nan() {
        return 0.0;
    }
    let duty = duty_pct.clamp(pwm.duty_full_reverse_pct, pwm.duty_full_forward_pct);
    let neutral = pwm.duty_neutral_pct;
    let db = pwm.deadband_pct;
    let curve = |s: f64| shape(s, pwm.curve_exponent);
    if duty > neutral + db {
        let s = (duty - neutral - db) / (pwm.duty_full_forward_pct - neutral - db);
        thruster.max_forward_n * curve(s)
    } else if duty < neutral - db {
        let s = (neutral - db - duty) / (neutral - db - pwm.duty_full_reverse_pct);
        -thruster.max_reverse_n * curve(s)
    } else {
        0.0
    }
}

/// `x^exponent` on `[0, 1]` (clamped), without a `powf` for the common linear curve: the
/// simulator maps four duty cycles every physics step.
fn shape(x: f64, exponent: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    if exponent == 1.0 {
        x
    } else {
        x.powf(exponent)
    }
}
