//! The generalised forward model `ỹ = G̃ ũ`, of one of two kinds
//! ([`ForwardModelKind`]).
//!
//! **Steady state** (thesis §5.2, eq. 5.6–5.7, listing B.7). Solving the
//! noise-free generalised plant from the highest order down,
//! `0 = A x^(p) + B u^(p)` and `x^(d+1) = A x^(d) + B u^(d)`, gives
//! `x^(d) = Σ_{k≥d} M_{k−d+1} u^(k)` with `M_j = −A^{−j} B`, and block `(d, k)`
//! of G̃ is `C M_{k−d+1}` for `k ≥ d`: an upper block-triangular Toeplitz matrix.
//!
//! A feedthrough `D` (`y = Cx + Du`) contributes `D u^(d)` to `y^(d)` only,
//! so it belongs on the block diagonal. Listing B.7 adds it to every block of
//! the first block row (and so to every block above the diagonal); that is a
//! slip this implementation does not reproduce.
//!
//! **Markov.** The same generalised motion solved from the lowest order up,
//! from rest (`x^(0) = 0`): `x^(k) = Σ_{j<k} N_{k−j} u^(j)` with
//! `N_m = A^{m−1} B`, so block `(k, j)` of G̃ is the Markov parameter
//! `C A^{k−1−j} B` for `j < k` and `D` (or 0) for `j = k`: a lower
//! block-triangular Toeplitz matrix that needs no `A⁻¹`.

use alloc::vec::Vec;

use super::{Matrix, Rational, SingularMatrix};
use crate::spec::options::ForwardModelKind;

/// G̃ together with the pieces it is made of, for verification.
#[derive(Debug, Clone)]
pub struct ForwardModel {
    /// Which relation G̃ expresses.
    pub kind: ForwardModelKind,
    /// Embedding order p.
    pub order: usize,
    /// The state's gains: `M_j = −A^{−j} B` for `j = 1..=p+1` (steady
    /// state), `N_m = A^{m−1} B` for `m = 1..=p` (Markov); index `j − 1`.
    pub state_gains: Vec<Matrix>,
    /// G̃, `q(p+1) × l(p+1)`.
    pub matrix: Matrix,
}

impl ForwardModel {
    /// The Toeplitz block `H_m` of G̃ at block distance `m` from the
    /// diagonal, `D` included in `H_0`: block `(d, d+m)` of the steady-state
    /// G̃, block `(d+m, d)` of the Markov G̃.
    pub fn toeplitz_block(&self, m: usize) -> Matrix {
        let (q, l) = (self.matrix.rows() / (self.order + 1), self.matrix.cols() / (self.order + 1));
        match self.kind {
            ForwardModelKind::SteadyState => self.matrix.block(0, m * l, q, l),
            ForwardModelKind::Markov => self.matrix.block(m * q, 0, q, l),
        }
    }
}

/// G̃ of `kind` for embedding order `p`: the one place that picks the
/// kind. Fails only if `A` is singular and `kind` is the steady-state one.
pub fn forward_model(
    kind: ForwardModelKind,
    a: &Matrix,
    b: &Matrix,
    c: &Matrix,
    d: Option<&Matrix>,
    p: usize,
) -> Result<ForwardModel, SingularMatrix> {
    match kind {
        ForwardModelKind::SteadyState => steady_state_forward_model(a, b, c, d, p),
        ForwardModelKind::Markov => Ok(markov_forward_model(a, b, c, d, p)),
    }
}

/// The steady-state G̃ (eq. 5.7). Fails if `A` is singular.
fn steady_state_forward_model(
    a: &Matrix,
    b: &Matrix,
    c: &Matrix,
    d: Option<&Matrix>,
    p: usize,
) -> Result<ForwardModel, SingularMatrix> {
    let a_inverse = a.inverse()?;
    let mut state_gains = Vec::with_capacity(p + 1);
    let mut gain = a_inverse.mul(b).scale(&-<Rational as num_traits::One>::one());
    for _ in 0..=p {
        let next = a_inverse.mul(&gain);
        state_gains.push(gain);
        gain = next;
    }
    let output_gains: Vec<Matrix> = state_gains.iter().map(|m| c.mul(m)).collect();
    let matrix = toeplitz(c.rows(), b.cols(), p, |row, col| {
        let mut block = output_gains[col.checked_sub(row)?].clone();
        if let (Some(d), true) = (d, row == col) {
            block = block.add(d);
        }
        Some(block)
    });
    Ok(ForwardModel { kind: ForwardModelKind::SteadyState, order: p, state_gains, matrix })
}

/// The Markov G̃ of the generalised motion from rest; any `A`.
fn markov_forward_model(a: &Matrix, b: &Matrix, c: &Matrix, d: Option<&Matrix>, p: usize) -> ForwardModel {
    let mut state_gains = Vec::with_capacity(p);
    let mut gain = b.clone();
    for _ in 0..p {
        let next = a.mul(&gain);
        state_gains.push(gain);
        gain = next;
    }
    let output_gains: Vec<Matrix> = state_gains.iter().map(|n| c.mul(n)).collect();
    let matrix = toeplitz(c.rows(), b.cols(), p, |row, col| match row.checked_sub(col)? {
        0 => d.cloned(),
        m => Some(output_gains[m - 1].clone()),
    });
    ForwardModel { kind: ForwardModelKind::Markov, order: p, state_gains, matrix }
}

/// The `q(p+1) × l(p+1)` matrix with block `(row, col)` given by `block`
/// (`None`: zero).
fn toeplitz(q: usize, l: usize, p: usize, block: impl Fn(usize, usize) -> Option<Matrix>) -> Matrix {
    let mut matrix = Matrix::zeros(q * (p + 1), l * (p + 1));
    for row in 0..=p {
        for col in 0..=p {
            if let Some(block) = block(row, col) {
                matrix.set_block(row * q, col * l, &block);
            }
        }
    }
    matrix
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::r;

    #[test]
    fn damped_point_mass() {
        // A = −1, B = C = 1: every M_j = −(−1)^{−j} = (−1)^{j+1}, G = −CA⁻¹B = 1.
        let one = |x: i64| Matrix::from_rows(alloc::vec![alloc::vec![r(x, 1)]]);
        let g = steady_state_forward_model(&one(-1), &one(1), &one(1), None, 3).unwrap();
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
        let with_d = steady_state_forward_model(&one(-2), &one(1), &one(1), Some(&one(5)), 2).unwrap().matrix;
        let without = steady_state_forward_model(&one(-2), &one(1), &one(1), None, 2).unwrap().matrix;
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
        assert!(steady_state_forward_model(&z, &one, &one, None, 1).is_err());
    }

    #[test]
    fn markov_double_integrator() {
        // CB = 0, CAB = 1, CA²B = 0: y'' = u and y''' = u', nothing else.
        let a = Matrix::from_rows(alloc::vec![alloc::vec![r(0, 1), r(1, 1)], alloc::vec![r(0, 1), r(0, 1)]]);
        let b = Matrix::from_rows(alloc::vec![alloc::vec![r(0, 1)], alloc::vec![r(1, 1)]]);
        let c = Matrix::from_rows(alloc::vec![alloc::vec![r(1, 1), r(0, 1)]]);
        let g = forward_model(ForwardModelKind::Markov, &a, &b, &c, None, 3).unwrap();
        let expected = [[0, 0, 0, 0], [0, 0, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0]];
        for (i, row) in expected.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                assert_eq!(g.matrix[(i, j)], r(v, 1), "({i},{j})");
            }
        }
        assert!(forward_model(ForwardModelKind::SteadyState, &a, &b, &c, None, 3).is_err());
    }

    /// ỹ = G̃ ũ for the generalised motion from rest, differentiated order
    /// by order, of random exact plants (singular A among them) and inputs.
    #[test]
    fn markov_is_the_generalised_motion_from_rest() {
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            r((seed % 9) as i64 - 4, 1 + (seed >> 20) as i64 % 3)
        };
        for (n, q, l, p, feedthrough) in
            [(2, 1, 1, 3, false), (3, 2, 1, 4, true), (2, 2, 2, 2, true), (1, 1, 1, 0, true)]
        {
            let mut a = Matrix::from_fn(n, n, |_, _| next());
            for j in 0..n {
                a[(0, j)] = r(0, 1); // a zero row: A is singular
            }
            let b = Matrix::from_fn(n, l, |_, _| next());
            let c = Matrix::from_fn(q, n, |_, _| next());
            let d = feedthrough.then(|| Matrix::from_fn(q, l, |_, _| next()));
            let inputs: Vec<Vec<Rational>> = (0..=p).map(|_| (0..l).map(|_| next()).collect()).collect();
            let mut state: Vec<Rational> = alloc::vec![r(0, 1); n];
            let mut outputs: Vec<Rational> = Vec::new();
            for u in &inputs {
                let mut y = c.mul_vec(&state);
                if let Some(d) = &d {
                    for (y, du) in y.iter_mut().zip(d.mul_vec(u)) {
                        *y += du;
                    }
                }
                outputs.extend(y);
                state = a.mul_vec(&state).into_iter().zip(b.mul_vec(u)).map(|(ax, bu)| ax + bu).collect();
            }
            let g = forward_model(ForwardModelKind::Markov, &a, &b, &c, d.as_ref(), p).unwrap();
            assert_eq!(g.matrix.mul_vec(&inputs.concat()), outputs, "n = {n}, q = {q}, l = {l}, p = {p}");
        }
    }
}
