//! The compile-time check of the exponential update (`integrator:
//! exponential`): the f64 `Ψ = ∫₀ʰ e^{Jτ} dτ` that the generated agent forms
//! for its default learning rates, from its correctly rounded constants and
//! by the runtime's own routine, against a reference from the exact
//! rational generator.
//!
//! The reference is the Taylor series of `X = M / 2^s` for the augmented
//! matrix `M = [[Jh, hI], [0, 0]]` (exact), with `s` the least such that
//! `‖X‖∞ ≤ 1/2`, truncated once a term's norm is below `2^-(F-8)`, which
//! bounds the remainder by the same (each further term is at most a
//! quarter of the one before), then squared `s` times. It is computed in
//! fixed point with `F = 192` fraction bits (entries rounded to nearest), so
//! that hundreds of squarings stay cheap; its error is far below the
//! tolerance. The agent is refused if an entry of its Ψ differs from the
//! reference by more than [`TOLERANCE`] times the largest entry of the
//! reference, at any order.

use activeinf_exact::agent_model::FlowGenerator;
use activeinf_exact::{to_f64, Matrix, Rational};
use activeinf_runtime::agent::LearningRates;
use activeinf_runtime::exponential::{flow_of_parts_into, flow_scratch_len};
use num_bigint::BigInt;
use num_traits::{One, Signed, Zero};

/// The largest difference allowed between an entry of the f64 Ψ and the
/// reference, relative to the reference's largest entry. Each of the `s`
/// squarings of the f64 routine costs a few units of roundoff times the
/// generator's conditioning: the stiff DC motor of
/// `examples/configs/dc_motor_speed.toml` differs by 5.3e-9 at p = 2.
pub const TOLERANCE: f64 = 1e-6;

/// Fraction bits of the fixed-point reference.
const FRACTION_BITS: u32 = 192;

/// A square matrix of fixed-point numbers (`value · 2^-FRACTION_BITS`), row-major.
struct Fixed {
    size: usize,
    entries: Vec<BigInt>,
}

impl Fixed {
    fn identity(size: usize) -> Fixed {
        let one = BigInt::one() << FRACTION_BITS;
        Fixed {
            size,
            entries: (0..size * size)
                .map(|i| if i / size == i % size { one.clone() } else { BigInt::zero() })
                .collect(),
        }
    }

    /// `q · 2^-shift`, rounded to nearest.
    fn of(m: &Matrix, shift: u32) -> Fixed {
        let size = m.rows();
        let entries = m
            .row_iter()
            .flat_map(|row| {
                row.iter().map(|q| rounded(&(q.numer() << FRACTION_BITS), &(q.denom() << shift))).collect::<Vec<_>>()
            })
            .collect();
        Fixed { size, entries }
    }

    fn mul(&self, other: &Fixed) -> Fixed {
        let n = self.size;
        let mut entries = Vec::with_capacity(n * n);
        let half = BigInt::one() << (FRACTION_BITS - 1);
        for r in 0..n {
            for c in 0..n {
                let mut sum = BigInt::zero();
                for k in 0..n {
                    let (a, b) = (&self.entries[r * n + k], &other.entries[k * n + c]);
                    if !a.is_zero() && !b.is_zero() {
                        sum += a * b;
                    }
                }
                entries.push((sum + &half) >> FRACTION_BITS);
            }
        }
        Fixed { size: n, entries }
    }

    /// The largest row sum of magnitudes, in units of `2^-FRACTION_BITS`.
    fn norm(&self) -> BigInt {
        let n = self.size;
        (0..n)
            .map(|r| self.entries[r * n..(r + 1) * n].iter().map(|v| v.abs()).sum::<BigInt>())
            .max()
            .unwrap_or_default()
    }
}

/// `numerator / denominator` rounded to the nearest integer (halves away from zero).
fn rounded(numerator: &BigInt, denominator: &BigInt) -> BigInt {
    Rational::new(numerator.clone(), denominator.clone()).round().to_integer()
}

/// `exp(M)`'s top-right `n × n` block for `M = [[Jh, hI], [0, 0]]`, from the
/// exact `j` (`n × n`), in f64.
pub fn reference_flow(j: &Matrix, h: &Rational) -> Vec<f64> {
    let n = j.rows();
    let m = 2 * n;
    let mut augmented = Matrix::zeros(m, m);
    augmented.set_block(0, 0, &j.scale(h));
    augmented.set_block(0, n, &Matrix::identity(n).scale(h));
    // The least s with ‖M‖∞ / 2^s ≤ 1/2.
    let norm = (0..m)
        .map(|r| augmented.row_iter().nth(r).map_or(Rational::zero(), |row| row.iter().map(|q| q.abs()).sum()))
        .max()
        .unwrap_or_default();
    let mut squarings = 0u32;
    let mut scaled = norm;
    let half = Rational::new(1.into(), 2.into());
    while scaled > half {
        scaled /= Rational::from_integer(2.into());
        squarings += 1;
    }
    let x = Fixed::of(&augmented, squarings);
    let mut sum = Fixed::identity(m);
    let mut term = Fixed::identity(m);
    let small = BigInt::one() << 8;
    for k in 1u32.. {
        term = term.mul(&x);
        let k = BigInt::from(k);
        for v in &mut term.entries {
            *v = rounded(v, &k);
        }
        for (s, t) in sum.entries.iter_mut().zip(&term.entries) {
            *s += t;
        }
        if term.norm() < small {
            break;
        }
    }
    for _ in 0..squarings {
        sum = sum.mul(&sum);
    }
    let scale = BigInt::one() << FRACTION_BITS;
    let mut out = Vec::with_capacity(n * n);
    for r in 0..n {
        for c in 0..n {
            out.push(to_f64(&Rational::new(sum.entries[r * m + n + c].clone(), scale.clone())));
        }
    }
    out
}

/// The entries of `[μ̃; ũ]` an order uses: μ̃'s first `n(k+1)`, ũ's first `l(k+1)`.
fn active(n: usize, l: usize, p: usize, k: usize) -> Vec<usize> {
    let np = n * (p + 1);
    (0..n * (k + 1)).chain(np..np + l * (k + 1)).collect()
}

/// The f64 Ψ of one embedding order is too far from the exact series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowMismatch {
    /// The embedding order whose Ψ failed.
    pub order: usize,
    /// The largest difference from the exact series, relative to the
    /// series' largest entry (NaN or ∞ when Ψ is not finite).
    pub relative: f64,
}

impl std::fmt::Display for FlowMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the exponential update's flow matrix Ψ at embedding order {}, formed in f64 for the default learning \
             rates, differs from the exact series by {:.3e} of its largest entry (the tolerance is {TOLERANCE:e}); \
             its generator is too ill-conditioned for f64: lower the learning rates, raise the noise σ or use \
             `integrator: euler`",
            self.order, self.relative
        )
    }
}

impl std::error::Error for FlowMismatch {}

/// Checks each order's f64 Ψ at the default rates; the error says at which
/// order and by how much it failed.
pub fn check(
    generators: &[FlowGenerator],
    (n, l, p): (usize, usize, usize),
    h: &Rational,
    (perception, action): (&Rational, &Rational),
) -> Result<(), FlowMismatch> {
    let rates = LearningRates { perception: to_f64(perception), action: to_f64(action) };
    for (k, g) in generators.iter().enumerate() {
        let size = g.base.rows();
        let rounded = |m: &Matrix| m.row_iter().flat_map(|row| row.iter().map(to_f64)).collect::<Vec<f64>>();
        let (base, mu, u) = (rounded(&g.base), rounded(&g.perception), rounded(&g.action));
        let mut psi = vec![0.0; size * size];
        let mut scratch = vec![0.0; size * size + flow_scratch_len(size)];
        flow_of_parts_into([&base, &mu, &u], size, rates, to_f64(h), &mut psi, &mut scratch);
        let used = active(n, l, p, k);
        let j = g.at(perception, action);
        let compact = Matrix::from_fn(used.len(), used.len(), |r, c| j[(used[r], used[c])].clone());
        let reference = reference_flow(&compact, h);
        let largest = reference.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut worst = 0.0f64;
        for (r, &i) in used.iter().enumerate() {
            for (c, &jj) in used.iter().enumerate() {
                let difference = (psi[i * size + jj] - reference[r * used.len() + c]).abs();
                worst = worst.max(if difference.is_nan() { f64::INFINITY } else { difference });
            }
        }
        if worst > TOLERANCE * largest || largest.is_nan() {
            return Err(FlowMismatch { order: k, relative: worst / largest });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use activeinf_exact::parse_rational;
    use activeinf_runtime::exponential::flow_integral_into;

    fn q(text: &str) -> Rational {
        parse_rational(text).unwrap()
    }

    fn matrix(rows: &[&[&str]]) -> Matrix {
        Matrix::from_rows(rows.iter().map(|r| r.iter().map(|t| q(t)).collect()).collect())
    }

    fn runtime_flow(j: &Matrix, h: f64) -> Vec<f64> {
        let n = j.rows();
        let values: Vec<f64> = j.row_iter().flat_map(|row| row.iter().map(to_f64)).collect();
        let mut out = vec![0.0; n * n];
        let mut scratch = vec![0.0; flow_scratch_len(n)];
        flow_integral_into(&values, n, h, &mut out, &mut scratch);
        out
    }

    /// The reference against closed forms: a scalar (`(e^{λh} − 1)/λ`) and
    /// a nilpotent generator (`[[h, h²/2], [0, h]]`, exact).
    #[test]
    fn the_reference_has_the_closed_forms() {
        let psi = reference_flow(&matrix(&[&["-11000"]]), &q("0.001"));
        let expected = (-11.0f64).exp_m1() / -11000.0;
        assert!((psi[0] - expected).abs() <= 2.0 * f64::EPSILON * expected, "{} vs {expected}", psi[0]);
        let psi = reference_flow(&matrix(&[&["0", "1"], &["0", "0"]]), &q("1/2"));
        assert_eq!(psi, [0.5, 0.125, 0.0, 0.5]);
    }

    /// The runtime's Padé exponential against the exact series, for
    /// generators with stiff, oscillating, defective and singular parts.
    #[test]
    fn the_runtime_exponential_agrees_with_the_exact_series() {
        let cases = [
            (matrix(&[&["-0.139", "175.1"], &["-56.15", "-11004"]]), "0.001"),
            (matrix(&[&["0", "-40"], &["40", "0"]]), "0.1"),
            (matrix(&[&["-3", "1", "0"], &["0", "-3", "1"], &["0", "0", "-3"]]), "0.7"),
            (matrix(&[&["-2", "0", "0"], &["1/3", "0", "0"], &["5", "-1", "0"]]), "0.25"),
        ];
        for (j, h) in cases {
            let reference = reference_flow(&j, &q(h));
            let runtime = runtime_flow(&j, to_f64(&q(h)));
            let largest = reference.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for (a, b) in runtime.iter().zip(&reference) {
                assert!((a - b).abs() <= 1e-13 * largest, "{j:?}: {runtime:?} vs {reference:?}");
            }
        }
    }
}
