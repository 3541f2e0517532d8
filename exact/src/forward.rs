//! The generalised forward model `ỹ = G̃ ũ` (thesis §5.2, eq. 5.6–5.7,
//! listing B.7).
//!
//! Solving the noise-free generalised plant from the highest order down,
//! `0 = A x^(p) + B u^(p)` and `x^(d+1) = A x^(d) + B u^(d)`, gives
//! `x^(d) = Σ_{k≥d} M_{k−d+1} u^(k)` with `M_j = −A^{−j} B`, and block `(d, k)`
//! of G̃ is `C M_{k−d+1}` for `k ≥ d`: an upper block-triangular Toeplitz matrix.
//!
//! A feedthrough `D` (`y = Cx + Du`) contributes `D u^(d)` to `y^(d)` only,
//! so it belongs on the block diagonal. Listing B.7 adds it to every block of
//! the first block row (and so to every block above the diagonal); that is a
//! slip this implementation does not reproduce.

use alloc::vec::Vec;

use super::{Matrix, Rational, SingularMatrix};

/// G̃ together with the pieces it is made of, for verification.
#[derive(Debug, Clone)]
pub struct ForwardModel {
    /// `A⁻¹`, exact.
    pub a_inverse: Matrix,
    /// `M_j = −A^{−j} B` for `j = 1..=p+1` (index `j − 1`).
    pub state_gains: Vec<Matrix>,
    /// G̃, `q(p+1) × l(p+1)`.
    pub matrix: Matrix,
}

/// Builds G̃ for embedding order `p`. Fails if `A` is singular: the forward
/// model is a steady-state relation and needs `A⁻¹`.
pub fn forward_model(
    a: &Matrix,
    b: &Matrix,
    c: &Matrix,
    d: Option<&Matrix>,
    p: usize,
) -> Result<ForwardModel, SingularMatrix> {
    let a_inverse = a.inverse()?;
    let (q, l) = (c.rows(), b.cols());
    let mut state_gains = Vec::with_capacity(p + 1);
    let mut gain = a_inverse.mul(b).scale(&-<Rational as num_traits::One>::one());
    for _ in 0..=p {
        let next = a_inverse.mul(&gain);
        state_gains.push(gain);
        gain = next;
    }
    let output_gains: Vec<Matrix> = state_gains.iter().map(|m| c.mul(m)).collect();
    let mut matrix = Matrix::zeros(q * (p + 1), l * (p + 1));
    for row in 0..=p {
        for col in row..=p {
            let mut block = output_gains[col - row].clone();
            if let (Some(d), true) = (d, row == col) {
                block = block.add(d);
            }
            matrix.set_block(row * q, col * l, &block);
        }
    }
    Ok(ForwardModel { a_inverse, state_gains, matrix })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::r;

    #[test]
    fn damped_point_mass() {
        // A = −1, B = C = 1: every M_j = −(−1)^{−j} = (−1)^{j+1}, G = −CA⁻¹B = 1.
        let one = |x: i64| Matrix::from_rows(alloc::vec![alloc::vec![r(x, 1)]]);
        let g = forward_model(&one(-1), &one(1), &one(1), None, 3).unwrap();
        let expected = [[1, -1, 1, -1], [0, 1, -1, 1], [0, 0, 1, -1], [0, 0, 0, 1]];
        for (i, row) in expected.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                assert_eq!(g.matrix[(i, j)], r(v, 1), "({i},{j})");
            }
        }
    }

    #[test]
    fn feedthrough_only_on_the_diagonal() {
        let one = |x: i64| Matrix::from_rows(alloc::vec![alloc::vec![r(x, 1)]]);
        let with_d = forward_model(&one(-2), &one(1), &one(1), Some(&one(5)), 2).unwrap().matrix;
        let without = forward_model(&one(-2), &one(1), &one(1), None, 2).unwrap().matrix;
        for i in 0..3 {
            for j in 0..3 {
                let extra = if i == j { r(5, 1) } else { r(0, 1) };
                assert_eq!(&with_d[(i, j)] - &without[(i, j)], extra);
            }
        }
    }

    #[test]
    fn singular_a_is_refused() {
        let z = Matrix::from_rows(alloc::vec![alloc::vec![r(0, 1)]]);
        let one = Matrix::from_rows(alloc::vec![alloc::vec![r(1, 1)]]);
        assert!(forward_model(&z, &one, &one, None, 1).is_err());
    }
}
