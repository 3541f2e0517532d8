//! The f32 rounding error of the generalised output ỹ, bounded exactly at
//! compile time (`scalar: f32`).
//!
//! The finite-difference gains `1/h^d` amplify rounding: at h = 1 ms and
//! d = 3, a rounding of `u·|y|` in each sample (u = 2⁻²⁴ in f32) becomes
//! an error of thousands in y⁽³⁾. A single-precision agent therefore forms
//! ỹ by recursive differences (thesis eq. 4.12): the samples of the
//! stencil's grid, their differences, the differences of those, …, and each
//! order as a weighted sum of the differences of its own level
//! ([`RecursiveDifferences`]) — neighbouring samples of a smooth signal are
//! close, so their difference loses nothing, and the large gain multiplies
//! one small number instead of amplifying the rounding of each large
//! product. [`rounding_bounds`] bounds the error of that evaluation order
//! for every sample within the declared output range, by a standard forward
//! error analysis in exact rationals, and [`check_rounding`] compares it
//! with the standard deviation the agent's observation precision assigns to
//! each order: above [`REFUSAL_PERCENT`] of it, the f32 agent would see
//! mostly its own rounding in that order.

use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;

use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, Signed, Zero};

use crate::spec::error::SpecError;
use crate::spec::ranges::OutputRange;
use crate::{to_f32, Matrix, Rational};

/// The largest rounding error of an order of ỹ, in percent of the standard
/// deviation the observation precision assigns to it, that a `scalar: f32`
/// agent accepts.
pub const REFUSAL_PERCENT: u32 = 10;

/// The unit roundoff of f32, `2⁻²⁴`: every f32 operation's result is within
/// `u·|exact result|` of the exact result of its operands.
pub fn unit_roundoff_f32() -> Rational {
    Rational::new(BigInt::one(), BigInt::one() << 24u32)
}

/// A difference matrix `E ⊗ I_q` (rows divided by `h^d`) in recursive
/// form: the samples `step` apart that any row reads (the grid, `points`
/// of them, oldest first, ending at the newest sample of the window), and
/// each row as weights over the differences of one level of the grid.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecursiveDifferences {
    /// Samples between neighbouring grid points (the stencil's stride).
    pub step: usize,
    /// Grid points; grid point `k` is window sample `window_len − 1 − (points − 1 − k)·step`.
    pub points: usize,
    /// Samples in the window.
    pub window_len: usize,
    /// One entry per row of the matrix (row `d·q + i` is output i's order d).
    pub rows: Vec<RecursiveRow>,
}

/// One row of a [`RecursiveDifferences`]: `Σ_j weights[j] · Δ^level_j`,
/// where `Δ⁰_j` is grid point j of the row's output and
/// `Δ^k_j = Δ^(k−1)_(j+1) − Δ^(k−1)_j`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecursiveRow {
    /// The output (channel) the row reads.
    pub output: usize,
    /// The level of the differences it weighs: the row's derivative order
    /// (or lower, for a row that does not annihilate lower polynomials).
    pub level: usize,
    /// The weights, one per difference of that level, oldest first.
    pub weights: Vec<Rational>,
}

impl RecursiveDifferences {
    /// The recursive form of `difference` (`q` outputs, a window of
    /// `window_len` samples stored oldest first, sample j's output i at
    /// column `j·q + i`). Exact: `expand` gives back `difference`.
    pub fn new(difference: &Matrix, q: usize) -> Self {
        Self::choosing(difference, q, |levels| levels.len() - 1)
    }

    /// The recursive form of `difference` whose rounding for outputs in
    /// `range` is least: each row at the level of differences (from the
    /// samples themselves up to its derivative order) with the smallest
    /// [`row_rounding`] bound.
    pub fn for_range(difference: &Matrix, q: usize, range: &OutputRange) -> Self {
        let u = unit_roundoff_f32();
        let mut output = 0;
        let q_ = q.max(1);
        let mut row = 0;
        Self::choosing(difference, q, |levels| {
            output = row % q_;
            row += 1;
            let (lo, hi) = (&range.min[output], &range.max[output]);
            let errors: Vec<Rational> = levels
                .iter()
                .enumerate()
                .map(|(level, weights)| {
                    row_rounding(&RecursiveRow { output, level, weights: weights.clone() }, lo, hi, &u)
                })
                .collect();
            (0..levels.len()).min_by(|&a, &b| errors[a].cmp(&errors[b]).then(b.cmp(&a))).unwrap_or(0)
        })
    }

    /// The recursive form with each row at the level `choose` picks among
    /// the weights of every level it can be written at (index = level).
    fn choosing(difference: &Matrix, q: usize, mut choose: impl FnMut(&[Vec<Rational>]) -> usize) -> Self {
        let window_len = difference.cols() / q.max(1);
        let newest = window_len.saturating_sub(1);
        let step = (0..difference.rows())
            .flat_map(|r| difference.row(r).iter().enumerate().filter(|(_, v)| !v.is_zero()).map(|(c, _)| c / q))
            .fold(0usize, |g, j| g.gcd(&(newest - j)))
            .max(1);
        let points = newest / step + 1;
        let grid = |k: usize| newest - (points - 1 - k) * step;
        let rows = (0..difference.rows())
            .map(|r| {
                let output = r % q.max(1);
                let order = r / q.max(1);
                let mut weights: Vec<Rational> =
                    (0..points).map(|k| difference.row(r)[grid(k) * q + output].clone()).collect();
                let mut levels = Vec::new();
                // Σ_j b_j Δ_j = Σ_i x_i (b_(i−1) − b_i): the weights of one level
                // up are minus the running sums, when their total is zero.
                loop {
                    let total_zero = weights.iter().sum::<Rational>().is_zero();
                    levels.push(weights.clone());
                    if levels.len() > order || !total_zero || weights.len() < 2 {
                        break;
                    }
                    let mut running = Rational::zero();
                    weights = weights[..weights.len() - 1]
                        .iter()
                        .map(|w| {
                            running += w;
                            -running.clone()
                        })
                        .collect();
                }
                let level = choose(&levels).min(levels.len() - 1);
                RecursiveRow { output, level, weights: levels.swap_remove(level) }
            })
            .collect();
        RecursiveDifferences { step, points, window_len, rows }
    }

    /// The window sample that grid point `k` is.
    pub fn grid_sample(&self, k: usize) -> usize {
        self.window_len - 1 - (self.points - 1 - k) * self.step
    }

    /// The matrix this form evaluates, for `q` outputs: the weights pushed
    /// back down to the samples.
    pub fn expand(&self, q: usize) -> Matrix {
        let mut m = Matrix::zeros(self.rows.len(), self.window_len * q);
        for (r, row) in self.rows.iter().enumerate() {
            let mut weights = row.weights.clone();
            for _ in 0..row.level {
                // c_i = b_(i−1) − b_i.
                let len = weights.len() + 1;
                weights = (0..len)
                    .map(|i| {
                        let before = if i > 0 { weights[i - 1].clone() } else { Rational::zero() };
                        let at = weights.get(i).cloned().unwrap_or_else(Rational::zero);
                        before - at
                    })
                    .collect();
            }
            let mut entries: Vec<Rational> = m.row(r).to_vec();
            for (k, w) in weights.into_iter().enumerate() {
                entries[self.grid_sample(k) * q + row.output] = w;
            }
            let mut rows: Vec<Vec<Rational>> = m.row_iter().map(<[Rational]>::to_vec).collect();
            rows[r] = entries;
            m = Matrix::from_rows(rows);
        }
        m
    }
}

/// The bound on one order of one output.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OrderBound {
    /// The output.
    pub output: usize,
    /// The derivative order d.
    pub order: usize,
    /// The largest absolute f32 rounding error of ỹ's entry, exactly.
    pub error: Rational,
    /// The variance the observation precision assigns to it: the diagonal
    /// entry of `Π_z⁻¹`.
    pub variance: Rational,
}

impl OrderBound {
    /// The error in percent of the standard deviation, `100·error/√variance`.
    pub fn percent(&self) -> f64 {
        let ratio = crate::to_f64(&(&self.error * &self.error / &self.variance));
        100.0 * ratio.sqrt()
    }

    /// Whether the error is within [`REFUSAL_PERCENT`] of the standard
    /// deviation, decided exactly: `100·error² ≤ (percent/10)²·variance·…`.
    pub fn acceptable(&self) -> bool {
        let limit = Rational::new(BigInt::from(REFUSAL_PERCENT), BigInt::from(100));
        &self.error * &self.error <= &limit * &limit * &self.variance
    }
}

/// The largest f32 rounding error of every entry of ỹ evaluated in the
/// recursive form `form`, for samples within `range`, next to the variance
/// `Π_z⁻¹` assigns to it (`observation_precision`, `q(p+1)` square): the
/// [`row_rounding`] of each row.
pub fn rounding_bounds(
    form: &RecursiveDifferences,
    range: &OutputRange,
    observation_precision: &Matrix,
) -> Result<Vec<OrderBound>, crate::SingularMatrix> {
    let u = unit_roundoff_f32();
    let covariance = observation_precision.inverse()?;
    let q = range.min.len().max(1);
    let bounds = form
        .rows
        .iter()
        .enumerate()
        .map(|(r, row)| {
            let error = row_rounding(row, &range.min[row.output], &range.max[row.output], &u);
            OrderBound { output: row.output, order: r / q, error, variance: covariance.row(r)[r].clone() }
        })
        .collect();
    Ok(bounds)
}

/// The largest f32 rounding error of one row of a recursive form for
/// samples in `[lo, hi]`, with unit roundoff `u`.
///
/// With `M` the largest of |lo|, |hi| and `R = hi − lo`: a sample is the
/// rounding of a real value, off by at most `u·M` (level 0, magnitude at
/// most M); a difference of level k ≥ 1 is at most `2^(k−1)·R` exactly, and
/// its computed value is off by at most twice its operands' error plus `u`
/// times its computed magnitude. Each term `±ŵ·Δ` adds the rounding of its
/// f32 weight (exactly `|ŵ − w|` times the magnitude), the operand's error
/// times `|ŵ|`, and `u·|ŵ|·|computed operand|` for the product (none for a
/// weight ±1). The terms are summed pairwise, as
/// `activeinf_codegen`'s balanced sums are (`((t0 + t1) + (t2 + t3)) + …`),
/// each addition adding `u` times its computed magnitude.
pub fn row_rounding(row: &RecursiveRow, lo: &Rational, hi: &Rational, u: &Rational) -> Rational {
    let two = Rational::from_integer(BigInt::from(2));
    let largest = if lo.abs() > hi.abs() { lo.abs() } else { hi.abs() };
    // Level 0, then each level of differences: (magnitude, error).
    let (mut magnitude, mut error) = (largest.clone(), u * &largest);
    for k in 1..=row.level {
        magnitude = if k == 1 { hi - lo } else { &magnitude * &two };
        let operands = &two * &error;
        error = &operands + u * (&magnitude + &operands);
    }
    let operand = &magnitude + &error;
    // (bound on the computed magnitude, bound on the error) of each term, then of each pairwise sum.
    let mut terms: Vec<(Rational, Rational)> = row
        .weights
        .iter()
        .filter(|w| !w.is_zero())
        .map(|w| {
            let rounded = Rational::from_float(f64::from(to_f32(w))).unwrap_or_else(|| w.clone());
            let weight = rounded.abs();
            let mut term_error = (&rounded - w).abs() * &magnitude + &weight * &error;
            let mut computed = &weight * &operand;
            if !weight.is_one() {
                term_error += u * &computed;
                computed += u * &computed;
            }
            (computed, term_error)
        })
        .collect();
    while terms.len() > 1 {
        let mut paired = Vec::with_capacity(terms.len().div_ceil(2));
        let mut it = terms.into_iter();
        while let Some((va, ea)) = it.next() {
            paired.push(match it.next() {
                Some((vb, eb)) => {
                    let sum = va + vb;
                    let rounding = u * &sum;
                    (&sum + &rounding, ea + eb + rounding)
                }
                None => (va, ea),
            });
        }
        terms = paired;
    }
    terms.pop().map_or_else(Rational::zero, |(_, e)| e)
}

/// Refuses a single-precision agent whose rounding of some order of ỹ
/// exceeds [`REFUSAL_PERCENT`] of its standard deviation, with the numbers
/// and what would help; otherwise the bounds of every order.
pub fn check_rounding(
    form: &RecursiveDifferences,
    range: &OutputRange,
    observation_precision: &Matrix,
) -> Result<Vec<OrderBound>, SpecError> {
    let bounds = rounding_bounds(form, range, observation_precision).map_err(|_| {
        SpecError::new("scalar", "the observation precision is singular", "a positive definite observation precision")
    })?;
    let worst = bounds.iter().filter(|b| !b.acceptable()).max_by(|a, b| a.percent().total_cmp(&b.percent()));
    let Some(worst) = worst else { return Ok(bounds) };
    // The error of order d falls like 1/stride^d: the factor that would bring every order under the limit.
    let factor = bounds
        .iter()
        .filter(|b| !b.acceptable())
        .map(|b| (b.percent() / f64::from(REFUSAL_PERCENT)).powf(1.0 / b.order.max(1) as f64).ceil().max(2.0) as usize)
        .max()
        .unwrap_or(2);
    let (lo, hi) = (&range.min[worst.output], &range.max[worst.output]);
    let orders: Vec<String> = bounds
        .iter()
        .filter(|b| !b.acceptable())
        .map(|b| format!("y{}⁽{}⁾ {:.0} %", b.output, b.order, b.percent()))
        .collect();
    Err(SpecError::new(
        "scalar",
        format!(
            "with `scalar: f32` the rounding of order {d} of output {o} can reach {e:.3e} for outputs in [{lo}, {hi}], \
             {p:.0} % of the standard deviation {s:.3e} that the observation precision assigns to it (refused above \
             {limit} %; over the limit: {list})",
            d = worst.order,
            o = worst.output,
            e = crate::to_f64(&worst.error),
            lo = crate::to_f64(lo),
            hi = crate::to_f64(hi),
            p = worst.percent(),
            s = crate::to_f64(&worst.variance).sqrt(),
            limit = REFUSAL_PERCENT,
            list = orders.join(", "),
        ),
        format!(
            "samples farther apart (about {factor}× the `stride`: the error of order d falls like 1/stride^d), \
             `stencil: least_squares` over a longer `window`, a longer `sample_time`, a narrower `output_range`, \
             or `scalar: f64`"
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::covariance::generalised_precision;
    use crate::stencil::{DifferenceMatrix, Stencil};
    use crate::test_support::r;
    use alloc::vec;

    fn range(lo: i64, hi: i64) -> OutputRange {
        OutputRange { min: vec![r(lo, 1)], max: vec![r(hi, 1)] }
    }

    fn thesis_precision(p: usize) -> Matrix {
        generalised_precision(p, &r(1, 10), &[r(1, 20)]).unwrap()
    }

    #[test]
    fn the_recursive_form_evaluates_the_same_matrix() {
        let h = r(1, 1000);
        let matrices = [
            (DifferenceMatrix::new(Stencil::Backward, 3, 1), 1),
            (DifferenceMatrix::strided(Stencil::Backward, 3, 1, 6), 1),
            (DifferenceMatrix::new(Stencil::Central, 4, 2), 2),
            (DifferenceMatrix::new(Stencil::Forward, 2, 3), 1),
            (DifferenceMatrix::least_squares(3, 4, 12), 2),
        ];
        for (e, q) in matrices {
            let m = e.for_channels(&h, q);
            let form = RecursiveDifferences::new(&m, q);
            assert_eq!(form.expand(q), m);
            for (r, row) in form.rows.iter().enumerate() {
                assert_eq!(row.level, r / q, "row {r}: every order annihilates the polynomials below it");
            }
        }
    }

    #[test]
    fn a_backward_stencil_is_one_difference_over_its_stride() {
        // Row d of backward differences of accuracy 1 over samples s apart
        // is the d-th difference of the grid, divided by (s h)^d.
        for stride in [1, 4, 7] {
            let m = DifferenceMatrix::strided(Stencil::Backward, 3, 1, stride).for_channels(&r(1, 1000), 1);
            let form = RecursiveDifferences::new(&m, 1);
            assert_eq!((form.step, form.points), (stride, 4));
            for (d, row) in form.rows.iter().enumerate() {
                let gain = r(1000, stride as i64).pow(d as i32);
                assert_eq!(row.weights.last(), Some(&gain), "order {d}, stride {stride}");
                assert!(row.weights[..row.weights.len() - 1].iter().all(Zero::is_zero));
            }
        }
    }

    #[test]
    fn the_variance_is_that_of_the_noise_derivatives() {
        // σ² (2d−1)!!/(2s²)^d for s = 1/10, σ = 1/20: the diagonal of S ⊗ Σ.
        let m = DifferenceMatrix::new(Stencil::Backward, 3, 1).for_channels(&r(1, 1000), 1);
        let form = RecursiveDifferences::new(&m, 1);
        let bounds = rounding_bounds(&form, &range(0, 2), &thesis_precision(3)).unwrap();
        let expected = [r(1, 400), r(50, 400), r(3 * 2500, 400), r(15 * 125_000, 400)];
        for (b, v) in bounds.iter().zip(expected) {
            assert_eq!(b.variance, v, "order {}", b.order);
        }
    }

    /// ỹ evaluated in f32 as a `scalar: f32` agent does: samples rounded to
    /// f32, differences level by level, weights rounded, sums pairwise.
    fn evaluate_f32(form: &RecursiveDifferences, samples: &[f32]) -> Vec<f32> {
        let grid: Vec<f32> = (0..form.points).map(|k| samples[form.grid_sample(k)]).collect();
        let mut levels = vec![grid];
        while levels.len() < form.points {
            let last = levels.last().unwrap();
            levels.push(last.windows(2).map(|w| w[1] - w[0]).collect());
        }
        form.rows
            .iter()
            .map(|row| {
                let mut terms: Vec<f32> = row
                    .weights
                    .iter()
                    .zip(&levels[row.level])
                    .filter(|(w, _)| !w.is_zero())
                    .map(|(w, &x)| {
                        let weight = to_f32(&w.abs());
                        let term = if weight == 1.0 { x } else { weight * x };
                        if w.is_negative() {
                            -term
                        } else {
                            term
                        }
                    })
                    .collect();
                // Pairwise: ((t0 + t1) + (t2 + t3)) + …
                while terms.len() > 1 {
                    terms = terms.chunks(2).map(|c| c.iter().sum()).collect();
                }
                terms.first().copied().unwrap_or(0.0)
            })
            .collect()
    }

    #[test]
    fn the_bound_holds_and_is_not_loose() {
        let h = r(1, 1000);
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for (e, p, lo, hi) in [
            (DifferenceMatrix::new(Stencil::Backward, 3, 1), 3, 0, 3),
            (DifferenceMatrix::strided(Stencil::Backward, 3, 1, 8), 3, -2, 3),
            (DifferenceMatrix::new(Stencil::Central, 2, 2), 2, -5, -1),
            (DifferenceMatrix::least_squares(3, 3, 16), 3, -1, 1),
        ] {
            let m = e.for_channels(&h, 1);
            let highest = RecursiveDifferences::new(&m, 1);
            let form = RecursiveDifferences::for_range(&m, 1, &range(lo, hi));
            assert_eq!(form.expand(1), m);
            let bounds = rounding_bounds(&form, &range(lo, hi), &thesis_precision(p)).unwrap();
            let at_highest = rounding_bounds(&highest, &range(lo, hi), &thesis_precision(p)).unwrap();
            assert!(bounds.iter().zip(&at_highest).all(|(b, h)| b.error <= h.error), "the least bound is chosen");
            let mut largest = vec![0.0f64; bounds.len()];
            for trial in 0..300 {
                // Random, alternating extremes, and a slow ramp, all within the range.
                let exact: Vec<Rational> = (0..form.window_len)
                    .map(|j| {
                        state ^= state << 13;
                        state ^= state >> 7;
                        state ^= state << 17;
                        let unit = r((state >> 11) as i64 % 1_000_001, 1_000_000);
                        let t = match trial % 3 {
                            0 => unit,
                            1 => r((j % 2) as i64, 1),
                            _ => (r(j as i64, form.window_len as i64) + unit * r(1, 1_000_000)).min(r(1, 1)),
                        };
                        r(lo, 1) + t * r(hi - lo, 1)
                    })
                    .collect();
                let samples: Vec<f32> = exact.iter().map(to_f32).collect();
                let computed = evaluate_f32(&form, &samples);
                let truth = m.mul_vec(&exact);
                for ((b, c), t) in bounds.iter().zip(computed).zip(truth) {
                    let error = (Rational::from_float(c as f64).unwrap() - t).abs();
                    assert!(error <= b.error, "order {}: error {error} above the bound {}", b.order, b.error);
                    largest[b.order] = largest[b.order].max(crate::to_f64(&error));
                }
            }
            for (b, seen) in bounds.iter().zip(largest) {
                let bound = crate::to_f64(&b.error);
                assert!(
                    seen >= bound / 100.0,
                    "order {}: the bound {bound:e} is far above the error seen, {seen:e}",
                    b.order
                );
            }
        }
    }

    #[test]
    fn the_thesis_agent_is_refused_at_1_ms_and_accepted_with_a_stride() {
        let precision = thesis_precision(3);
        let form = |stride| {
            let m = DifferenceMatrix::strided(Stencil::Backward, 3, 1, stride).for_channels(&r(1, 1000), 1);
            RecursiveDifferences::new(&m, 1)
        };
        let refused = check_rounding(&form(1), &range(0, 3), &precision).unwrap_err();
        assert_eq!(refused.key.as_str(), "scalar");
        assert!(refused.problem.contains("order 3 of output 0"), "{}", refused.problem);
        assert!(refused.expected.contains("stride"), "{}", refused.expected);
        let accepted = check_rounding(&form(16), &range(0, 3), &precision).unwrap();
        assert!(accepted.iter().all(OrderBound::acceptable));
        // The error of y''' falls like 1/stride³.
        let [one, two] = [1, 2].map(|s| rounding_bounds(&form(s), &range(0, 3), &precision).unwrap()[3].error.clone());
        assert_eq!(one / two, r(8, 1));
    }
}
