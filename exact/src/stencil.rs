//! Finite-difference stencils (thesis §4.1, eq. 4.9–4.12, listing B.3).
//!
//! Row `d` of a difference matrix holds the weights `w_j` with
//! `h^d · y^(d)(t_k) ≈ Σ_j w_j · y_{k+j}`, i.e. the thesis's `d! · c_j`. Keeping
//! the sample time out of the weights keeps them small integers or fractions;
//! [`DifferenceMatrix::scaled`] divides row `d` by `h^d`.

use alloc::vec::Vec;
use core::fmt;
use core::str::FromStr;

use num_bigint::BigInt;
use num_traits::{One, Zero};

use super::number::{lcm, quotient, ratio};
use super::{Matrix, Rational};

/// Which samples around `y_k` a derivative estimate uses (thesis table 4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stencil {
    /// `y_{k-(d+o-1)} … y_k`: causal, the only one usable on-line.
    Backward,
    /// Symmetric around `y_k`; one more sample where `d + o` is even.
    Central,
    /// `y_k … y_{k+d+o-1}`.
    Forward,
}

impl Stencil {
    /// All stencils, in the order the thesis's tables list them.
    pub const ALL: [Stencil; 3] = [Stencil::Backward, Stencil::Forward, Stencil::Central];

    /// The lower-case name used in macro input, configs and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Stencil::Backward => "backward",
            Stencil::Central => "central",
            Stencil::Forward => "forward",
        }
    }

    /// Number of samples the estimate of derivative `d` at accuracy `o` needs.
    /// The zeroth derivative is the sample itself.
    pub fn sample_count(self, d: usize, o: usize) -> usize {
        if d == 0 {
            return 1;
        }
        match self {
            Stencil::Backward | Stencil::Forward => d + o,
            Stencil::Central if (d + o).is_multiple_of(2) => d + o + 1,
            Stencil::Central => d + o,
        }
    }

    /// Offsets `j` (relative to `k`) of the samples for derivative `d`.
    pub fn offsets(self, d: usize, o: usize) -> Vec<i64> {
        let count = self.sample_count(d, o) as i64;
        let first = match self {
            Stencil::Backward => -(count - 1),
            Stencil::Central => -(count - 1) / 2,
            Stencil::Forward => 0,
        };
        (first..first + count).collect()
    }
}

impl fmt::Display for Stencil {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The name is not `backward`, `central` or `forward`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownStencil;

impl fmt::Display for UnknownStencil {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("unknown stencil: expected `backward`, `central` or `forward`")
    }
}

impl FromStr for Stencil {
    type Err = UnknownStencil;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "backward" | "b" => Ok(Stencil::Backward),
            "central" | "c" => Ok(Stencil::Central),
            "forward" | "f" => Ok(Stencil::Forward),
            _ => Err(UnknownStencil),
        }
    }
}

/// Weights `w_j` at the nodes `offsets` with `Σ_j w_j j^i = d! δ_{id}` for every
/// `i < offsets.len()`: the `d`-th derivative at 0 of the interpolating
/// polynomial, read off the Lagrange basis. Exact; no linear solve.
pub fn derivative_weights(offsets: &[i64], d: usize) -> Vec<Rational> {
    let m = offsets.len();
    assert!(d < m, "derivative {d} needs more than {m} samples");
    let mut factorial = BigInt::one();
    for k in 2..=d {
        factorial *= k;
    }
    (0..m)
        .map(|j| {
            // Coefficients (low to high) of Π_{i≠j} (t − x_i), and Π_{i≠j} (x_j − x_i).
            let mut poly: Vec<BigInt> = alloc::vec![BigInt::one()];
            let mut denominator = BigInt::one();
            for (i, &xi) in offsets.iter().enumerate() {
                if i == j {
                    continue;
                }
                let mut next = alloc::vec![BigInt::zero(); poly.len() + 1];
                for (k, c) in poly.iter().enumerate() {
                    next[k + 1] += c;
                    next[k] -= c * xi;
                }
                poly = next;
                denominator *= offsets[j] - xi;
            }
            Rational::new(&poly[d] * &factorial, denominator)
        })
        .collect()
}

/// The finite-difference matrix E of eq. 4.11 for a one-dimensional signal,
/// without the `1/h^d` row scaling.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DifferenceMatrix {
    /// The stencil.
    pub stencil: Stencil,
    /// Embedding order p: rows are derivatives `0..=p`.
    pub order: usize,
    /// Accuracy order o: the error is `O(h^o)`.
    pub accuracy: usize,
    /// Sample offsets of the columns, oldest first.
    pub offsets: Vec<i64>,
    /// `(p+1) × offsets.len()`: entry `(d, c)` weighs `y_{k+offsets[c]}` in `h^d y^(d)`.
    pub weights: Matrix,
    /// Samples between stencil points: 1 reads consecutive samples; `k`
    /// reads every k-th, so the estimate's gain is `1/(k h)^d` instead of `1/h^d`.
    pub stride: usize,
    /// Row `d` differentiates every polynomial of degree below `moments[d]`
    /// exactly: `Σ_j j^i w_j = d! δ_{id}` for `i < moments[d]`.
    pub moments: Vec<usize>,
    /// `Some(m)` for a least-squares (Savitzky–Golay) embedding of degree m.
    pub least_squares_degree: Option<usize>,
    /// A least-squares embedding's rows as the integer polynomials its
    /// weights were evaluated from ([`Self::least_squares_fit`]).
    fit: Option<LeastSquaresFit>,
}

/// The rows of a least-squares embedding in integers: the weight of row `d`
/// at offset `t = offsets[c]` is `values[d][c] / L_d`, where `values[d][c] =
/// q_d(t)` for the polynomial `q_d` of [`least_squares_polynomials`] and
/// `L_d` its denominator. The estimator covariance reads the fit in this
/// form while [`evaluates_to`](Self::evaluates_to) the weights.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LeastSquaresFit {
    /// `(coefficients of q_d, denominator)` per row, as
    /// [`least_squares_polynomials`] gives them.
    pub polynomials: Vec<(Vec<BigInt>, BigInt)>,
    /// `q_d(t)` at every offset, row by row.
    pub values: Vec<Vec<BigInt>>,
}

impl LeastSquaresFit {
    /// True if `weights` are still this fit's, `values[d][c] / L_d` entry by
    /// entry (compared crosswise, without reducing).
    pub fn evaluates_to(&self, weights: &Matrix) -> bool {
        weights.rows() == self.values.len()
            && self.values.iter().zip(&self.polynomials).enumerate().all(|(d, (values, (_, denominator)))| {
                let row = weights.row(d);
                row.len() == values.len()
                    && row.iter().zip(values).all(|(w, v)| w.numer() * denominator == v * w.denom())
            })
    }
}

impl DifferenceMatrix {
    /// Builds E for embedding order `p ≥ 0` and accuracy `o ≥ 1`.
    ///
    /// The window is that of the highest derivative (table 4.1 with `d = p`);
    /// lower rows use their own, smaller sample sets inside it, placed as
    /// listing B.3 places them (right-aligned, centred, left-aligned). For
    /// central stencils the number of samples is made odd, as listing B.3 does.
    pub fn new(stencil: Stencil, p: usize, o: usize) -> Self {
        assert!(o >= 1, "accuracy order must be at least 1");
        let offsets = stencil.offsets(p, o);
        let first = offsets[0];
        let mut weights = Matrix::zeros(p + 1, offsets.len());
        for d in 0..=p {
            let row_offsets = stencil.offsets(d, o);
            for (j, w) in row_offsets.iter().zip(derivative_weights(&row_offsets, d)) {
                weights[(d, (j - first) as usize)] = w;
            }
        }
        let moments = (0..=p).map(|d| stencil.sample_count(d, o)).collect();
        DifferenceMatrix {
            stencil,
            order: p,
            accuracy: o,
            offsets,
            weights,
            stride: 1,
            moments,
            least_squares_degree: None,
            fit: None,
        }
    }

    /// A causal least-squares (Savitzky–Golay) embedding: row `d` is the
    /// `d`-th derivative, at the newest sample, of the polynomial of degree
    /// `degree` that fits the last `window` samples best in least squares.
    /// Each row is exact on polynomials of degree ≤ `degree`, and averaging
    /// over the window damps the high frequencies that plain stencils
    /// amplify by `(2/h)^d`.
    ///
    /// Panics unless `p ≤ degree < window`.
    pub fn least_squares(p: usize, degree: usize, window: usize) -> Self {
        assert!(p <= degree && degree < window, "need p ≤ degree < window");
        let offsets: Vec<i64> = (-(window as i64 - 1)..=0).collect();
        let m = degree + 1;
        let mut weights = Matrix::zeros(p + 1, window);
        let polynomials = least_squares_polynomials(p, degree, window);
        let values: Vec<Vec<BigInt>> =
            polynomials.iter().map(|(q, _)| offsets.iter().map(|&t| horner(q, t)).collect()).collect();
        for (d, ((_, denominator), row)) in polynomials.iter().zip(&values).enumerate() {
            for (c, value) in row.iter().enumerate() {
                weights[(d, c)] = ratio(value.clone(), denominator.clone());
            }
        }
        DifferenceMatrix {
            stencil: Stencil::Backward,
            order: p,
            accuracy: degree + 1 - p,
            offsets,
            weights,
            stride: 1,
            moments: alloc::vec![m; p + 1],
            least_squares_degree: Some(degree),
            fit: Some(LeastSquaresFit { polynomials, values }),
        }
    }

    /// The integer form of a least-squares embedding's rows, from which its
    /// weights were evaluated; `None` for a stencil.
    pub fn least_squares_fit(&self) -> Option<&LeastSquaresFit> {
        self.fit.as_ref()
    }

    /// The same stencil over samples `stride` periods apart. The window
    /// holds every sample in between (their weights are zero), and row `d`
    /// is divided by `stride^d`, so that it still estimates `h^d y^(d)` at
    /// the original sample time `h`.
    pub fn strided(stencil: Stencil, p: usize, o: usize, stride: usize) -> Self {
        assert!(stride >= 1, "the stride must be at least 1");
        let base = Self::new(stencil, p, o);
        if stride == 1 {
            return base;
        }
        let first = base.offsets[0] * stride as i64;
        let last = base.offsets[base.offsets.len() - 1] * stride as i64;
        let offsets: Vec<i64> = (first..=last).collect();
        let mut weights = Matrix::zeros(p + 1, offsets.len());
        let k = Rational::from_integer(BigInt::from(stride));
        let mut power = Rational::one();
        for d in 0..=p {
            for (c, &j) in base.offsets.iter().enumerate() {
                weights[(d, (j * stride as i64 - first) as usize)] = &base.weights[(d, c)] / &power;
            }
            power *= &k;
        }
        DifferenceMatrix {
            stencil,
            order: p,
            accuracy: o,
            offsets,
            weights,
            stride,
            moments: base.moments,
            least_squares_degree: None,
            fit: None,
        }
    }

    /// The moments `Σ_j j^i w_j` of row `d` for `i < count`, summed in
    /// integers over the row's common denominator (one reduction per moment).
    pub fn row_moments(&self, d: usize, count: usize) -> Vec<Rational> {
        let row = self.weights.row(d);
        let denominator = row.iter().filter(|w| !w.is_zero()).fold(BigInt::one(), |acc, w| lcm(&acc, w.denom()));
        let terms: Vec<(BigInt, BigInt)> = self
            .offsets
            .iter()
            .zip(row)
            .filter(|(_, w)| !w.is_zero())
            .map(|(&j, w)| (BigInt::from(j), w.numer() * (&denominator / w.denom())))
            .collect();
        let mut powers: Vec<BigInt> = terms.iter().map(|(_, numerator)| numerator.clone()).collect();
        (0..count)
            .map(|i| {
                if i > 0 {
                    for (power, (j, _)) in powers.iter_mut().zip(&terms) {
                        *power *= j;
                    }
                }
                Rational::new(powers.iter().sum(), denominator.clone())
            })
            .collect()
    }

    /// Number of samples in the window.
    pub fn window_len(&self) -> usize {
        self.offsets.len()
    }

    /// E itself: row `d` divided by `h^d`.
    pub fn scaled(&self, h: &Rational) -> Matrix {
        let mut power = Rational::one();
        let mut out = self.weights.clone();
        for d in 0..=self.order {
            for c in 0..out.cols() {
                out[(d, c)] = quotient(&self.weights[(d, c)], &power);
            }
            power *= h;
        }
        out
    }

    /// `E ⊗ I_q` for a `q`-dimensional signal whose window is stacked oldest
    /// sample first, each sample a block of `q` channels.
    pub fn for_channels(&self, h: &Rational, q: usize) -> Matrix {
        channels_of(self.scaled(h), q)
    }
}

/// `E ⊗ I_q` from E itself ([`DifferenceMatrix::scaled`]); E for one channel.
pub(crate) fn channels_of(scaled: Matrix, q: usize) -> Matrix {
    if q == 1 {
        scaled
    } else {
        scaled.kron(&Matrix::identity(q))
    }
}

/// Row `d` of the least-squares embedding as an integer polynomial over
/// one denominator: `w(t) = Σ_i coefficients[i] t^i / denominator` with
/// `coefficients[i] / denominator = d! (VᵀV)⁻¹[d][i]`, `VᵀV` the normal
/// matrix of power sums over the nodes `t = −(window−1) … 0`. Evaluating
/// these in integers replaces `window · (degree+1)` rational products.
pub fn least_squares_polynomials(p: usize, degree: usize, window: usize) -> Vec<(Vec<BigInt>, BigInt)> {
    assert!(p <= degree && degree < window, "need p ≤ degree < window");
    let m = degree + 1;
    // Normal matrix VᵀV of power sums, V[j][i] = t_j^i.
    let mut power_sums = alloc::vec![BigInt::zero(); 2 * m - 1];
    for t in -(window as i64 - 1)..=0 {
        let mut power = BigInt::one();
        for sum in power_sums.iter_mut() {
            *sum += &power;
            power *= t;
        }
    }
    let normal = Matrix::from_fn(m, m, |i, k| Rational::from_integer(power_sums[i + k].clone()));
    let inverse = normal.inverse().expect("distinct nodes make VᵀV positive definite");
    let mut factorial = BigInt::one();
    (0..=p)
        .map(|d| {
            if d > 1 {
                factorial *= d;
            }
            let row = inverse.row(d);
            let denominator = row.iter().fold(BigInt::one(), |acc, v| lcm(&acc, v.denom()));
            let coefficients = row.iter().map(|v| v.numer() * (&denominator / v.denom()) * &factorial).collect();
            (coefficients, denominator)
        })
        .collect()
}

/// `Σ_i coefficients[i] t^i`.
fn horner(coefficients: &[BigInt], t: i64) -> BigInt {
    coefficients.iter().rev().fold(BigInt::zero(), |acc, c| acc * t + c)
}

/// How the generalised output is estimated from samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Embedding {
    /// The finite differences of thesis §4.1 (table 4.1), over samples
    /// `stride` periods apart.
    Stencil {
        /// Which samples around `y_k`.
        stencil: Stencil,
        /// Accuracy order o ≥ 1.
        accuracy: usize,
        /// Periods between stencil samples (1 = consecutive).
        stride: usize,
    },
    /// A causal least-squares (Savitzky–Golay) fit of degree `degree ≥ p`
    /// over the last `window` samples ([`DifferenceMatrix::least_squares`]).
    LeastSquares {
        /// Polynomial degree at the full embedding order.
        degree: usize,
        /// Samples in the fit.
        window: usize,
    },
}

impl Embedding {
    /// The plain stencil of the thesis: consecutive samples.
    pub fn stencil(stencil: Stencil, accuracy: usize) -> Self {
        Embedding::Stencil { stencil, accuracy, stride: 1 }
    }

    /// Samples the difference matrix of order `k` reads
    /// (`self.matrix(k, p).window_len()` for any `p ≥ k`), without forming it.
    pub fn window_len(&self, k: usize) -> usize {
        match *self {
            Embedding::Stencil { stencil, accuracy, stride } => (stencil.sample_count(k, accuracy) - 1) * stride + 1,
            Embedding::LeastSquares { window, .. } => {
                if k == 0 {
                    1
                } else {
                    window
                }
            }
        }
    }

    /// The embedding orders an on-line agent of full order `p` runs at,
    /// ascending: while its window fills it runs at the highest order whose
    /// window is full, so an order `k < p` that reads as many samples as
    /// order `k + 1` never runs. For least squares that leaves 0 and p
    /// (orders `1..=p` all read the full window); a plain stencil keeps
    /// every order except those a higher one matches in samples (central
    /// differences of even `k + o − 1`).
    pub fn live_orders(&self, p: usize) -> Vec<usize> {
        (0..=p).filter(|&k| k == p || self.window_len(k) < self.window_len(k + 1)).collect()
    }

    /// The difference matrix of embedding order `k ≤ p` for an agent of full
    /// order `p`. For least squares, orders `1..=p` all use the full window
    /// (and degree `degree − p + k`) and order 0 is the sample itself, so an
    /// on-line agent runs at order 0 until the window is full and then at p:
    /// short fits in between would bring back the high-gain estimates the
    /// window is there to avoid.
    pub fn matrix(&self, k: usize, p: usize) -> DifferenceMatrix {
        match *self {
            Embedding::Stencil { stencil, accuracy, stride } => DifferenceMatrix::strided(stencil, k, accuracy, stride),
            Embedding::LeastSquares { degree, window } => {
                if k == 0 {
                    DifferenceMatrix::least_squares(0, 0, 1)
                } else {
                    DifferenceMatrix::least_squares(k, degree - p + k, window)
                }
            }
        }
    }
}

/// The recursive form Q of eq. 4.12 (backward, `o = 1`): `ỹ_k = Q [y_k; ỹ_{k-1}[0..p]]`,
/// using `y^(d)_k = (y^(d-1)_k − y^(d-1)_{k-1}) / h`.
pub fn recursive_matrix(p: usize, h: &Rational) -> Matrix {
    let mut q = Matrix::zeros(p + 1, p + 1);
    q[(0, 0)] = Rational::one();
    let inv_h = h.recip();
    for d in 1..=p {
        for c in 0..d {
            q[(d, c)] = &q[(d - 1, c)] * &inv_h;
        }
        q[(d, d)] -= &inv_h;
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::r;
    use alloc::vec;

    fn ints(v: &[i64]) -> Vec<Rational> {
        v.iter().map(|&x| r(x, 1)).collect()
    }

    fn binomial(n: u64, k: u64) -> i64 {
        (0..k).fold(1u64, |acc, i| acc * (n - i) / (i + 1)) as i64
    }

    #[test]
    fn window_len_is_that_of_the_matrix_and_live_orders_are_those_a_filling_window_selects() {
        let mut embeddings = vec![Embedding::LeastSquares { degree: 6, window: 20 }];
        for stencil in Stencil::ALL {
            for accuracy in 1..=3 {
                for stride in 1..=3 {
                    embeddings.push(Embedding::Stencil { stencil, accuracy, stride });
                }
            }
        }
        for embedding in embeddings {
            let p = 4;
            let lens: Vec<usize> = (0..=p).map(|k| embedding.matrix(k, p).window_len()).collect();
            assert_eq!(lens, (0..=p).map(|k| embedding.window_len(k)).collect::<Vec<_>>(), "{embedding:?}");
            // The orders a window holding 1, 2, … samples runs at: the highest order whose window is full.
            let mut selected: Vec<usize> =
                (1..=lens[p]).map(|filled| lens.iter().rposition(|&len| len <= filled).unwrap()).collect();
            selected.dedup();
            assert_eq!(embedding.live_orders(p), selected, "{embedding:?}");
        }
        assert_eq!(Embedding::LeastSquares { degree: 8, window: 512 }.live_orders(8), vec![0, 8]);
        assert_eq!(Embedding::stencil(Stencil::Backward, 1).live_orders(3), vec![0, 1, 2, 3]);
    }

    #[test]
    fn equation_4_5_third_derivative_second_order() {
        // y''' ≈ (3/2 y_{k-4} − 7 y_{k-3} + 12 y_{k-2} − 9 y_{k-1} + 5/2 y_k) / h³
        let w = derivative_weights(&Stencil::Backward.offsets(3, 2), 3);
        assert_eq!(w, vec![r(3, 2), r(-7, 1), r(12, 1), r(-9, 1), r(5, 2)]);
    }

    #[test]
    fn section_4_1_3_matrix_p5_o1() {
        let e = DifferenceMatrix::new(Stencil::Backward, 5, 1);
        let expected = [
            [0, 0, 0, 0, 0, 1],
            [0, 0, 0, 0, -1, 1],
            [0, 0, 0, 1, -2, 1],
            [0, 0, -1, 3, -3, 1],
            [0, 1, -4, 6, -4, 1],
            [-1, 5, -10, 10, -5, 1],
        ];
        assert_eq!(e.offsets, vec![-5, -4, -3, -2, -1, 0]);
        for (d, row) in expected.iter().enumerate() {
            assert_eq!(e.weights.row(d), ints(row).as_slice(), "row {d}");
        }
        // With h = 1/1000 row d is scaled by 1000^d.
        let scaled = e.scaled(&r(1, 1000));
        assert_eq!(scaled[(5, 0)], r(-1_000_000_000_000_000, 1));
    }

    #[test]
    fn backward_first_order_rows_are_signed_binomials() {
        for d in 0..=12u64 {
            let w = derivative_weights(&Stencil::Backward.offsets(d as usize, 1), d as usize);
            // weight of y_{k-m} is (-1)^m C(d, m)
            for (idx, wj) in w.iter().enumerate() {
                let m = d - idx as u64;
                let sign = if m.is_multiple_of(2) { 1 } else { -1 };
                assert_eq!(*wj, r(sign * binomial(d, m), 1), "d={d} m={m}");
            }
        }
    }

    #[test]
    fn standard_central_tables() {
        // Second-order central: y' = (−y_{-1} + y_1)/2h, y'' = y_{-1} − 2y_0 + y_1.
        assert_eq!(derivative_weights(&Stencil::Central.offsets(1, 1), 1), vec![r(-1, 2), r(0, 1), r(1, 2)]);
        assert_eq!(derivative_weights(&Stencil::Central.offsets(2, 1), 2), ints(&[1, -2, 1]));
        // Fourth-order central first derivative: (1, −8, 0, 8, −1)/12.
        assert_eq!(
            derivative_weights(&Stencil::Central.offsets(1, 3), 1),
            vec![r(1, 12), r(-8, 12), r(0, 1), r(8, 12), r(-1, 12)]
        );
        // Fourth-order central second derivative: (−1, 16, −30, 16, −1)/12.
        assert_eq!(
            derivative_weights(&Stencil::Central.offsets(2, 3), 2),
            vec![r(-1, 12), r(16, 12), r(-30, 12), r(16, 12), r(-1, 12)]
        );
        // Third derivative, d + o = 4 even, so one more sample: (−1, 2, 0, −2, 1)/2.
        assert_eq!(Stencil::Central.offsets(3, 1), vec![-2, -1, 0, 1, 2]);
        assert_eq!(
            derivative_weights(&Stencil::Central.offsets(3, 1), 3),
            vec![r(-1, 2), r(1, 1), r(0, 1), r(-1, 1), r(1, 2)]
        );
    }

    #[test]
    fn backward_weight_mirrors_forward_weight() {
        for d in 1..=8 {
            for o in 1..=4 {
                let back = derivative_weights(&Stencil::Backward.offsets(d, o), d);
                let fwd = derivative_weights(&Stencil::Forward.offsets(d, o), d);
                let sign = if d % 2 == 0 { r(1, 1) } else { r(-1, 1) };
                for j in 0..back.len() {
                    // backward index 0 is offset −(len−1); forward index len−1 is +(len−1)
                    assert_eq!(back[back.len() - 1 - j], &sign * &fwd[j], "d={d} o={o} j={j}");
                }
            }
        }
    }

    /// Each row differentiates every polynomial of degree below its sample
    /// count exactly, for random degrees, coefficients and orders.
    #[test]
    fn rows_are_exact_on_polynomials() {
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move |m: u64| {
            seed ^= seed << 7;
            seed ^= seed >> 9;
            seed % m
        };
        for _ in 0..60 {
            let stencil = Stencil::ALL[next(3) as usize];
            let p = next(11) as usize;
            let o = 1 + next(4) as usize;
            let h = r(1 + next(5) as i64, 1 + next(100) as i64);
            let e = DifferenceMatrix::new(stencil, p, o);
            let scaled = e.scaled(&h);
            for d in 0..=p {
                let degree = stencil.sample_count(d, o) - 1;
                let coeffs: Vec<Rational> = (0..=degree).map(|_| r(next(21) as i64 - 10, 1 + next(6) as i64)).collect();
                // y(t) = Σ a_i t^i around t_k = 0: exact derivative at 0 is d! a_d.
                let samples: Vec<Rational> = e
                    .offsets
                    .iter()
                    .map(|&j| {
                        let t = &h * r(j, 1);
                        coeffs.iter().rev().fold(Rational::zero(), |acc, a| acc * &t + a)
                    })
                    .collect();
                let estimate = scaled.row(d).iter().zip(&samples).fold(Rational::zero(), |acc, (w, y)| acc + w * y);
                let factorial: i64 = (1..=d as i64).product();
                let truth = if d <= degree { &coeffs[d] * r(factorial, 1) } else { Rational::zero() };
                assert_eq!(estimate, truth, "{stencil} p={p} o={o} d={d}");
            }
        }
    }

    #[test]
    fn recursive_form_agrees_with_e_once_initialised() {
        let h = r(1, 100);
        for p in 0..=7 {
            let e = DifferenceMatrix::new(Stencil::Backward, p, 1).scaled(&h);
            let q = recursive_matrix(p, &h);
            let signal: Vec<Rational> = (0..40).map(|k| r((k * k * 7 + 3 * k) % 23 - 11, 1 + (k % 4))).collect();
            let window = p + 1;
            let mut previous = e.mul_vec(&signal[0..window]);
            for k in window..signal.len() {
                let direct = e.mul_vec(&signal[k + 1 - window..=k]);
                let mut stacked = vec![signal[k].clone()];
                stacked.extend_from_slice(&previous[..p]);
                let recursive = q.mul_vec(&stacked);
                assert_eq!(recursive, direct, "p={p} k={k}");
                previous = recursive;
            }
        }
        // The p = 5 example printed under eq. 4.12 (h = 1): row 3 is [1, −1, −1, −1, 0, 0].
        let q = recursive_matrix(5, &r(1, 1));
        assert_eq!(q.row(3), ints(&[1, -1, -1, -1, 0, 0]).as_slice());
    }

    /// A strided stencil is still exact on polynomials of its degree, read
    /// at the original sample time.
    #[test]
    fn strided_rows_are_exact_on_polynomials() {
        let h = r(1, 1000);
        for (stencil, p, o, k) in
            [(Stencil::Backward, 4, 1, 10), (Stencil::Central, 3, 2, 3), (Stencil::Forward, 2, 2, 5)]
        {
            let e = DifferenceMatrix::strided(stencil, p, o, k);
            assert_eq!(e.window_len(), (Stencil::offsets(stencil, p, o).len() - 1) * k + 1);
            let scaled = e.scaled(&h);
            for d in 0..=p {
                let degree = stencil.sample_count(d, o) - 1;
                let samples: Vec<Rational> =
                    e.offsets.iter().map(|&j| num_traits::pow(&h * r(j, 1) + r(1, 3), degree)).collect();
                let estimate = scaled.row(d).iter().zip(&samples).fold(Rational::zero(), |acc, (w, y)| acc + w * y);
                // d-th derivative of (t + 1/3)^m at 0 is m!/(m−d)! (1/3)^(m−d).
                let truth = if d <= degree {
                    let falling: i64 = ((degree - d + 1)..=degree).map(|v| v as i64).product();
                    r(falling, 1) * num_traits::pow(r(1, 3), degree - d)
                } else {
                    Rational::zero()
                };
                assert_eq!(estimate, truth, "{stencil} p={p} o={o} k={k} d={d}");
            }
        }
    }

    /// Least squares over exactly `degree + 1` samples is interpolation: the
    /// plain backward stencil of accuracy `degree + 1 − d`... for the top
    /// row. Longer windows are exact on polynomials of the fitted degree.
    #[test]
    fn least_squares_embedding() {
        // Window = degree + 1: the fit interpolates, so every row equals the
        // derivative of the interpolant over the same nodes.
        let e = DifferenceMatrix::least_squares(3, 3, 4);
        let offsets: Vec<i64> = (-3..=0).collect();
        for d in 0..=3 {
            assert_eq!(e.weights.row(d), derivative_weights(&offsets, d).as_slice(), "d={d}");
        }
        // Classic 5-point linear fit, slope at the end: (−2,−1,0,1,2)·(t) → end-point
        // weights of a degree-1 fit over t = −4..0: w_j = (t_j − t̄)/Σ(t − t̄)² = (t_j + 2)/10.
        let e = DifferenceMatrix::least_squares(1, 1, 5);
        assert_eq!(e.weights.row(1), [r(-2, 10), r(-1, 10), r(0, 1), r(1, 10), r(2, 10)].as_slice());
        // Exact on polynomials of the fitted degree, for a long window.
        let e = DifferenceMatrix::least_squares(4, 5, 40);
        let h = r(1, 100);
        let scaled = e.scaled(&h);
        for d in 0..=4 {
            let samples: Vec<Rational> =
                e.offsets.iter().map(|&j| num_traits::pow(&h * r(j, 1) - r(1, 2), 5)).collect();
            let estimate = scaled.row(d).iter().zip(&samples).fold(Rational::zero(), |acc, (w, y)| acc + w * y);
            let falling: i64 = ((5 - d + 1)..=5).map(|v| v as i64).product();
            assert_eq!(estimate, r(falling, 1) * num_traits::pow(r(-1, 2), 5 - d), "d={d}");
        }
        // Averaging damps the alternating (Nyquist) signal that plain
        // stencils amplify by 2^d.
        let alternating: Vec<Rational> = (0..40).map(|j| r(if j % 2 == 0 { 1 } else { -1 }, 1)).collect();
        let gain: Rational =
            e.weights.row(4).iter().zip(&alternating).fold(Rational::zero(), |acc, (w, y)| acc + w * y);
        let plain: Rational = derivative_weights(&Stencil::Backward.offsets(4, 1), 4)
            .iter()
            .zip(&alternating)
            .fold(Rational::zero(), |acc, (w, y)| acc + w * y);
        assert!(crate::to_f64(&gain).abs() < 0.01 * crate::to_f64(&plain).abs(), "{gain} vs {plain}");
    }

    /// The least-squares weights evaluated term by term in rationals from
    /// the normal equations, as a second implementation of the integer
    /// polynomials.
    #[test]
    fn least_squares_integer_form_agrees_with_the_rational_normal_equations() {
        for (p, degree, window) in [(0, 0, 1), (1, 1, 5), (2, 3, 10), (3, 4, 17), (5, 5, 64), (4, 6, 100)] {
            let m = degree + 1;
            let offsets: Vec<i64> = (-(window as i64 - 1)..=0).collect();
            let normal = Matrix::from_fn(m, m, |i, k| {
                offsets.iter().fold(Rational::zero(), |acc, &t| acc + num_traits::pow(r(t, 1), i + k))
            });
            let inverse = normal.inverse().unwrap();
            let e = DifferenceMatrix::least_squares(p, degree, window);
            for d in 0..=p {
                let factorial: i64 = (1..=d as i64).product();
                for (c, &t) in offsets.iter().enumerate() {
                    let w =
                        (0..m).fold(Rational::zero(), |acc, i| acc + &inverse[(d, i)] * num_traits::pow(r(t, 1), i));
                    assert_eq!(e.weights[(d, c)], w * r(factorial, 1), "p = {p} degree = {degree} d = {d} t = {t}");
                }
            }
        }
    }

    #[test]
    fn row_moments_are_the_rational_sums() {
        for e in [
            DifferenceMatrix::least_squares(3, 4, 30),
            DifferenceMatrix::strided(Stencil::Central, 4, 2, 3),
            DifferenceMatrix::new(Stencil::Forward, 3, 2),
        ] {
            for d in 0..=e.order {
                let direct: Vec<Rational> = (0..e.window_len() + 2)
                    .map(|i| {
                        e.offsets
                            .iter()
                            .zip(e.weights.row(d))
                            .fold(Rational::zero(), |acc, (&j, w)| acc + w * num_traits::pow(r(j, 1), i))
                    })
                    .collect();
                assert_eq!(e.row_moments(d, e.window_len() + 2), direct, "d = {d}");
            }
        }
    }

    #[test]
    fn sample_ranges_follow_table_4_1() {
        assert_eq!(Stencil::Backward.offsets(4, 2), vec![-5, -4, -3, -2, -1, 0]);
        assert_eq!(Stencil::Forward.offsets(4, 2), vec![0, 1, 2, 3, 4, 5]);
        assert_eq!(Stencil::Central.offsets(4, 2), vec![-3, -2, -1, 0, 1, 2, 3]);
        assert_eq!(Stencil::Central.offsets(4, 1), vec![-2, -1, 0, 1, 2]);
        assert_eq!(DifferenceMatrix::new(Stencil::Central, 4, 1).window_len(), 5);
        assert_eq!(DifferenceMatrix::new(Stencil::Backward, 0, 3).window_len(), 1);
    }
}
