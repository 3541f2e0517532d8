//! Temporal covariance of Gaussian-filtered noise and the generalised
//! precision (thesis §3.2–3.3, eq. 3.10–3.15, listing B.2).
//!
//! With `ρ(τ) = exp(−τ²/(4s²))`, the zero-lag derivatives are
//! `ρ^(2k)(0) = (−1)^k (2k−1)!! / (2s²)^k` and zero for odd orders, and
//! `S[r][c] = (−1)^r ρ^(r+c)(0)` — the convention of SPM's `spm_DEM_R.m`.

use num_bigint::BigInt;
use num_traits::{One, Zero};

use super::{Matrix, Rational, SingularMatrix};

/// `ρ^(order)(0)` for smoothness (kernel width) `s`.
pub fn autocorrelation_derivative(order: usize, s: &Rational) -> Rational {
    if order % 2 == 1 {
        return Rational::zero();
    }
    let k = order / 2;
    let mut double_factorial = BigInt::one();
    for m in (1..2 * k).step_by(2) {
        double_factorial *= m;
    }
    let two_s2 = Rational::from_integer(2.into()) * s * s;
    let mut value = Rational::from_integer(double_factorial) / num_traits::pow(two_s2, k);
    if k % 2 == 1 {
        value = -value;
    }
    value
}

/// The `(p+1) × (p+1)` temporal covariance `S(s²)` of eq. 3.12.
pub fn temporal_covariance(p: usize, s: &Rational) -> Matrix {
    Matrix::from_fn(p + 1, p + 1, |r, c| {
        let rho = autocorrelation_derivative(r + c, s);
        if r % 2 == 1 {
            -rho
        } else {
            rho
        }
    })
}

/// `S(s²)⁻¹`. S is positive definite for `s > 0`, so this never fails for
/// valid input; the error is kept for callers that pass arbitrary matrices.
pub fn temporal_precision(p: usize, s: &Rational) -> Result<Matrix, SingularMatrix> {
    temporal_covariance(p, s).inverse()
}

/// The generalised precision `Π = S(s²)⁻¹ ⊗ diag(σ_i²)⁻¹` of eq. 3.14, with
/// one standard deviation per channel.
pub fn generalised_precision(p: usize, s: &Rational, sigma: &[Rational]) -> Result<Matrix, SingularMatrix> {
    Ok(temporal_precision(p, s)?.kron(&channel_precision(sigma)?))
}

/// `diag(σ_i²)⁻¹`.
pub fn channel_precision(sigma: &[Rational]) -> Result<Matrix, SingularMatrix> {
    if sigma.iter().any(Zero::is_zero) {
        return Err(SingularMatrix);
    }
    let inv: alloc::vec::Vec<Rational> = sigma.iter().map(|s| (s * s).recip()).collect();
    Ok(Matrix::diagonal(&inv))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::r;

    #[test]
    fn zero_lag_derivatives_match_section_3_2_2() {
        // With 2s² = 1/50 (s = 1/10): ρ'' = −50, ρ⁽⁴⁾ = 3·50², ρ⁽⁶⁾ = −15·50³, ρ⁽¹⁰⁾ = −945·50⁵.
        let s = r(1, 10);
        assert_eq!(autocorrelation_derivative(0, &s), r(1, 1));
        assert_eq!(autocorrelation_derivative(2, &s), r(-50, 1));
        assert_eq!(autocorrelation_derivative(4, &s), r(3 * 2500, 1));
        assert_eq!(autocorrelation_derivative(6, &s), r(-15 * 125_000, 1));
        assert_eq!(autocorrelation_derivative(8, &s), r(105 * 6_250_000, 1));
        assert_eq!(autocorrelation_derivative(10, &s), r(-945 * 312_500_000, 1));
        assert_eq!(autocorrelation_derivative(3, &s), r(0, 1));
    }

    #[test]
    fn small_cases_in_closed_form() {
        // p = 1: S = diag(1, 1/(2s²)), S⁻¹ = diag(1, 2s²).
        let s = r(3, 7);
        let two_s2 = r(18, 49);
        assert_eq!(temporal_precision(1, &s).unwrap(), Matrix::diagonal(&[r(1, 1), two_s2.clone()]));
        // p = 2 with a = 1/(2s²): S = [[1,0,−a],[0,a,0],[−a,0,3a²]],
        // S⁻¹ = [[3/2, 0, 1/(2a)], [0, 1/a, 0], [1/(2a), 0, 1/(2a²)]].
        let a = two_s2.recip();
        let expected = Matrix::from_rows(alloc::vec![
            alloc::vec![r(3, 2), r(0, 1), (&a * r(2, 1)).recip()],
            alloc::vec![r(0, 1), a.recip(), r(0, 1)],
            alloc::vec![(&a * r(2, 1)).recip(), r(0, 1), (&a * &a * r(2, 1)).recip()],
        ]);
        assert_eq!(temporal_precision(2, &s).unwrap(), expected);
    }

    #[test]
    fn inverse_is_exact_up_to_order_12() {
        for s in [r(1, 10), r(1, 2), r(1, 1), r(7, 3), r(1, 20)] {
            for p in 0..=12 {
                let cov = temporal_covariance(p, &s);
                let prec = cov.inverse().unwrap();
                assert_eq!(cov.mul(&prec), Matrix::identity(p + 1), "p={p} s={s}");
                assert_eq!(prec, prec.transpose());
            }
        }
    }

    #[test]
    fn generalised_precision_is_a_kronecker_product() {
        let s = r(1, 10);
        let sigma = [r(1, 20), r(1, 10)];
        let pi = generalised_precision(2, &s, &sigma).unwrap();
        assert_eq!(pi.rows(), 6);
        // Entry (0,0) is S⁻¹[0][0] / σ₁² = 3/2 · 400 and (1,1) is 3/2 · 100.
        assert_eq!(pi[(0, 0)], r(600, 1));
        assert_eq!(pi[(1, 1)], r(150, 1));
        assert_eq!(pi[(0, 1)], r(0, 1));
        assert!(channel_precision(&[r(0, 1)]).is_err());
    }
}
