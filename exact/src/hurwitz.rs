//! Whether a rational matrix is Hurwitz (every eigenvalue in the open left
//! half plane), decided exactly: its characteristic polynomial by the
//! Faddeev–LeVerrier recursion, then the Routh array of that polynomial.
//!
//! The agent's prior dynamics `x' = A_prior (x − x_ref)` draw the belief to
//! the set point only when `A_prior` is Hurwitz; [`crate::spec`] refuses
//! any other.

use alloc::vec;
use alloc::vec::Vec;

use num_traits::{One, Signed, Zero};

use super::{Matrix, Rational};

/// The coefficients of `det(sI − A)`, highest power first: `[1, c₁, …, cₙ]`
/// for `sⁿ + c₁ sⁿ⁻¹ + … + cₙ`. `A` must be square.
pub fn characteristic_polynomial(a: &Matrix) -> Vec<Rational> {
    let n = a.rows();
    // Faddeev–LeVerrier: M₁ = I, c₁ = −tr(A); M_k = A M_{k−1} + c_{k−1} I,
    // c_k = −tr(A M_k)/k. Exact, with no division but by k.
    let mut coefficients = vec![Rational::one()];
    let mut m = Matrix::identity(n);
    for k in 1..=n {
        let am = a.mul(&m);
        let trace = (0..n).fold(Rational::zero(), |acc, i| acc + &am[(i, i)]);
        let c = -trace / Rational::from_integer(k.into());
        m = am.add(&Matrix::identity(n).scale(&c));
        coefficients.push(c);
    }
    coefficients
}

/// True when every root of the polynomial (coefficients highest power
/// first, leading coefficient positive) has a negative real part: the first
/// column of its Routh array is positive throughout. A zero anywhere in
/// that column means a root on or right of the imaginary axis.
pub fn polynomial_is_hurwitz(coefficients: &[Rational]) -> bool {
    let Some(leading) = coefficients.first() else { return false };
    if !leading.is_positive() {
        return false;
    }
    let row = |start: usize| coefficients.iter().skip(start).step_by(2).cloned().collect::<Vec<_>>();
    let (mut upper, mut lower) = (row(0), row(1));
    for _ in 1..coefficients.len() {
        let pivot = match lower.first() {
            Some(p) if p.is_positive() => p.clone(),
            _ => return false,
        };
        let entry = |j: usize| {
            let at = |r: &[Rational], i: usize| r.get(i).cloned().unwrap_or_else(Rational::zero);
            (&pivot * at(&upper, j + 1) - &upper[0] * at(&lower, j + 1)) / &pivot
        };
        let next: Vec<Rational> = (0..upper.len().saturating_sub(1)).map(entry).collect();
        upper = core::mem::replace(&mut lower, next);
    }
    true
}

/// True when `A` (square) is Hurwitz: `x' = A x` decays from every start.
pub fn is_hurwitz(a: &Matrix) -> bool {
    polynomial_is_hurwitz(&characteristic_polynomial(a))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::r;

    fn poly(roots_product: &[i64]) -> Vec<Rational> {
        roots_product.iter().map(|&c| r(c, 1)).collect()
    }

    fn matrix(rows: &[&[i64]]) -> Matrix {
        Matrix::from_rows(rows.iter().map(|row| row.iter().map(|&v| r(v, 1)).collect()).collect())
    }

    #[test]
    fn routh_decides_polynomials_of_known_roots() {
        assert!(polynomial_is_hurwitz(&poly(&[1, 6, 11, 6]))); // (s+1)(s+2)(s+3)
        assert!(polynomial_is_hurwitz(&poly(&[1, 2, 101]))); // roots −1 ± 10i
        assert!(polynomial_is_hurwitz(&poly(&[1, 4, 6, 4, 1]))); // (s+1)⁴
        assert!(!polynomial_is_hurwitz(&poly(&[1, 0, 1]))); // ±i
        assert!(!polynomial_is_hurwitz(&poly(&[1, 1, 0]))); // s(s+1)
        assert!(!polynomial_is_hurwitz(&poly(&[1, -1, 1]))); // 1/2 ± i√3/2
        assert!(!polynomial_is_hurwitz(&poly(&[1, 2, -3]))); // (s+3)(s−1)
        assert!(!polynomial_is_hurwitz(&poly(&[1, 1, 1, 2]))); // positive coefficients, an unstable pair (a₁a₂ < a₀a₃)
        assert!(polynomial_is_hurwitz(&poly(&[1, 1]))); // s + 1
        assert!(!polynomial_is_hurwitz(&poly(&[1, 0]))); // s
    }

    #[test]
    fn characteristic_polynomial_satisfies_cayley_hamilton() {
        let cases = [
            matrix(&[&[-1]]),
            matrix(&[&[0, 1], &[0, 0]]),
            matrix(&[&[0, 1], &[-4, -4]]),
            matrix(&[&[2, -1, 3], &[1, 0, -2], &[4, 5, -6]]),
            matrix(&[&[1, 2, 0, -1], &[0, -3, 1, 2], &[5, 1, -2, 0], &[-1, 0, 4, 1]]),
        ];
        for a in cases {
            let c = characteristic_polynomial(&a);
            let n = a.rows();
            // p(A) = Σ c_k A^{n−k} = 0.
            let mut power = Matrix::identity(n);
            let mut sum = Matrix::zeros(n, n);
            for k in (0..=n).rev() {
                sum = sum.add(&power.scale(&c[k]));
                power = power.mul(&a);
            }
            assert!(sum.is_zero(), "p(A) ≠ 0 for {a:?}");
        }
        // det(sI − A) of a triangular matrix is the product of (s − a_ii).
        assert_eq!(characteristic_polynomial(&matrix(&[&[-1, 7], &[0, -2]])), poly(&[1, 3, 2]));
    }

    #[test]
    fn hurwitz_matrices() {
        assert!(is_hurwitz(&matrix(&[&[-1]])));
        assert!(is_hurwitz(&matrix(&[&[0, 1], &[-4, -4]]))); // critically damped, ω = 2
        assert!(!is_hurwitz(&matrix(&[&[0, 1], &[0, 0]]))); // double integrator
        assert!(!is_hurwitz(&matrix(&[&[0, 1], &[-1, 0]]))); // undamped oscillator
        assert!(!is_hurwitz(&matrix(&[&[-1, 0], &[0, 1]])));
        assert!(is_hurwitz(&matrix(&[&[-1, 100], &[0, -2]]))); // non-normal, still Hurwitz
    }
}
