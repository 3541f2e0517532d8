//! A small dense matrix of exact rationals.

use alloc::vec::Vec;
use core::fmt;
use core::ops::{Index, IndexMut};

use num_bigint::BigInt;
use num_traits::{One, Zero};

use super::number::{lcm, product};
use super::Rational;

/// A dense row-major matrix of [`Rational`]s.
///
/// Sizes here are at most a few hundred rows, so dense storage is simple and
/// fast enough; the large generalised matrices are assembled through their
/// Kronecker structure (see [`Matrix::kron`]) rather than by dense products.
#[derive(Clone, PartialEq, Eq)]
pub struct Matrix {
    rows: usize,
    cols: usize,
    data: Vec<Rational>,
}

/// The matrix has no inverse.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SingularMatrix;

impl fmt::Display for SingularMatrix {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("the matrix is singular")
    }
}

impl std::error::Error for SingularMatrix {}

impl Matrix {
    /// The `rows × cols` zero matrix.
    pub fn zeros(rows: usize, cols: usize) -> Self {
        Matrix { rows, cols, data: alloc::vec![Rational::zero(); rows * cols] }
    }

    /// The `n × n` identity.
    pub fn identity(n: usize) -> Self {
        let mut m = Self::zeros(n, n);
        for i in 0..n {
            m[(i, i)] = Rational::one();
        }
        m
    }

    /// A matrix from its rows. Panics if the rows are ragged (callers
    /// validate user input before building matrices).
    pub fn from_rows(rows: Vec<Vec<Rational>>) -> Self {
        let cols = rows.first().map_or(0, Vec::len);
        assert!(rows.iter().all(|r| r.len() == cols), "ragged rows");
        Matrix { rows: rows.len(), cols, data: rows.into_iter().flatten().collect() }
    }

    /// A matrix whose entry `(i, j)` is `f(i, j)`.
    pub fn from_fn(rows: usize, cols: usize, mut f: impl FnMut(usize, usize) -> Rational) -> Self {
        let mut data = Vec::with_capacity(rows * cols);
        for i in 0..rows {
            for j in 0..cols {
                data.push(f(i, j));
            }
        }
        Matrix { rows, cols, data }
    }

    /// The square matrix with `diagonal` on its diagonal.
    pub fn diagonal(diagonal: &[Rational]) -> Self {
        let mut m = Self::zeros(diagonal.len(), diagonal.len());
        for (i, d) in diagonal.iter().enumerate() {
            m[(i, i)] = d.clone();
        }
        m
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Row `i` as a slice.
    pub fn row(&self, i: usize) -> &[Rational] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }

    /// Iterates over rows.
    pub fn row_iter(&self) -> impl Iterator<Item = &[Rational]> {
        (0..self.rows).map(move |i| self.row(i))
    }

    /// The rows, each entry correctly rounded to f64 (infinite when too
    /// large), as the f64 plant and filters take them.
    pub fn to_f64_rows(&self) -> Vec<Vec<f64>> {
        self.row_iter().map(|r| r.iter().map(super::to_f64).collect()).collect()
    }

    /// The transpose.
    pub fn transpose(&self) -> Self {
        Self::from_fn(self.cols, self.rows, |i, j| self[(j, i)].clone())
    }

    /// The matrix product. Each row of `self` and each column of `rhs` is
    /// brought to integers over one common denominator, so the sums are
    /// integer sums and each entry is reduced once, not after every term.
    pub fn mul(&self, rhs: &Matrix) -> Self {
        assert_eq!(self.cols, rhs.rows, "inner dimensions differ");
        let rows: Vec<IntegerVector> = self.row_iter().map(IntegerVector::new).collect();
        let columns: Vec<IntegerVector> =
            (0..rhs.cols).map(|j| IntegerVector::from_iter((0..rhs.rows).map(|k| &rhs[(k, j)]))).collect();
        Self::from_fn(self.rows, rhs.cols, |i, j| {
            let (row, column) = (&rows[i], &columns[j]);
            let mut sum = BigInt::zero();
            for (a, b) in row.numerators.iter().zip(&column.numerators) {
                if !a.is_zero() && !b.is_zero() {
                    sum += a * b;
                }
            }
            if sum.is_zero() {
                Rational::zero()
            } else {
                Rational::new(sum, &row.denominator * &column.denominator)
            }
        })
    }

    /// `self * x` for a column vector `x`.
    pub fn mul_vec(&self, x: &[Rational]) -> Vec<Rational> {
        assert_eq!(self.cols, x.len(), "vector length differs");
        self.row_iter()
            .map(|row| {
                row.iter().zip(x).filter(|(a, _)| !a.is_zero()).fold(Rational::zero(), |acc, (a, b)| acc + a * b)
            })
            .collect()
    }

    /// Entry-wise sum.
    pub fn add(&self, rhs: &Matrix) -> Self {
        self.zip_with(rhs, |a, b| a + b)
    }

    /// Entry-wise difference.
    pub fn sub(&self, rhs: &Matrix) -> Self {
        self.zip_with(rhs, |a, b| a - b)
    }

    fn zip_with(&self, rhs: &Matrix, f: impl Fn(&Rational, &Rational) -> Rational) -> Self {
        assert_eq!((self.rows, self.cols), (rhs.rows, rhs.cols), "shapes differ");
        Matrix {
            rows: self.rows,
            cols: self.cols,
            data: self.data.iter().zip(&rhs.data).map(|(a, b)| f(a, b)).collect(),
        }
    }

    /// Every entry times `k`.
    pub fn scale(&self, k: &Rational) -> Self {
        Matrix { rows: self.rows, cols: self.cols, data: self.data.iter().map(|a| product(a, k)).collect() }
    }

    /// The Kronecker product `self ⊗ rhs`.
    pub fn kron(&self, rhs: &Matrix) -> Self {
        let mut out = Self::zeros(self.rows * rhs.rows, self.cols * rhs.cols);
        for i in 0..self.rows {
            for j in 0..self.cols {
                let a = &self[(i, j)];
                if a.is_zero() {
                    continue;
                }
                for k in 0..rhs.rows {
                    for l in 0..rhs.cols {
                        let b = &rhs[(k, l)];
                        if !b.is_zero() {
                            out[(i * rhs.rows + k, j * rhs.cols + l)] = product(a, b);
                        }
                    }
                }
            }
        }
        out
    }

    /// Writes `block` into `self` with its top-left corner at `(row, col)`.
    pub fn set_block(&mut self, row: usize, col: usize, block: &Matrix) {
        for i in 0..block.rows {
            for j in 0..block.cols {
                self[(row + i, col + j)] = block[(i, j)].clone();
            }
        }
    }

    /// The `rows × cols` block whose top-left corner is `(row, col)`.
    pub fn block(&self, row: usize, col: usize, rows: usize, cols: usize) -> Self {
        Self::from_fn(rows, cols, |i, j| self[(row + i, col + j)].clone())
    }

    /// The exact inverse, or [`SingularMatrix`].
    ///
    /// Each row is scaled to integers (`N = diag(L) A`, `A⁻¹ = N⁻¹ diag(L)`)
    /// and `[N | I]` is reduced by fraction-free Gauss–Jordan elimination
    /// (Bareiss): every entry stays an integer minor of `[N | I]`, the
    /// division by the previous pivot is exact, and no gcd is taken until
    /// the last step, one per entry.
    pub fn inverse(&self) -> Result<Self, SingularMatrix> {
        assert_eq!(self.rows, self.cols, "only square matrices have inverses");
        let n = self.rows;
        let scaled: Vec<IntegerVector> = self.row_iter().map(IntegerVector::new).collect();
        let width = 2 * n;
        let mut a: Vec<Vec<BigInt>> = scaled
            .iter()
            .enumerate()
            .map(|(i, row)| {
                let mut out = row.numerators.clone();
                out.extend((0..n).map(|j| if i == j { BigInt::one() } else { BigInt::zero() }));
                out
            })
            .collect();
        let mut previous = BigInt::one();
        for k in 0..n {
            let pivot_row = (k..n).find(|&r| !a[r][k].is_zero()).ok_or(SingularMatrix)?;
            a.swap(k, pivot_row);
            let pivot_line = a[k].clone();
            let pivot = &pivot_line[k];
            for (i, line) in a.iter_mut().enumerate() {
                if i == k {
                    continue;
                }
                let factor = line[k].clone();
                for j in 0..width {
                    let (x, y) = (&line[j], &pivot_line[j]);
                    if x.is_zero() && (factor.is_zero() || y.is_zero()) {
                        continue;
                    }
                    let value = pivot * x - &factor * y;
                    line[j] = if previous.is_one() { value } else { value / &previous };
                }
            }
            previous = pivot.clone();
        }
        // The left half is now diagonal: row i reads a[i][i] x = a[i][n + j].
        Ok(Self::from_fn(n, n, |i, j| {
            let numerator = &a[i][n + j];
            if numerator.is_zero() {
                Rational::zero()
            } else {
                Rational::new(numerator * &scaled[j].denominator, a[i][i].clone())
            }
        }))
    }

    /// True if every entry is exactly zero.
    pub fn is_zero(&self) -> bool {
        self.data.iter().all(Zero::is_zero)
    }

    /// Number of entries that are not exactly zero.
    pub fn nonzeros(&self) -> usize {
        self.data.iter().filter(|x| !x.is_zero()).count()
    }
}

/// A vector of rationals as integers over one common denominator:
/// `v[i] = numerators[i] / denominator`, the denominator the least common
/// multiple of the entries' denominators.
struct IntegerVector {
    numerators: Vec<BigInt>,
    denominator: BigInt,
}

impl IntegerVector {
    fn new(values: &[Rational]) -> Self {
        Self::from_iter(values.iter())
    }

    fn from_iter<'a>(values: impl Iterator<Item = &'a Rational> + Clone) -> Self {
        let denominator = values.clone().filter(|v| !v.is_zero()).fold(BigInt::one(), |acc, v| lcm(&acc, v.denom()));
        let numerators = values
            .map(|v| if v.denom() == &denominator { v.numer().clone() } else { v.numer() * (&denominator / v.denom()) })
            .collect();
        IntegerVector { numerators, denominator }
    }
}

impl Index<(usize, usize)> for Matrix {
    type Output = Rational;
    fn index(&self, (i, j): (usize, usize)) -> &Rational {
        assert!(i < self.rows && j < self.cols, "index out of bounds");
        &self.data[i * self.cols + j]
    }
}

impl IndexMut<(usize, usize)> for Matrix {
    fn index_mut(&mut self, (i, j): (usize, usize)) -> &mut Rational {
        assert!(i < self.rows && j < self.cols, "index out of bounds");
        &mut self.data[i * self.cols + j]
    }
}

impl fmt::Debug for Matrix {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let rows: Vec<Vec<alloc::string::String>> =
            self.row_iter().map(|r| r.iter().map(super::format_rational).collect()).collect();
        f.debug_list().entries(rows).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(n: i64) -> Rational {
        Rational::from_integer(n.into())
    }

    #[test]
    fn inverse_of_a_known_matrix() {
        // [[2, 1], [7, 4]]^-1 = [[4, -1], [-7, 2]] (determinant 1).
        let m = Matrix::from_rows(alloc::vec![alloc::vec![q(2), q(1)], alloc::vec![q(7), q(4)]]);
        let expected = Matrix::from_rows(alloc::vec![alloc::vec![q(4), q(-1)], alloc::vec![q(-7), q(2)]]);
        assert_eq!(m.inverse().unwrap(), expected);
        let singular = Matrix::from_rows(alloc::vec![alloc::vec![q(1), q(2)], alloc::vec![q(2), q(4)]]);
        assert_eq!(singular.inverse(), Err(SingularMatrix));
        // It is an error like the others, for `?` into a boxed error.
        let boxed: Box<dyn std::error::Error> = singular.inverse().unwrap_err().into();
        assert_eq!(boxed.to_string(), "the matrix is singular");
    }

    /// The textbook algorithms on reduced rationals, term by term: the
    /// second implementation the integer forms are checked against.
    fn reference_mul(a: &Matrix, b: &Matrix) -> Matrix {
        Matrix::from_fn(a.rows, b.cols, |i, j| {
            (0..a.cols).fold(Rational::zero(), |acc, k| acc + &a[(i, k)] * &b[(k, j)])
        })
    }

    fn reference_inverse(m: &Matrix) -> Option<Matrix> {
        let n = m.rows;
        let mut a = m.clone();
        let mut inv = Matrix::identity(n);
        for col in 0..n {
            let pivot = (col..n).find(|&r| !a[(r, col)].is_zero())?;
            for j in 0..n {
                a.data.swap(pivot * n + j, col * n + j);
                inv.data.swap(pivot * n + j, col * n + j);
            }
            let p = a[(col, col)].recip();
            for j in 0..n {
                a[(col, j)] *= &p;
                inv[(col, j)] *= &p;
            }
            for r in (0..n).filter(|&r| r != col) {
                let factor = a[(r, col)].clone();
                for j in 0..n {
                    let (x, y) = (&factor * &a[(col, j)], &factor * &inv[(col, j)]);
                    a[(r, j)] -= x;
                    inv[(r, j)] -= y;
                }
            }
        }
        Some(inv)
    }

    #[test]
    fn integer_forms_agree_with_the_textbook_algorithms() {
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = |zeros: bool| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            if zeros && seed.is_multiple_of(3) {
                return Rational::zero();
            }
            Rational::new(BigInt::from((seed >> 8) % 2001) - 1000, BigInt::from(1 + (seed >> 32) % 97))
        };
        let mut singular = 0;
        for n in 1..=7 {
            for zeros in [false, true] {
                let a = Matrix::from_fn(n, n, |_, _| next(zeros));
                let b = Matrix::from_fn(n, n + 1, |_, _| next(zeros));
                assert_eq!(a.mul(&b), reference_mul(&a, &b), "n = {n}");
                match reference_inverse(&a) {
                    Some(inv) => assert_eq!(a.inverse(), Ok(inv), "n = {n}"),
                    None => {
                        singular += 1;
                        assert_eq!(a.inverse(), Err(SingularMatrix));
                    }
                }
            }
            // A zero leading pivot forces a row exchange; a repeated row makes it singular.
            let mut swapped =
                Matrix::from_fn(n, n, |i, j| if (i + 1) % n == j { next(false) } else { Rational::zero() });
            if n > 1 {
                swapped[(0, 0)] = Rational::zero();
            }
            assert_eq!(swapped.inverse().ok(), reference_inverse(&swapped), "n = {n}");
            if n > 1 {
                let mut repeated = Matrix::from_fn(n, n, |_, _| next(false));
                for j in 0..n {
                    repeated[(n - 1, j)] = repeated[(0, j)].clone();
                }
                assert_eq!(repeated.inverse(), Err(SingularMatrix));
            }
        }
        assert!(singular < 14, "most random matrices are invertible");
    }

    #[test]
    fn kronecker_mixed_product() {
        let a = Matrix::from_fn(2, 3, |i, j| q((i * 3 + j) as i64 - 2));
        let b = Matrix::from_fn(3, 2, |i, j| q((i + 2 * j) as i64));
        let c = Matrix::from_fn(2, 2, |i, j| q(i as i64 - j as i64 + 1));
        let d = Matrix::from_fn(2, 1, |i, _| q(3 - i as i64));
        assert_eq!(a.kron(&c).mul(&b.kron(&d)), a.mul(&b).kron(&c.mul(&d)));
    }
}
