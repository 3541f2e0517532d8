//! The finite-difference study of thesis §4.2 (listings B.4 and B.5):
//! derivatives of the known signal `y(t) = sin t + 3 cos(t/10) + t³/100`
//! (eq. 4.13) estimated from its samples by backward, forward and central
//! differences with exact weights, and their mean squared errors against the
//! closed-form derivatives, each with estimates of its truncation and
//! round-off parts ([`MseEntry`]). `docs/simulation.md` explains how the
//! samples, weights, missing estimates and means follow the listings.
//!
//! ```
//! use activeinf_exact::parse_rational;
//! use activeinf_exact::stencil::Stencil;
//! use activeinf_sim::finite_difference_study::mse_table;
//!
//! let table = mse_table(&parse_rational("0.01").unwrap(), 1, 10.0, 6);
//! let first = table.mse(Stencil::Backward)[0];
//! // Thesis table 4.2 prints 0.0124·10⁻³.
//! assert!((first / 0.0124e-3 - 1.0).abs() < 0.05);
//! ```

use core::ops::Range;
use std::vec::Vec;

use num_traits::{One, Signed, Zero};

use crate::noise::{sample_count, ColouredNoise, NoiseError};
use activeinf_exact::stencil::{DifferenceMatrix, Stencil};
use activeinf_exact::{to_f64, Rational};

/// Length T in seconds of every run of the study (tables 4.2–4.4, figures
/// 4.1–4.5).
pub const DURATION: f64 = 10.0;
/// The highest derivative order of tables 4.2–4.4 and figures 4.1–4.5 (the
/// thesis's p there); not the cap on an agent's embedding order.
pub const STUDY_MAX_ORDER: usize = 6;

/// The signal of eq. 4.13, `sin t + 3 cos(t/10) + t³/100`, rounded (nearly)
/// once; see [`sample_signal`].
pub fn signal(t: f64) -> f64 {
    signal_near(t, 0.0)
}

/// `y(t + dt)` for a correction `|dt|` of an ulp of `t` or so, rounded
/// (nearly) once.
///
/// The cubic and `3 cos(t/10)` are carried in double-double (with the
/// rounding of `t/10` corrected to first order), the shift by `dt` is the
/// first-order term `y'(t)·dt` (the next is below `10⁻³⁰`), and the terms are
/// added with error-free sums. The only errors left before the final
/// rounding are those of the library's `sin` and `cos`: under an ulp of
/// values of at most 1, against the final half ulp of `|y|` up to 13.
fn signal_near(t: f64, dt: f64) -> f64 {
    // t³ = p3 + cube_lo up to ε²·t³.
    let (p2, e2) = two_product(t, t);
    let (p3, e3) = two_product(p2, t);
    let cube_lo = e3 + e2 * t;
    // t³/100 = q + q_lo; the remainder p3 − 100·q is exact with a fused multiply-add.
    let q = p3 / 100.0;
    let q_lo = ((-q).mul_add(100.0, p3) + cube_lo) / 100.0;
    // t/10 = u + du; cos(u + du) ≈ cos u − du·sin u.
    let u = t / 10.0;
    let du = (-u).mul_add(10.0, t) / 10.0;
    let (c, c_lo) = two_product(3.0, u.cos());
    let c_lo = c_lo - 3.0 * du * u.sin();
    let (a, a_lo) = two_sum(c, q);
    let (b, b_lo) = two_sum(a, t.sin());
    let shift = if dt == 0.0 { 0.0 } else { signal_derivative(1, t) * dt };
    b + (b_lo + a_lo + c_lo + q_lo + shift)
}

/// The samples `y(k·h)`, `k = 0..samples`, at the *exact* times `k·h`, each
/// rounded (nearly) once.
///
/// This is what listing B.5 differentiates: `subs` converts each double of
/// `t = 0:dt:T` to a symbolic number with `sym`'s default rational
/// approximation, which gives back the short fraction `k/100`, and evaluates
/// the symbolic `y` there, so the samples are correctly rounded values at
/// equally spaced times. Evaluating at the rounded times [`sample_times`]
/// instead would add `y'·(t_k − k·h)`, up to about an ulp of `y`, a spacing
/// error that the stencils amplify like the rounding of `y` itself (it
/// roughly doubles the round-off-dominated MSE entries).
pub fn sample_signal(h: &Rational, samples: usize) -> Vec<f64> {
    exact_times(h, samples).into_iter().map(|(t, dt)| signal_near(t, dt)).collect()
}

/// `(t_k, k·h − t_k)` with `t_k` the correctly rounded `k·h` and the residual
/// rounded too.
fn exact_times(h: &Rational, samples: usize) -> Vec<(f64, f64)> {
    (0..samples)
        .map(|k| {
            let exact = h * Rational::from_integer(k.into());
            let t = to_f64(&exact);
            (t, to_f64(&(exact - Rational::from_float(t).expect("a finite time"))))
        })
        .collect()
}

/// `a·b = p + e` exactly.
fn two_product(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// `a + b = s + e` exactly (Knuth's branch-free sum).
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// The `d`-th derivative of [`signal`] in closed form:
///
/// ```text
/// sin⁽ᵈ⁾(t) + 3·10⁻ᵈ·cos⁽ᵈ⁾(t/10) + (t³/100)⁽ᵈ⁾
/// ```
///
/// where the derivatives of `sin` and `cos` cycle with period 4 and the cubic
/// gives `3t²/100`, `6t/100`, `6/100` and then 0. The cycle is written out
/// rather than as `sin(t + dπ/2)`, whose rounded `π` would add an error of
/// its own. Order 0 is [`signal`]; the others are plain `f64` expressions,
/// whose rounding is far below the errors of any estimate.
pub fn signal_derivative(d: usize, t: f64) -> f64 {
    if d == 0 {
        return signal(t);
    }
    let sine = match d % 4 {
        0 => t.sin(),
        1 => t.cos(),
        2 => -t.sin(),
        _ => -t.cos(),
    };
    let u = t / 10.0;
    let cosine = match d % 4 {
        0 => u.cos(),
        1 => -u.sin(),
        2 => -u.cos(),
        _ => u.sin(),
    };
    let cubic = match d {
        1 => 3.0 * t * t / 100.0,
        2 => 6.0 * t / 100.0,
        3 => 6.0 / 100.0,
        _ => 0.0,
    };
    // 10^d overflows to infinity only past d = 308, where the term is 0 anyway.
    sine + 3.0 * cosine / 10f64.powi(d.min(400) as i32) + cubic
}

/// `N = round(T/h) + 1`, the number of samples at `0, h, …, T`.
///
/// # Panics
///
/// When `h` is not positive or `duration` is negative or not finite.
pub fn sample_total(h: &Rational, duration: f64) -> usize {
    assert!(h.is_positive(), "the sampling time must be positive");
    match sample_count(duration, to_f64(h)) {
        Ok(n) => n,
        Err(e) => panic!("invalid sampling: {e}"),
    }
}

/// The sample times `t_k = k·h` for `k = 0..samples`, each the correctly
/// rounded exact product (rather than a running sum, whose error grows).
pub fn sample_times(h: &Rational, samples: usize) -> Vec<f64> {
    (0..samples).map(|k| to_f64(&(h * Rational::from_integer(k.into())))).collect()
}

/// The indices of the samples listing B.5 averages the squared error over:
/// all but the first and the last `max_order + accuracy − 1`, for every order
/// and stencil alike. Empty when the signal is too short.
pub fn evaluation_range(samples: usize, max_order: usize, accuracy: usize) -> Range<usize> {
    let skip = (max_order + accuracy).saturating_sub(1);
    skip..samples.saturating_sub(skip).max(skip)
}

/// The estimator of one derivative order with one stencil, in `f64`.
#[derive(Debug, Clone, PartialEq)]
pub struct FloatStencil {
    /// The stencil family.
    pub stencil: Stencil,
    /// The derivative order `d`.
    pub order: usize,
    /// The accuracy order `o`.
    pub accuracy: usize,
    /// The sample offsets `j` relative to `k`, oldest first: this order's own
    /// [`Stencil::offsets`].
    pub offsets: Vec<i64>,
    /// `w_j / h^d`, computed exactly and rounded once.
    pub weights: Vec<f64>,
    /// `Σ_j |w_j / h^d|`: errors of at most `δ` in each sample change the
    /// estimate by at most `δ` times this.
    pub abs_weight_sum: f64,
    /// The leading error term: the estimate is
    /// `y⁽ᵈ⁾(t) + coefficient · y⁽ᵐ⁾(t) + …` with `m = leading_order`
    /// (0, with coefficient 0, for order 0, which is the sample itself).
    pub leading_order: usize,
    /// `M_m / m! · h^(m−d)` with the moment `M_m = Σ_j w_j j^m`, the first
    /// nonzero one past the orders the stencil reproduces exactly.
    pub leading_coefficient: f64,
}

impl FloatStencil {
    /// The estimator of derivative `order` at accuracy `accuracy` for sampling
    /// time `h`.
    ///
    /// # Panics
    ///
    /// When `accuracy` is 0 or `h` is not positive.
    pub fn new(stencil: Stencil, order: usize, accuracy: usize, h: &Rational) -> Self {
        assert!(h.is_positive(), "the sampling time must be positive");
        let matrix = DifferenceMatrix::new(stencil, order, accuracy);
        let scaled = matrix.scaled(h);
        let first = matrix.offsets[0];
        let offsets = stencil.offsets(order, accuracy);
        let column = |j: i64| (j - first) as usize;
        let weights: Vec<f64> = offsets.iter().map(|&j| to_f64(&scaled[(order, column(j))])).collect();
        let abs_sum = offsets.iter().fold(Rational::zero(), |acc, &j| acc + scaled[(order, column(j))].abs());

        // Taylor: Σ w_j y(t + jh) = Σ_m M_m h^m y⁽ᵐ⁾(t) / m!, and M_m = d! δ_md
        // for every m below the sample count, so the first nonzero moment past
        // that gives the leading error. Symmetric stencils can skip one order.
        let raw = |j: i64| &matrix.weights[(order, column(j))];
        let mut factorial = Rational::one();
        let mut leading = None;
        for m in 1..offsets.len() + 8 {
            factorial *= Rational::from_integer(m.into());
            if m < offsets.len() {
                continue;
            }
            let moment = offsets
                .iter()
                .fold(Rational::zero(), |acc, &j| acc + raw(j) * Rational::from_integer(j.into()).pow(m as i32));
            if !moment.is_zero() {
                let coefficient = moment / &factorial * h.pow((m - order) as i32);
                leading = Some((m, to_f64(&coefficient)));
                break;
            }
        }
        // Only order 0, the sample itself, has no error at all.
        let (leading_order, leading_coefficient) = match leading {
            Some(term) => term,
            None if order == 0 => (0, 0.0),
            None => unreachable!("a stencil of {} samples is not exact for every degree", offsets.len()),
        };
        FloatStencil {
            stencil,
            order,
            accuracy,
            offsets,
            weights,
            abs_weight_sum: to_f64(&abs_sum),
            leading_order,
            leading_coefficient,
        }
    }

    /// The estimate at sample `k`, or `None` when the stencil reaches past
    /// either end of `samples` (where listing B.4 leaves 0).
    pub fn apply(&self, samples: &[f64], k: usize) -> Option<f64> {
        let first = k.checked_add_signed(*self.offsets.first()? as isize)?;
        let last = k.checked_add_signed(*self.offsets.last()? as isize)?;
        let window = samples.get(first..=last)?;
        Some(window.iter().zip(&self.weights).fold(0.0, |acc, (y, w)| acc + w * y))
    }

    /// [`apply`](Self::apply) at every sample.
    pub fn series(&self, samples: &[f64]) -> Vec<Option<f64>> {
        (0..samples.len()).map(|k| self.apply(samples, k)).collect()
    }
}

/// The estimates of one stencil family.
#[derive(Debug, Clone, PartialEq)]
pub struct StencilEstimates {
    /// The stencil family.
    pub stencil: Stencil,
    /// `orders[d][k]`: the estimate of `y⁽ᵈ⁾(t_k)` for `d = 0..=max_order`,
    /// `None` where the stencil of order `d` does not fit. Order 0 is the
    /// sample itself.
    pub orders: Vec<Vec<Option<f64>>>,
}

/// Derivative estimates of eq. 4.13 next to the true derivatives, for plots.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivativeEstimates {
    /// Sampling time `h`.
    pub h: Rational,
    /// Accuracy order `o`.
    pub accuracy: usize,
    /// `t_k`, the correctly rounded `k·h` ([`sample_times`]), for plots.
    pub times: Vec<f64>,
    /// The differentiated samples: `y(k·h)` ([`sample_signal`]), plus the
    /// noise if any.
    pub samples: Vec<f64>,
    /// `truth[d][k] = y⁽ᵈ⁾(k·h)` of the noise-free signal, `d = 0..=max_order`.
    pub truth: Vec<Vec<f64>>,
    /// One entry per stencil, in the order of [`Stencil::ALL`] (backward,
    /// forward, central: the thesis's column order).
    pub estimates: Vec<StencilEstimates>,
}

/// Samples eq. 4.13 for `duration` seconds every `h`, adds `noise` to the
/// samples if given (channel 0 of a signal generated with the same `h` and
/// sample count), and estimates derivatives `0..=max_order` with every
/// stencil at accuracy `accuracy`.
///
/// # Errors
///
/// The noise's own [`NoiseError`] when it cannot be generated.
///
/// # Panics
///
/// When `h` is not positive, `accuracy` is 0 or `duration` is negative or
/// not finite.
pub fn derivative_estimates(
    h: &Rational,
    accuracy: usize,
    duration: f64,
    max_order: usize,
    noise: Option<&ColouredNoise>,
) -> Result<DerivativeEstimates, NoiseError> {
    assert!(accuracy >= 1, "accuracy order must be at least 1");
    let n = sample_total(h, duration);
    let exact = exact_times(h, n);
    let times: Vec<f64> = exact.iter().map(|&(t, _)| t).collect();
    let clean = sample_signal(h, n);
    // The truth at the exact times too, shifted to first order like the samples.
    let truth: Vec<Vec<f64>> = (0..=max_order)
        .map(|d| match d {
            0 => clean.clone(),
            _ => exact.iter().map(|&(t, dt)| signal_derivative(d, t) + signal_derivative(d + 1, t) * dt).collect(),
        })
        .collect();
    let mut samples = clean;
    if let Some(noise) = noise {
        let z = noise.generate(to_f64(h), n)?;
        for (y, w) in samples.iter_mut().zip(z.channel(0)) {
            *y += w;
        }
    }
    let estimates = Stencil::ALL
        .iter()
        .map(|&stencil| StencilEstimates {
            stencil,
            orders: (0..=max_order).map(|d| FloatStencil::new(stencil, d, accuracy, h).series(&samples)).collect(),
        })
        .collect();
    Ok(DerivativeEstimates { h: h.clone(), accuracy, times, samples, truth, estimates })
}

/// One entry of an MSE table, with the two estimates that explain it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MseEntry {
    /// Mean squared error of the estimates over [`MseTable::evaluated`].
    pub mse: f64,
    /// Mean square of the leading Taylor term of the error,
    /// `mean((c · y⁽ᵐ⁾(t_k))²)` with `c`, `m` from [`FloatStencil`]: what the
    /// MSE would be in exact arithmetic, to leading order in `h`.
    pub truncation: f64,
    /// `ε · Σ_j |w_j/h^d| · max_k |y_k|`: the size of the error that rounding
    /// the samples can cause, each by up to half an ulp (`ε|y|/2`), amplified
    /// by the stencil by up to `Σ|w_j|/h^d`, with a factor 2 for the rounding
    /// of the sum itself. It is an estimate of the worst case; typical errors
    /// are several times smaller because the rounding errors of neighbouring
    /// samples partly cancel.
    pub roundoff: f64,
}

impl MseEntry {
    /// Whether the MSE is mostly round-off: more than twice the truncation
    /// estimate, while the squared round-off estimate could account for the
    /// excess.
    pub fn roundoff_dominated(&self) -> bool {
        self.mse > 2.0 * self.truncation && self.roundoff * self.roundoff >= self.mse - self.truncation
    }
}

/// The MSE entries of one stencil family for orders `1..=max_order`.
#[derive(Debug, Clone, PartialEq)]
pub struct MseColumn {
    /// The stencil family.
    pub stencil: Stencil,
    /// `entries[d − 1]` for derivative order `d`.
    pub entries: Vec<MseEntry>,
}

/// Mean squared errors of the derivative estimates (thesis tables 4.2–4.4).
#[derive(Debug, Clone, PartialEq)]
pub struct MseTable {
    /// Sampling time `h`.
    pub h: Rational,
    /// Accuracy order `o`.
    pub accuracy: usize,
    /// Duration `T` in seconds.
    pub duration: f64,
    /// Highest derivative order `p`; it also sets the excluded samples.
    pub max_order: usize,
    /// Number of samples `N`.
    pub samples: usize,
    /// The samples averaged over, see [`evaluation_range`].
    pub evaluated: Range<usize>,
    /// One column per stencil, in the order of [`Stencil::ALL`].
    pub columns: Vec<MseColumn>,
}

impl MseTable {
    /// The MSE of orders `1..=max_order` for `stencil`.
    pub fn mse(&self, stencil: Stencil) -> Vec<f64> {
        self.column(stencil).entries.iter().map(|e| e.mse).collect()
    }

    /// The column of `stencil`.
    pub fn column(&self, stencil: Stencil) -> &MseColumn {
        self.columns.iter().find(|c| c.stencil == stencil).expect("every stencil has a column")
    }
}

/// The MSE of the estimates of orders `1..=max_order` of eq. 4.13 sampled
/// every `h` for `duration` seconds, with accuracy `accuracy`, for every
/// stencil, averaged as listing B.5 does. Entries are NaN when the signal is
/// too short to leave any sample.
///
/// # Panics
///
/// As [`derivative_estimates`].
pub fn mse_table(h: &Rational, accuracy: usize, duration: f64, max_order: usize) -> MseTable {
    let study = derivative_estimates(h, accuracy, duration, max_order, None).expect("no noise, no noise error");
    let n = study.times.len();
    let evaluated = evaluation_range(n, max_order, accuracy);
    let count = evaluated.len() as f64;
    let mean = |f: &dyn Fn(usize) -> f64| evaluated.clone().map(f).sum::<f64>() / count;
    let max_y = evaluated.clone().map(|k| study.truth[0][k].abs()).fold(0.0, f64::max);
    let columns = study
        .estimates
        .iter()
        .map(|column| MseColumn {
            stencil: column.stencil,
            entries: (1..=max_order)
                .map(|d| {
                    let estimator = FloatStencil::new(column.stencil, d, accuracy, h);
                    let estimates = &column.orders[d];
                    let truth = &study.truth[d];
                    let mse = mean(&|k| {
                        let e = estimates[k].expect("the evaluated samples have every estimate") - truth[k];
                        e * e
                    });
                    let truncation = mean(&|k| {
                        let e =
                            estimator.leading_coefficient * signal_derivative(estimator.leading_order, study.times[k]);
                        e * e
                    });
                    let roundoff = f64::EPSILON * estimator.abs_weight_sum * max_y;
                    MseEntry { mse, truncation, roundoff }
                })
                .collect(),
        })
        .collect();
    MseTable { h: h.clone(), accuracy, duration, max_order, samples: n, evaluated, columns }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::q;

    #[test]
    fn closed_form_derivatives_match_difference_quotients() {
        // Central quotients of the closed forms, with h small enough for the
        // O(h²) error and large enough for round-off not to matter.
        let h = 1e-5;
        for d in 0..8 {
            for &t in &[0.0, 1.3, 4.7, 9.9] {
                let quotient = (signal_derivative(d, t + h) - signal_derivative(d, t - h)) / (2.0 * h);
                let exact = signal_derivative(d + 1, t);
                assert!((quotient - exact).abs() < 1e-6 * (1.0 + exact.abs()), "d={d} t={t}");
            }
        }
        for &t in &[0.5f64, 2.0, 7.3, 10.0] {
            let plain = t.sin() + 3.0 * (t / 10.0).cos() + t * t * t / 100.0;
            assert!((signal(t) - plain).abs() <= 8.0 * f64::EPSILON * plain.abs(), "t={t}");
        }
    }

    /// `Σ_{n ≥ start, n ≡ start mod 2} (−1)^((n−start)/2) x^n / n!`: sine
    /// (start 1) or cosine (start 0), summed exactly until the terms are
    /// below 10⁻⁴⁰.
    fn taylor(x: &Rational, start: u32) -> Rational {
        let mut term = if start == 0 { Rational::one() } else { x.clone() };
        let mut sum = Rational::zero();
        let tiny = Rational::new(1.into(), num_bigint::BigInt::from(10u32).pow(40));
        let mut n = start;
        while term.abs() > tiny || n < 4 {
            sum += &term;
            term = -term * x * x / Rational::from_integer(((n + 1) * (n + 2)).into());
            n += 2;
        }
        sum
    }

    #[test]
    fn samples_are_the_correctly_rounded_signal_at_exact_times() {
        // The reference evaluates eq. 4.13 at k/100 in exact arithmetic by
        // Taylor series, independent of the platform's sin and cos.
        let h = q("1/100");
        let samples = sample_signal(&h, 1001);
        // Every tenth sample: all within an ulp, and most correctly rounded
        // (85 of 101 here, against 55 for plain f64 evaluation).
        let mut correctly_rounded = 0;
        for k in (0..1001).step_by(10) {
            let t = &h * Rational::from_integer(k.into());
            let ten = Rational::from_integer(10.into());
            let exact = taylor(&t, 1)
                + Rational::from_integer(3.into()) * taylor(&(&t / &ten), 0)
                + &t * &t * &t / Rational::from_integer(100.into());
            let reference = to_f64(&exact);
            let ulp = f64::from_bits(reference.to_bits() + 1) - reference;
            assert!((samples[k] - reference).abs() <= ulp, "k={k}: {} vs {reference}", samples[k]);
            correctly_rounded += usize::from(samples[k] == reference);
        }
        assert!(correctly_rounded >= 75, "{correctly_rounded} of 101 correctly rounded");
    }

    #[test]
    fn backward_third_derivative_of_a_cubic_is_exact_up_to_round_off() {
        // y = 2t³ − t² + 3t + 1 has y''' = 12 everywhere; the 4-sample backward
        // stencil (o = 1) is exact on cubics, so only rounding remains:
        // ε·Σ|w|·max|y| / h³ with Σ|w| = 8.
        let h = q("1/100");
        let times = sample_times(&h, 501);
        let samples: Vec<f64> = times.iter().map(|&t| ((2.0 * t - 1.0) * t + 3.0) * t + 1.0).collect();
        let estimator = FloatStencil::new(Stencil::Backward, 3, 1, &h);
        assert_eq!(estimator.offsets, [-3, -2, -1, 0]);
        assert_eq!(estimator.weights, [-1e6, 3e6, -3e6, 1e6]);
        let max_y = samples.iter().fold(0.0f64, |m, y| m.max(y.abs()));
        let bound = 4.0 * f64::EPSILON * 8.0 * max_y * 1e6;
        let series = estimator.series(&samples);
        assert!(series[..3].iter().all(Option::is_none));
        for (k, estimate) in series.iter().enumerate().skip(3) {
            let e = estimate.unwrap();
            assert!((e - 12.0).abs() <= bound, "k={k}: {e}");
        }
    }

    #[test]
    fn first_derivative_mse_is_the_taylor_leading_term() {
        let table = mse_table(&q("0.01"), 1, DURATION, STUDY_MAX_ORDER);
        let backward = table.mse(Stencil::Backward)[0];
        // Thesis table 4.2: 0.0124·10⁻³.
        assert!(backward > 0.0124e-3 / 2.0 && backward < 0.0124e-3 * 2.0, "{backward}");
        // Taylor: (y_k − y_{k−1})/h = y' − (h/2) y'' + O(h²), so the MSE is
        // mean((h/2 · y'')²) over the same samples, computed here from the
        // closed form alone.
        let h = 0.01;
        let times = sample_times(&q("0.01"), table.samples);
        let taylor = table.evaluated.clone().map(|k| (h / 2.0 * signal_derivative(2, times[k])).powi(2)).sum::<f64>()
            / table.evaluated.len() as f64;
        assert!((backward / taylor - 1.0).abs() < 0.1, "MSE {backward} vs Taylor {taylor}");
        let entry = table.column(Stencil::Backward).entries[0];
        assert!((entry.truncation / taylor - 1.0).abs() < 1e-9);
        assert!(!entry.roundoff_dominated());
    }

    #[test]
    fn evaluated_samples_follow_listing_b5() {
        // skip = p + o in Matlab's 1-based indices: keep skip..=N−skip+1.
        assert_eq!(evaluation_range(1001, 6, 1), 6..995);
        assert_eq!(evaluation_range(1001, 6, 2), 7..994);
        assert_eq!(evaluation_range(10001, 6, 1).len(), 9989);
        assert!(evaluation_range(10, 6, 1).is_empty());
        let table = mse_table(&q("0.01"), 2, DURATION, STUDY_MAX_ORDER);
        assert_eq!((table.samples, table.evaluated.clone()), (1001, 7..994));
    }

    #[test]
    fn missing_estimates_are_where_the_stencil_does_not_fit() {
        let study = derivative_estimates(&q("0.01"), 1, 1.0, 6, None).unwrap();
        let n = study.times.len();
        assert_eq!(n, 101);
        for column in &study.estimates {
            for (d, series) in column.orders.iter().enumerate() {
                let offsets = column.stencil.offsets(d, 1);
                let (lo, hi) = (offsets[0], *offsets.last().unwrap());
                for (k, value) in series.iter().enumerate() {
                    let fits = k as i64 + lo >= 0 && k as i64 + hi < n as i64;
                    assert_eq!(value.is_some(), fits, "{} d={d} k={k}", column.stencil);
                }
            }
        }
        // Backward order d first appears at sample d + o − 1, as in listing B.4.
        let backward = &study.estimates[0];
        assert_eq!(backward.stencil, Stencil::Backward);
        assert_eq!(backward.orders[6].iter().position(Option::is_some), Some(6));
    }

    #[test]
    fn central_first_order_leading_term() {
        // (y_{k+1} − y_{k−1}) / 2h = y' + h²/6 y''' + …
        let e = FloatStencil::new(Stencil::Central, 1, 1, &q("0.01"));
        assert_eq!(e.leading_order, 3);
        assert!((e.leading_coefficient - 1e-4 / 6.0).abs() < 1e-18);
        // Symmetry removes the odd moment: the 3-point second difference is O(h²).
        let e = FloatStencil::new(Stencil::Central, 2, 1, &q("0.01"));
        assert_eq!(e.leading_order, 4);
        assert!((e.leading_coefficient - 1e-4 / 12.0).abs() < 1e-18);
    }

    #[test]
    fn noise_is_added_to_the_samples() {
        let noise = ColouredNoise { sigma: std::vec![1e-3], smoothness: 0.5, seed: 1 };
        let clean = derivative_estimates(&q("0.01"), 1, 2.0, 2, None).unwrap();
        let noisy = derivative_estimates(&q("0.01"), 1, 2.0, 2, Some(&noise)).unwrap();
        assert_eq!(clean.truth, noisy.truth);
        let z = noise.generate(0.01, 201).unwrap();
        assert_eq!(noisy.samples.len(), 201);
        for ((noisy, clean), z) in noisy.samples.iter().zip(&clean.samples).zip(z.channel(0)) {
            assert_eq!(*noisy, clean + z);
        }
    }
}
