//! Step-response metrics of one recorded signal: rise time, overshoot,
//! settling time and the RMSE after settling, the one place every
//! comparison of controllers on a set-point step computes them.
//!
//! The signal is `v_k` at `t_k = k·dt`, stepping from `initial` towards
//! `target`; with `s_k = (v_k − initial)/(target − initial)` the fraction
//! of the step covered:
//!
//! - **rise time**: from the first time `s` reaches 0.1 to the first time
//!   it reaches 0.9;
//! - **overshoot**: `max(0, max_k s_k − 1)`, the peak beyond the set point
//!   as a fraction of the step;
//! - **settling time**: the last exit from the band `|s − 1| ≤` [`BAND`]
//!   (±5 % of the step around the set point), i.e. the time after which
//!   the signal stays in the band to the end of the record;
//! - **RMSE after settling**: of `v_k − target` over the samples at or
//!   after the settling time.
//!
//! Crossing times are interpolated linearly between the two samples that
//! straddle the level, so that they do not jump by whole samples.

/// Half-width of the settling band, as a fraction of the step.
pub const BAND: f64 = 0.05;

/// The metrics of one step response; see the [module](self) for their
/// definitions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepMetrics {
    /// Seconds from 10 % to 90 % of the step; `None` if the signal never
    /// reaches 90 %.
    pub rise_time: Option<f64>,
    /// Peak beyond the set point as a fraction of the step (≥ 0).
    pub overshoot: f64,
    /// Seconds to the last exit from the ±5 % band; `None` if the last
    /// sample is outside it (not settled within the record).
    pub settling_time: Option<f64>,
    /// RMSE of the signal against the target over the samples from the
    /// settling time on; `None` if it did not settle.
    pub rmse_after_settling: Option<f64>,
}

/// The time at which the straight line through `(t0, s0)` and
/// `(t0 + dt, s1)` reaches `level`; `s0` and `s1` lie on either side of it.
fn crossing(t0: f64, dt: f64, s0: f64, s1: f64, level: f64) -> f64 {
    if s1 == s0 {
        t0 + dt
    } else {
        t0 + dt * ((level - s0) / (s1 - s0)).clamp(0.0, 1.0)
    }
}

/// The first time the normalised signal reaches `level` (from below).
fn first_reaching(s: &[f64], dt: f64, level: f64) -> Option<f64> {
    let k = s.iter().position(|&v| v >= level)?;
    Some(if k == 0 { 0.0 } else { crossing((k - 1) as f64 * dt, dt, s[k - 1], s[k], level) })
}

/// The metrics of `values` sampled every `dt` seconds, a step from
/// `initial` to `target`. `None` when there are no samples, `dt` is not
/// positive and finite, or the step is zero or not finite.
pub fn step_metrics(values: &[f64], dt: f64, initial: f64, target: f64) -> Option<StepMetrics> {
    let step = target - initial;
    if values.is_empty() || !(dt.is_finite() && dt > 0.0) || !step.is_finite() || step == 0.0 {
        return None;
    }
    let s: Vec<f64> = values.iter().map(|v| (v - initial) / step).collect();
    let rise_time = first_reaching(&s, dt, 0.9).and_then(|t90| Some(t90 - first_reaching(&s, dt, 0.1)?));
    let overshoot = s.iter().fold(0.0f64, |m, &v| m.max(v - 1.0));
    let outside = |v: f64| (v - 1.0).abs() > BAND;
    let settling_time = match s.iter().rposition(|&v| outside(v)) {
        None => Some(0.0),
        Some(k) if k + 1 == s.len() => None,
        Some(k) => {
            // Leaving through the upper or the lower edge of the band.
            let edge = if s[k] > 1.0 { 1.0 + BAND } else { 1.0 - BAND };
            Some(crossing(k as f64 * dt, dt, s[k], s[k + 1], edge))
        }
    };
    let rmse_after_settling = settling_time.map(|t| {
        let first = ((t / dt).ceil() as usize).min(values.len() - 1);
        let tail = &values[first..];
        (tail.iter().map(|v| (v - target).powi(2)).sum::<f64>() / tail.len() as f64).sqrt()
    });
    Some(StepMetrics { rise_time, overshoot, settling_time, rmse_after_settling })
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1e-4;

    fn sampled(seconds: f64, f: impl Fn(f64) -> f64) -> Vec<f64> {
        (0..=(seconds / DT).round() as usize).map(|k| f(k as f64 * DT)).collect()
    }

    #[test]
    fn first_order_exponential() {
        let tau = 0.5;
        let v = sampled(10.0, |t| 2.0 * (1.0 - (-t / tau).exp()));
        let m = step_metrics(&v, DT, 0.0, 2.0).unwrap();
        // 1 − e^{−t/τ} = 0.1 at τ ln(10/9), = 0.9 at τ ln 10.
        assert!((m.rise_time.unwrap() - tau * 9f64.ln()).abs() < 1e-6, "{m:?}");
        assert_eq!(m.overshoot, 0.0);
        // e^{−t/τ} = 0.05 at τ ln 20.
        assert!((m.settling_time.unwrap() - tau * 20f64.ln()).abs() < 1e-6, "{m:?}");
        // RMSE over [t_s, T]: the mean of 4 e^{−2t/τ}, ≈ (4τ/2)(e^{−2t_s/τ} − e^{−2T/τ})/(T − t_s).
        let ts = tau * 20f64.ln();
        let expected = (4.0 * tau / 2.0 * ((-2.0 * ts / tau).exp() - (-2.0 * 10.0 / tau).exp()) / (10.0 - ts)).sqrt();
        assert!(relative(m.rmse_after_settling.unwrap(), expected) < 1e-3, "{m:?} vs {expected}");
    }

    fn relative(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    /// The unit step response of ω²/(s² + 2ζωs + ω²), underdamped.
    fn second_order(zeta: f64, omega: f64) -> impl Fn(f64) -> f64 {
        let damped = omega * (1.0 - zeta * zeta).sqrt();
        move |t| {
            1.0 - (-zeta * omega * t).exp()
                * ((damped * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (damped * t).sin())
        }
    }

    #[test]
    fn second_order_underdamped() {
        for zeta in [0.1, 0.3, 0.5, 0.7] {
            let omega = 2.0;
            let v = sampled(30.0, second_order(zeta, omega));
            let m = step_metrics(&v, DT, 0.0, 1.0).unwrap();
            let expected = (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
            assert!((m.overshoot - expected).abs() < 1e-6, "ζ = {zeta}: {} vs {expected}", m.overshoot);
            // Inside the envelope 1 ± e^{−ζωt}/√(1−ζ²) from t = ln(20/√(1−ζ²))/(ζω) on.
            let envelope = (20.0 / (1.0 - zeta * zeta).sqrt()).ln() / (zeta * omega);
            let settled = m.settling_time.unwrap();
            assert!(settled <= envelope && settled > 0.5 * envelope, "ζ = {zeta}: {settled} vs {envelope}");
            // At the settling time the response is on the band's edge.
            assert!(((second_order(zeta, omega)(settled) - 1.0).abs() - BAND).abs() < 1e-6);
            // A step down mirrored: the same metrics.
            let down: Vec<f64> = v.iter().map(|x| 3.0 - 2.0 * x).collect();
            let mirrored = step_metrics(&down, DT, 3.0, 1.0).unwrap();
            assert!((mirrored.overshoot - m.overshoot).abs() < 1e-12);
            assert!((mirrored.rise_time.unwrap() - m.rise_time.unwrap()).abs() < 1e-9);
            assert!((mirrored.settling_time.unwrap() - settled).abs() < 1e-9);
        }
    }

    #[test]
    fn rmse_after_settling_and_unsettled_signals() {
        // A jump to the set point, then ±0.02 about it: settled at 0, RMSE 0.02.
        let v: Vec<f64> = (0..1000).map(|k| if k == 0 { 0.0 } else { 1.0 + 0.02 * (-1f64).powi(k) }).collect();
        let m = step_metrics(&v, 0.01, 0.0, 1.0).unwrap();
        // The first period goes from 0 to 0.98: 10 %, 90 % and the band's
        // lower edge 95 % are crossed at those fractions of it.
        assert!((m.rise_time.unwrap() - 0.01 * 0.8 / 0.98).abs() < 1e-12, "{m:?}");
        assert!((m.settling_time.unwrap() - 0.01 * 0.95 / 0.98).abs() < 1e-12, "{m:?}");
        assert!((m.rmse_after_settling.unwrap() - 0.02).abs() < 1e-12);
        // Ending outside the band: not settled; never reaching 90 %: no rise time.
        let halfway = sampled(1.0, |_| 0.5);
        let m = step_metrics(&halfway, DT, 0.0, 1.0).unwrap();
        assert_eq!((m.rise_time, m.settling_time, m.rmse_after_settling), (None, None, None));
        assert!(step_metrics(&halfway, DT, 1.0, 1.0).is_none());
        assert!(step_metrics(&[], DT, 0.0, 1.0).is_none());
    }
}
