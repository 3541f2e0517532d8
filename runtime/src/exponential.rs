//! The matrix exponential in f64, for the exponential belief update
//! (`integrator: exponential`): dense, no allocation, no panics.
//!
//! [`exp_into`] computes `e^A` by scaling and squaring with the [13/13]
//! Padé approximant (Higham, *The scaling and squaring method for the
//! matrix exponential revisited*, 2005): `A` is scaled by `2^-s` until its
//! 1-norm is at most θ₁₃ = 5.37, where the approximant's backward error is
//! below the unit roundoff, and the result is squared `s` times.
//! [`flow_integral_into`] gives `Ψ = ∫₀ʰ e^{Jτ} dτ = h φ₁(Jh)` as the
//! top-right block of the exponential of the augmented matrix
//! `[[Jh, hI], [0, 0]]`, so no `J⁻¹` is needed (J may be singular). The
//! slice functions take their scratch from the caller; [`exp`] and
//! [`flow_integral`] are the same on fixed-size arrays.
//!
//! A non-finite input gives a matrix of NaN, never a panic.

use crate::agent::LearningRates;

/// The numerator coefficients `b_0 … b_13` of the [13/13] Padé approximant
/// of `e^x` (integers, exact in f64 up to `b_2`; the larger ones are their
/// correctly rounded values).
const PADE_13: [f64; 14] = [
    64_764_752_532_480_000.0,
    32_382_376_266_240_000.0,
    7_771_770_303_897_600.0,
    1_187_353_796_428_800.0,
    129_060_195_264_000.0,
    10_559_470_521_600.0,
    670_442_572_800.0,
    33_522_128_640.0,
    1_323_241_920.0,
    40_840_800.0,
    960_960.0,
    16_380.0,
    182.0,
    1.0,
];

/// θ₁₃: the largest 1-norm for which the [13/13] approximant is used
/// unscaled (Higham 2005, table 2.3).
const THETA_13: f64 = 5.371_920_351_148_152;

/// Scratch [`exp_into`] needs for an `m × m` matrix.
pub const fn exp_scratch_len(m: usize) -> usize {
    6 * m * m
}

/// Scratch [`flow_integral_into`] needs for an `n × n` generator.
pub const fn flow_scratch_len(n: usize) -> usize {
    4 * n * n + exp_scratch_len(2 * n)
}

/// `out = x · y` for `m × m` row-major matrices.
fn mul(x: &[f64], y: &[f64], m: usize, out: &mut [f64]) {
    for r in 0..m {
        for c in 0..m {
            let mut sum = 0.0;
            for k in 0..m {
                sum += x[r * m + k] * y[k * m + c];
            }
            out[r * m + c] = sum;
        }
    }
}

/// `|x|` (`f64::abs` is not in `core` before Rust 1.85).
fn magnitude(x: f64) -> f64 {
    if x < 0.0 {
        -x
    } else {
        x
    }
}

/// The largest column sum of absolute values.
fn one_norm(a: &[f64], m: usize) -> f64 {
    (0..m).map(|c| (0..m).map(|r| magnitude(a[r * m + c])).sum::<f64>()).fold(0.0, f64::max)
}

/// Solves `P X = Q` for `X` by Gaussian elimination with partial pivoting,
/// overwriting `p` and leaving `X` in `q`; false if a pivot is zero.
fn solve_in_place(p: &mut [f64], q: &mut [f64], m: usize) -> bool {
    for col in 0..m {
        let pivot =
            (col..m).max_by(|&i, &j| magnitude(p[i * m + col]).total_cmp(&magnitude(p[j * m + col]))).unwrap_or(col);
        if p[pivot * m + col] == 0.0 || !p[pivot * m + col].is_finite() {
            return false;
        }
        if pivot != col {
            for c in 0..m {
                p.swap(pivot * m + c, col * m + c);
                q.swap(pivot * m + c, col * m + c);
            }
        }
        let diagonal = p[col * m + col];
        for r in col + 1..m {
            let factor = p[r * m + col] / diagonal;
            if factor == 0.0 {
                continue;
            }
            for c in col..m {
                p[r * m + c] -= factor * p[col * m + c];
            }
            for c in 0..m {
                q[r * m + c] -= factor * q[col * m + c];
            }
        }
    }
    for col in (0..m).rev() {
        let diagonal = p[col * m + col];
        for c in 0..m {
            let mut value = q[col * m + c];
            for k in col + 1..m {
                value -= p[col * m + k] * q[k * m + c];
            }
            q[col * m + c] = value / diagonal;
        }
    }
    true
}

/// `a ← e^a` for an `m × m` row-major matrix; `scratch` has at least
/// [`exp_scratch_len`]`(m)` entries. A non-finite entry (or a failed
/// solve, which the scaling rules out for finite input) leaves NaN in
/// every entry.
pub fn exp_into(a: &mut [f64], m: usize, scratch: &mut [f64]) {
    let mm = m * m;
    let a = &mut a[..mm];
    let norm = one_norm(a, m);
    if !norm.is_finite() {
        a.fill(f64::NAN);
        return;
    }
    // The smallest s ≥ 0 with ‖A‖₁ / 2^s ≤ θ₁₃; scaling by powers of two is exact.
    let (mut squarings, mut scale) = (0u32, 1.0);
    while norm * scale > THETA_13 {
        scale *= 0.5;
        squarings += 1;
    }
    for v in a.iter_mut() {
        *v *= scale;
    }
    let (a2, rest) = scratch.split_at_mut(mm);
    let (a4, rest) = rest.split_at_mut(mm);
    let (a6, rest) = rest.split_at_mut(mm);
    let (u, rest) = rest.split_at_mut(mm);
    let (v, rest) = rest.split_at_mut(mm);
    let t = &mut rest[..mm];
    mul(a, a, m, a2);
    mul(a2, a2, m, a4);
    mul(a4, a2, m, a6);
    let b = &PADE_13;
    let identity = |i: usize| if i / m == i % m { 1.0 } else { 0.0 };
    // U = A [A6 (b13 A6 + b11 A4 + b9 A2) + b7 A6 + b5 A4 + b3 A2 + b1 I]
    for i in 0..mm {
        t[i] = b[13] * a6[i] + b[11] * a4[i] + b[9] * a2[i];
    }
    mul(a6, t, m, u);
    for i in 0..mm {
        u[i] += b[7] * a6[i] + b[5] * a4[i] + b[3] * a2[i] + b[1] * identity(i);
    }
    t.copy_from_slice(u);
    mul(a, t, m, u);
    // V = A6 (b12 A6 + b10 A4 + b8 A2) + b6 A6 + b4 A4 + b2 A2 + b0 I
    for i in 0..mm {
        t[i] = b[12] * a6[i] + b[10] * a4[i] + b[8] * a2[i];
    }
    mul(a6, t, m, v);
    for i in 0..mm {
        v[i] += b[6] * a6[i] + b[4] * a4[i] + b[2] * a2[i] + b[0] * identity(i);
    }
    // (V − U) R = V + U
    for i in 0..mm {
        let (ui, vi) = (u[i], v[i]);
        a2[i] = vi - ui;
        a[i] = vi + ui;
    }
    if !solve_in_place(a2, a, m) {
        a.fill(f64::NAN);
        return;
    }
    for _ in 0..squarings {
        a2.copy_from_slice(a);
        mul(a2, a2, m, a);
    }
}

/// `out = ∫₀ʰ e^{Jτ} dτ` for the `n × n` row-major generator `j`: the
/// top-right block of `exp([[Jh, hI], [0, 0]])`. Then one sample of
/// `z' = J z + c` with `c` held is `z ← z + out · (J z + c)`, exactly.
/// `scratch` has at least [`flow_scratch_len`]`(n)` entries.
pub fn flow_integral_into(j: &[f64], n: usize, h: f64, out: &mut [f64], scratch: &mut [f64]) {
    let m = 2 * n;
    let (augmented, rest) = scratch.split_at_mut(m * m);
    augmented.fill(0.0);
    for r in 0..n {
        for c in 0..n {
            augmented[r * m + c] = j[r * n + c] * h;
        }
        augmented[r * m + n + r] = h;
    }
    exp_into(augmented, m, rest);
    for r in 0..n {
        out[r * n..(r + 1) * n].copy_from_slice(&augmented[r * m + n..r * m + m]);
    }
}

/// [`exp_into`] on an array.
pub fn exp<const M: usize>(a: &[[f64; M]; M]) -> [[f64; M]; M] {
    let mut out = *a;
    let mut scratch = [[[0.0; M]; M]; 6];
    exp_into(out.as_flattened_mut(), M, scratch.as_flattened_mut().as_flattened_mut());
    out
}

/// [`flow_integral_into`] on arrays; `M2` is `2 N`, the augmented size
/// (checked at compile time).
pub fn flow_integral<const N: usize, const M2: usize>(j: &[[f64; N]; N], h: f64) -> [[f64; N]; N] {
    const { assert!(M2 == 2 * N, "M2 must be twice N") };
    let mut out = [[0.0; N]; N];
    let mut scratch = [[[0.0; M2]; M2]; 7];
    flow_integral_into(j.as_flattened(), N, h, out.as_flattened_mut(), scratch.as_flattened_mut().as_flattened_mut());
    out
}

/// `J = base + α_μ perception + α_u action`, entry by entry, from the three
/// parts of `activeinf_exact::agent_model::FlowGenerator` (each `n × n`
/// row-major).
pub fn generator_into(parts: [&[f64]; 3], rates: LearningRates, out: &mut [f64]) {
    let [base, perception, action] = parts;
    for (i, slot) in out.iter_mut().enumerate().take(base.len()) {
        *slot = base[i] + rates.perception * perception[i] + rates.action * action[i];
    }
}

/// [`flow_integral_into`] of the generator [`generator_into`] forms from
/// `parts` at `rates`: the `Ψ` of one exponential update.
/// `scratch` has at least `n² +` [`flow_scratch_len`]`(n)` entries.
pub fn flow_of_parts_into(
    parts: [&[f64]; 3],
    n: usize,
    rates: LearningRates,
    h: f64,
    out: &mut [f64],
    scratch: &mut [f64],
) {
    let (j, rest) = scratch.split_at_mut(n * n);
    generator_into(parts, rates, j);
    flow_integral_into(j, n, h, out, rest);
}

/// [`flow_of_parts_into`] on arrays; `M2` is `2 N`.
pub fn flow_of_parts<const N: usize, const M2: usize>(
    parts: &[[[f64; N]; N]; 3],
    rates: LearningRates,
    h: f64,
) -> [[f64; N]; N] {
    let mut j = [[0.0; N]; N];
    generator_into(
        [parts[0].as_flattened(), parts[1].as_flattened(), parts[2].as_flattened()],
        rates,
        j.as_flattened_mut(),
    );
    flow_integral::<N, M2>(&j, h)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close<const M: usize>(x: &[[f64; M]; M], y: &[[f64; M]; M], tolerance: f64) -> bool {
        x.iter().flatten().zip(y.iter().flatten()).all(|(a, b)| (a - b).abs() <= tolerance * (1.0 + b.abs()))
    }

    #[test]
    fn a_diagonal_matrix_exponentiates_entrywise() {
        let d = [[-1.0e4, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 3.0]];
        let e = exp(&d);
        let expected = [[(-1.0e4f64).exp(), 0.0, 0.0], [0.0, 0.5f64.exp(), 0.0], [0.0, 0.0, 3.0f64.exp()]];
        // The small entries pay for the 11 squarings the large one needs
        // (‖D‖₁ = 10⁴): a few ulps each.
        assert!(close(&e, &expected, 1e-12), "{e:?}");
    }

    #[test]
    fn a_nilpotent_matrix_has_a_finite_series() {
        // N³ = 0: e^N = I + N + N²/2.
        let n = [[0.0, 2.0, -3.0], [0.0, 0.0, 4.0], [0.0, 0.0, 0.0]];
        let expected = [[1.0, 2.0, -3.0 + 4.0], [0.0, 1.0, 4.0], [0.0, 0.0, 1.0]];
        assert!(close(&exp(&n), &expected, 4.0 * f64::EPSILON), "{:?}", exp(&n));
    }

    #[test]
    fn a_rotation_generator_gives_cosines_and_sines() {
        for theta in [0.1f64, 2.0, 40.0] {
            let e = exp(&[[0.0, -theta], [theta, 0.0]]);
            let expected = [[theta.cos(), -theta.sin()], [theta.sin(), theta.cos()]];
            assert!(close(&e, &expected, 1e-13 * theta.max(1.0)), "θ = {theta}: {e:?}");
        }
    }

    #[test]
    fn the_flow_integral_of_a_scalar_is_its_closed_form() {
        // ∫₀ʰ e^{λτ} dτ = (e^{λh} − 1)/λ, and h for λ = 0.
        let h = 1e-3;
        for lambda in [-1.1e4f64, -1.0, 2.5] {
            let psi = flow_integral::<1, 2>(&[[lambda]], h)[0][0];
            let expected = (lambda * h).exp_m1() / lambda;
            assert!((psi - expected).abs() <= 1e-14 * expected.abs(), "λ = {lambda}: {psi} vs {expected}");
        }
        assert_eq!(flow_integral::<1, 2>(&[[0.0]], h)[0][0], h);
    }

    #[test]
    fn the_flow_integral_of_a_singular_generator_needs_no_inverse() {
        // J = [[0, 1], [0, 0]]: ∫₀ʰ (I + Jτ) dτ = [[h, h²/2], [0, h]].
        let h = 0.5;
        let psi = flow_integral::<2, 4>(&[[0.0, 1.0], [0.0, 0.0]], h);
        assert!(close(&psi, &[[h, h * h / 2.0], [0.0, h]], 4.0 * f64::EPSILON), "{psi:?}");
    }

    #[test]
    fn the_flow_steps_a_stiff_system_exactly() {
        // z' = λ z + c from z₀: z(h) = e^{λh} z₀ + (e^{λh} − 1) c/λ, whatever λh.
        let (lambda, c, z0, h) = (-1.1e4f64, 3.0, 0.7, 1e-3);
        let psi = flow_integral::<1, 2>(&[[lambda]], h)[0][0];
        let stepped = z0 + psi * (lambda * z0 + c);
        let exact = (lambda * h).exp() * z0 + (lambda * h).exp_m1() * c / lambda;
        assert!((stepped - exact).abs() < 1e-15, "{stepped} vs {exact}");
    }

    #[test]
    fn non_finite_input_gives_nan_not_a_panic() {
        let e = exp(&[[f64::INFINITY, 0.0], [0.0, 1.0]]);
        assert!(e.iter().flatten().all(|v| v.is_nan()));
    }
}
