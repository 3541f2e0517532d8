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

/// `out = x · y` for `m × m` row-major matrices, each entry summed from
/// `k = 0` up.
fn mul(x: &[f64], y: &[f64], m: usize, out: &mut [f64]) {
    if m == 0 {
        return;
    }
    for (out_row, x_row) in out.chunks_exact_mut(m).zip(x.chunks_exact(m)) {
        for (c, slot) in out_row.iter_mut().enumerate() {
            let column = y.iter().skip(c).step_by(m);
            *slot = x_row.iter().zip(column).fold(0.0, |sum, (a, b)| sum + a * b);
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
    if m == 0 {
        return 0.0;
    }
    (0..m).map(|c| a.iter().skip(c).step_by(m).take(m).map(|&v| magnitude(v)).sum::<f64>()).fold(0.0, f64::max)
}

/// Entry `i` of `x`, NaN if there is none. The solver's indices are always
/// in range for the sizes its callers check; reading through this keeps
/// every access free of a panic path all the same.
fn entry(x: &[f64], i: usize) -> f64 {
    x.get(i).copied().unwrap_or(f64::NAN)
}

/// `x[i] ← f(x[i])`, if `x` has an entry `i`.
fn update(x: &mut [f64], i: usize, f: impl FnOnce(f64) -> f64) {
    if let Some(v) = x.get_mut(i) {
        *v = f(*v);
    }
}

/// Solves `P X = Q` for `X` by Gaussian elimination with partial pivoting,
/// overwriting `p` and leaving `X` in `q`; false if a pivot is zero (or
/// either matrix is smaller than `m × m`).
fn solve_in_place(p: &mut [f64], q: &mut [f64], m: usize) -> bool {
    let mm = m * m;
    if p.len() < mm || q.len() < mm {
        return false;
    }
    for col in 0..m {
        let pivot = (col..m)
            .max_by(|&i, &j| magnitude(entry(p, i * m + col)).total_cmp(&magnitude(entry(p, j * m + col))))
            .unwrap_or(col);
        let pivot_value = entry(p, pivot * m + col);
        if pivot_value == 0.0 || !pivot_value.is_finite() {
            return false;
        }
        if pivot != col {
            for c in 0..m {
                let (a, b) = (pivot * m + c, col * m + c);
                if a < mm && b < mm {
                    p.swap(a, b);
                    q.swap(a, b);
                }
            }
        }
        let diagonal = entry(p, col * m + col);
        for r in col + 1..m {
            let factor = entry(p, r * m + col) / diagonal;
            if factor == 0.0 {
                continue;
            }
            for c in col..m {
                let pivot_row = entry(p, col * m + c);
                update(p, r * m + c, |v| v - factor * pivot_row);
            }
            for c in 0..m {
                let pivot_row = entry(q, col * m + c);
                update(q, r * m + c, |v| v - factor * pivot_row);
            }
        }
    }
    for col in (0..m).rev() {
        let diagonal = entry(p, col * m + col);
        for c in 0..m {
            let mut value = entry(q, col * m + c);
            for k in col + 1..m {
                value -= entry(p, col * m + k) * entry(q, k * m + c);
            }
            update(q, col * m + c, |_| value / diagonal);
        }
    }
    true
}

/// `x ← y`, entry by entry.
fn copy(x: &mut [f64], y: &[f64]) {
    for (x, &y) in x.iter_mut().zip(y) {
        *x = y;
    }
}

/// `a ← e^a` for an `m × m` row-major matrix; `scratch` has at least
/// [`exp_scratch_len`]`(m)` entries. A non-finite entry (or a failed
/// solve, which the scaling rules out for finite input), or a matrix or
/// scratch smaller than that, leaves NaN in every entry.
pub fn exp_into(a: &mut [f64], m: usize, scratch: &mut [f64]) {
    if m == 0 {
        // The empty matrix, whose exponential is empty.
        return;
    }
    let mm = m * m;
    let (Some(a), Some(scratch)) = (a.get_mut(..mm), scratch.get_mut(..exp_scratch_len(m))) else {
        a.fill(f64::NAN);
        return;
    };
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
    let mut parts = scratch.chunks_exact_mut(mm.max(1));
    let (Some(a2), Some(a4), Some(a6), Some(u), Some(v), Some(t)) =
        (parts.next(), parts.next(), parts.next(), parts.next(), parts.next(), parts.next())
    else {
        // Unreachable: the scratch holds six m × m parts.
        a.fill(f64::NAN);
        return;
    };
    mul(a, a, m, a2);
    mul(a2, a2, m, a4);
    mul(a4, a2, m, a6);
    let b = &PADE_13;
    let identity = |i: usize| if i / m == i % m { 1.0 } else { 0.0 };
    let powers = |(i, ((x2, x4), x6)): (usize, ((&f64, &f64), &f64))| (i, *x2, *x4, *x6);
    // U = A [A6 (b13 A6 + b11 A4 + b9 A2) + b7 A6 + b5 A4 + b3 A2 + b1 I]
    for (t, (_, x2, x4, x6)) in t.iter_mut().zip(a2.iter().zip(a4.iter()).zip(a6.iter()).enumerate().map(powers)) {
        *t = b[13] * x6 + b[11] * x4 + b[9] * x2;
    }
    mul(a6, t, m, u);
    for (u, (i, x2, x4, x6)) in u.iter_mut().zip(a2.iter().zip(a4.iter()).zip(a6.iter()).enumerate().map(powers)) {
        *u += b[7] * x6 + b[5] * x4 + b[3] * x2 + b[1] * identity(i);
    }
    copy(t, u);
    mul(a, t, m, u);
    // V = A6 (b12 A6 + b10 A4 + b8 A2) + b6 A6 + b4 A4 + b2 A2 + b0 I
    for (t, (_, x2, x4, x6)) in t.iter_mut().zip(a2.iter().zip(a4.iter()).zip(a6.iter()).enumerate().map(powers)) {
        *t = b[12] * x6 + b[10] * x4 + b[8] * x2;
    }
    mul(a6, t, m, v);
    for (v, (i, x2, x4, x6)) in v.iter_mut().zip(a2.iter().zip(a4.iter()).zip(a6.iter()).enumerate().map(powers)) {
        *v += b[6] * x6 + b[4] * x4 + b[2] * x2 + b[0] * identity(i);
    }
    // (V − U) R = V + U
    for ((difference, sum), (&ui, &vi)) in a2.iter_mut().zip(a.iter_mut()).zip(u.iter().zip(v.iter())) {
        *difference = vi - ui;
        *sum = vi + ui;
    }
    if !solve_in_place(a2, a, m) {
        a.fill(f64::NAN);
        return;
    }
    for _ in 0..squarings {
        copy(a2, a);
        mul(a2, a2, m, a);
    }
}

/// `out = ∫₀ʰ e^{Jτ} dτ` for the `n × n` row-major generator `j`: the
/// top-right block of `exp([[Jh, hI], [0, 0]])`. Then one sample of
/// `z' = J z + c` with `c` held is `z ← z + out · (J z + c)`, exactly.
/// `scratch` has at least [`flow_scratch_len`]`(n)` entries (with less,
/// `out` is NaN).
pub fn flow_integral_into(j: &[f64], n: usize, h: f64, out: &mut [f64], scratch: &mut [f64]) {
    if n == 0 {
        return;
    }
    // Checked, so that the optimiser knows m ≠ 0 and the chunks below have no panic path.
    let split = n.checked_mul(2).and_then(|m| Some((m, scratch.split_at_mut_checked(m.checked_mul(m)?)?)));
    let Some((m, (augmented, rest))) = split else {
        out.fill(f64::NAN);
        return;
    };
    augmented.fill(0.0);
    for (r, (row, j_row)) in augmented.chunks_exact_mut(m).zip(j.chunks_exact(n)).enumerate() {
        for (slot, &jv) in row.iter_mut().zip(j_row) {
            *slot = jv * h;
        }
        update(row, n + r, |_| h);
    }
    exp_into(augmented, m, rest);
    for (out_row, row) in out.chunks_exact_mut(n).zip(augmented.chunks_exact(m)) {
        copy(out_row, row.get(n..).unwrap_or(&[]));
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
    for (slot, ((&b, &p), &a)) in out.iter_mut().zip(base.iter().zip(perception).zip(action)) {
        *slot = b + rates.perception * p + rates.action * a;
    }
}

/// [`flow_integral_into`] of the generator [`generator_into`] forms from
/// `parts` at `rates`: the `Ψ` of one exponential update.
/// `scratch` has at least `n² +` [`flow_scratch_len`]`(n)` entries (with
/// less, `out` is NaN).
pub fn flow_of_parts_into(
    parts: [&[f64]; 3],
    n: usize,
    rates: LearningRates,
    h: f64,
    out: &mut [f64],
    scratch: &mut [f64],
) {
    let Some((j, rest)) = n.checked_mul(n).and_then(|nn| scratch.split_at_mut_checked(nn)) else {
        out.fill(f64::NAN);
        return;
    };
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

    #[test]
    fn a_short_scratch_gives_nan_not_a_panic() {
        let part = [0.5; 4];
        let rates = LearningRates { perception: 1.0, action: 1.0 };
        let enough = 4 + flow_scratch_len(2);
        let mut scratch = [0.0; 4 + 4 * 4 + 6 * 16];
        assert_eq!(scratch.len(), enough);
        for short in [0, 3, 4, enough - 1] {
            let mut out = [0.0; 4];
            flow_of_parts_into([&part, &part, &part], 2, rates, 0.1, &mut out, &mut scratch[..short]);
            assert!(out.iter().all(|v| v.is_nan()), "scratch of {short}: {out:?}");
        }
        let mut out = [0.0; 4];
        flow_of_parts_into([&part, &part, &part], 2, rates, 0.1, &mut out, &mut scratch);
        let expected = flow_of_parts::<2, 4>(&[[[0.5; 2]; 2]; 3], rates, 0.1);
        assert_eq!(out, *expected.as_flattened());
    }
}
