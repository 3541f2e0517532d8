//! The parts of every `activeinf!` agent that do not depend on its model:
//! the sample window and the embedding order it supports, the Taylor
//! expansion of the action, and the run-time forming of the transition
//! matrix. The generated type keeps its belief, output and action in plain
//! fields, which its unrolled full-order update reads directly, and calls
//! these for the rest.

use crate::agent::within;
use crate::scalar::Scalar;
use crate::sparse::{push_sample, table_index, OrderTables};

/// The last output samples of an on-line agent (`LEN = q · WINDOW_LEN`
/// values, oldest sample first) and the embedding order they support.
#[derive(Debug, Clone)]
pub struct SampleWindow<const LEN: usize, S = f64> {
    samples: [S; LEN],
    filled: usize,
    order: usize,
}

impl<const LEN: usize, S: Scalar> SampleWindow<LEN, S> {
    /// A window that has seen no sample: embedding order 0.
    pub const EMPTY: Self = SampleWindow { samples: [S::ZERO; LEN], filled: 0, order: 0 };

    /// The samples, oldest first.
    #[inline]
    pub fn samples(&self) -> &[S; LEN] {
        &self.samples
    }

    /// The embedding order the samples so far support.
    #[inline]
    pub fn order(&self) -> usize {
        self.order
    }

    /// The next sample as the window predicts it, or `None` before the
    /// first sample: see [`extrapolate`].
    #[inline]
    pub fn extrapolate<const Q: usize>(&self) -> Option<[S; Q]> {
        if self.filled == 0 {
            return None;
        }
        let mut next = [S::ZERO; Q];
        extrapolate(&self.samples, self.order.min(EXTRAPOLATION_DEGREE), &mut next);
        Some(next)
    }

    /// Pushes the output sample `y` (oldest sample out).
    #[inline(always)]
    pub fn push(&mut self, y: &[S]) {
        push_sample(&mut self.samples, y);
    }

    /// Takes the output sample `y` below the full order (the last of
    /// `tables`, which hold the orders the agent runs at, ascending): counts
    /// it and raises the order. If the full order is active from `y` on, it
    /// returns `true` and leaves `y` to the caller, which forms ỹ as on every
    /// full-order sample (from the samples before the push and `y`) and then
    /// pushes it; otherwise it pushes `y`, writes ỹ at the active order to
    /// `output` from that order's sparse table, and returns `false`. Out of
    /// line and cold: it runs for the first few samples only, and keeping
    /// its code and stack frame out of the caller's full-order path keeps
    /// that path lean.
    #[cold]
    #[inline(never)]
    pub fn warm_up(&mut self, y: &[S], tables: &[OrderTables<'_, S>], output: &mut [S]) -> bool {
        let full = tables.last().map_or(0, |t| t.order);
        let full_window = tables.last().map_or(0, |t| t.window_len);
        if self.filled < full_window {
            self.filled += 1;
            self.order = tables.iter().rev().find(|t| t.window_len <= self.filled).map_or(0, |t| t.order);
        }
        if self.order == full {
            return true;
        }
        self.push(y);
        if let Some(table) = tables.get(Self::table(tables, self.order)) {
            table.differentiate(&self.samples, y.len(), output);
        }
        false
    }

    /// Index in `tables` of the table the agent runs from now.
    #[inline]
    pub fn table_index(&self, tables: &[OrderTables<'_, S>]) -> usize {
        Self::table(tables, self.order)
    }

    fn table(tables: &[OrderTables<'_, S>], order: usize) -> usize {
        table_index(tables.iter().map(|t| t.order), order)
    }

    /// Runs at embedding order `order` (clamped to the full order; an order
    /// without a table runs at the next lower one, see [`table_index`]) as
    /// if its window were just full: for an agent handed ỹ directly.
    pub fn set_order(&mut self, order: usize, tables: &[OrderTables<'_, S>]) {
        let table = tables.get(Self::table(tables, order));
        self.order = table.map_or(0, |t| t.order);
        self.filled = table.map_or(0, |t| t.window_len);
    }
}

/// The degree of the extrapolation that replaces a missing sample (capped
/// by the active embedding order): 1, the line through the last two
/// samples, `2y_{k−1} − y_{k−2}`.
///
/// Measured on table 5.1 (docs/findings.md, "Bad and missing samples"):
/// degree 1 kept the loop tracking with up to 30 % of samples dropped.
/// Degree p (3) is exact for cubics but re-uses its own earlier guesses with
/// weights up to 6, so its errors compound: the loop diverged at 30 %.
/// Holding the last sample (degree 0) put a kink of `y′h/h³` into the third
/// difference and ran away at 20 % for one seed. The model's prediction
/// `C μ̃⁽⁰⁾` is biased toward the reference and diverged at 10 %.
pub const EXTRAPOLATION_DEGREE: usize = 1;

/// The next sample of a window of `out.len()`-channel samples (oldest
/// first) as the polynomial of degree `order` through its newest `order + 1`
/// samples predicts it: `Σ_{j=1}^{order+1} (−1)^{j+1} C(order+1, j) y_{k−j}`,
/// the sample whose `(order+1)`-th backward difference is zero (order 0
/// holds the last sample). Agents call it with
/// [`EXTRAPOLATION_DEGREE`] for a missing sample. The binomial coefficients
/// are integers, exact in f32 and f64.
pub fn extrapolate<S: Scalar>(window: &[S], order: usize, out: &mut [S]) {
    let q = out.len();
    let samples = window.len() / q.max(1);
    let taken = (order + 1).min(samples);
    out.fill(S::ZERO);
    let mut binomial = S::ONE;
    for j in 1..=taken {
        // C(taken, j) from C(taken, j − 1).
        binomial = binomial * S::from_count((taken + 1 - j) as u32) / S::from_count(j as u32);
        let sign = if j % 2 == 1 { S::ONE } else { -S::ONE };
        let start = (samples - j) * q;
        for (slot, &y) in out.iter_mut().zip(window.iter().skip(start)) {
            *slot += sign * binomial * y;
        }
    }
}

/// `[set_point, 0, …]`: a generalised reference whose higher derivatives are
/// zero.
#[inline]
pub fn set_point_reference<S: Scalar, const N: usize, const NP: usize>(set_point: [S; N]) -> [S; NP] {
    let mut reference = [S::ZERO; NP];
    for (r, s) in reference.iter_mut().zip(set_point) {
        *r = s;
    }
    reference
}

/// The first `L` entries of `values` as an array: a sample from a slice,
/// or the zeroth order of a generalised vector.
/// Entries `values` does not have stay zero.
#[inline]
pub fn leading<S: Scalar, const L: usize>(values: &[S]) -> [S; L] {
    let mut first = [S::ZERO; L];
    for (slot, v) in first.iter_mut().zip(values) {
        *slot = *v;
    }
    first
}

/// The output sample in the first `Q` entries of `y`; a component `y` does
/// not have is NaN, and so counts as missing.
#[inline]
pub fn sample<S: Scalar, const Q: usize>(y: &[S]) -> [S; Q] {
    let mut sample = [S::NAN; Q];
    for (slot, v) in sample.iter_mut().zip(y) {
        *slot = *v;
    }
    sample
}

/// `m x` for the first `C` entries of `x` (entries `x` does not have count
/// as zero): the output a model predicts, `C μ⁽⁰⁾`, or its feedthrough `D u⁽⁰⁾`.
#[inline]
pub fn matrix_vector<S: Scalar, const R: usize, const C: usize>(m: &[[S; C]; R], x: &[S]) -> [S; R] {
    let mut out = [S::ZERO; R];
    for (slot, row) in out.iter_mut().zip(m) {
        *slot = row.iter().zip(x).map(|(&a, &b)| a * b).sum();
    }
    out
}

/// `sample` with every component beyond `bound` (or not finite) replaced
/// by the same component of `predicted`: a bad or missing sample becomes
/// the agent's own prediction of it.
#[inline]
pub fn substitute<S: Scalar, const Q: usize>(mut sample: [S; Q], predicted: [S; Q], bound: S) -> [S; Q] {
    for (v, p) in sample.iter_mut().zip(predicted) {
        if !within(*v, bound) {
            *v = p;
        }
    }
    sample
}

/// Copies the generalised output `y` into `output`, keeping the previous
/// value of each entry of `y` that is not finite or beyond `bound`; tells
/// whether there was one (the sample then counts as missing).
pub fn observe_generalised<S: Scalar>(output: &mut [S], y: &[S], bound: S) -> bool {
    let mut bad = false;
    for (slot, &v) in output.iter_mut().zip(y) {
        if within(v, bound) {
            *slot = v;
        } else {
            bad = true;
        }
    }
    bad
}

/// ỹ = `difference · window` for a difference matrix `E ⊗ I_q` whose `E` is
/// dense (a least-squares fit), with `window` the samples `before` a push
/// of `newest` followed by `newest` (`q = newest.len()` channels): row
/// `d·q + i` reads channel `i` of each sample, `Σ_j difference[d·q+i][j·q+i]
/// · window[j·q+i]`, summed from the oldest sample on, the terms and order
/// of the unrolled sum generated code writes for a short window (which
/// skips exact zeros; here a zero entry adds a zero). For a long window a
/// loop over the emitted `DIFFERENCE` is the same arithmetic in a fraction
/// of the code. Reading `newest` from the caller rather than from the
/// window it was just stored to keeps the load of a just-stored sample off
/// the path from the sample to the action.
///
/// The loop runs sample by sample with every row at once: each row's sum
/// keeps its order, and the rows' chains of additions run side by side
/// rather than one after another (a row's chain is as long as the window).
#[inline]
pub fn differentiate_dense<S: Scalar, const QP: usize, const QW: usize>(
    difference: &[[S; QW]; QP],
    before: &[S; QW],
    newest: &[S],
) -> [S; QP] {
    let q = newest.len().max(1);
    let mut out = [S::ZERO; QP];
    let window = before.iter().skip(q).chain(newest);
    for (c, &sample) in window.enumerate() {
        // Column c holds channel c mod q, which rows c mod q, c mod q + q, … read.
        let rows = out.iter_mut().zip(difference).skip(c % q).step_by(q);
        if c < q {
            for (slot, row) in rows {
                *slot = row.get(c).map_or(S::ZERO, |&e| e * sample);
            }
        } else {
            for (slot, row) in rows {
                *slot += row.get(c).map_or(S::ZERO, |&e| e * sample);
            }
        }
    }
    out
}

/// The action `τ` seconds after the last update as the Taylor expansion of
/// the generalised action `ũ` (`L` inputs, orders `0..inverse_factorials.len()`),
/// `u(t+τ) = Σ_k ũ⁽ᵏ⁾ τ^k/k!`, by Horner's rule from the highest order down.
#[inline]
pub fn action_at<S: Scalar, const L: usize>(action: &[S], inverse_factorials: &[S], tau: S) -> [S; L] {
    let mut u = [S::ZERO; L];
    for (i, slot) in u.iter_mut().enumerate() {
        *slot = inverse_factorials
            .iter()
            .enumerate()
            .rev()
            .fold(S::ZERO, |acc, (k, &f)| acc * tau + f * action.get(k * L + i).copied().unwrap_or(S::ZERO));
    }
    u
}

/// Projects the generalised action `action` (`inputs` inputs, derivative-major)
/// onto the input limits after an action update, and tells whether any input
/// was clamped. An input whose ũ⁽⁰⁾ left `[min, max]` is put back on the
/// limit it crossed, and its higher orders ũ⁽ᵏ⁾, k ≥ 1, are zeroed: the
/// input the plant receives is then constant, so its derivatives are zero,
/// and zeroing them stops their integration of an error the saturated input
/// cannot remove (wind-up), so that `action_at` stays on the limit too. An
/// input the gradient pushes back inside leaves the limit at the next update
/// with nothing stored up. A NaN ũ⁽⁰⁾ is left alone.
#[inline]
pub fn clamp_action<S: Scalar>(action: &mut [S], inputs: usize, min: &[S], max: &[S]) -> bool {
    let mut clamped = false;
    for i in 0..inputs {
        let limit = if action[i] < min[i] {
            min[i]
        } else if action[i] > max[i] {
            max[i]
        } else {
            continue;
        };
        action[i] = limit;
        for higher in action.iter_mut().skip(i + inputs).step_by(inputs) {
            *higher = S::ZERO;
        }
        clamped = true;
    }
    clamped
}

/// The transition matrix `T = I + hD̃ − hα_μ K` of the perception update for
/// `states` states, sample time `dt` and perception rate `perception`,
/// formed in the agent's scalar from the Hessian `K` (entries that are zero
/// for every rate stay zero).
pub fn transition_matrix<S: Scalar, const NP: usize>(
    hessian: &[[S; NP]; NP],
    states: usize,
    dt: S,
    perception: S,
) -> [[S; NP]; NP] {
    let dt_alpha_mu = dt * perception;
    let mut t = [[S::ZERO; NP]; NP];
    for (r, row) in t.iter_mut().enumerate() {
        for (c, entry) in row.iter_mut().enumerate() {
            let identity = if r == c { S::ONE } else { S::ZERO };
            let shift = if c == r + states { dt } else { S::ZERO };
            *entry = identity + shift - dt_alpha_mu * hessian[r][c];
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sparse::SparseMatrix;

    const NONE: SparseMatrix<'static> = SparseMatrix { rows: 0, cols: 0, row_starts: &[0], columns: &[], values: &[] };

    /// One output, orders 0 and 1 by backward differences at h = 1/2.
    fn tables() -> [OrderTables<'static>; 2] {
        let order = |order, window_len, difference| OrderTables {
            order,
            window_len,
            difference,
            state_error_operator: NONE,
            output: NONE,
            process_precision: NONE,
            observation_precision: NONE,
            forward_model: NONE,
        };
        [
            order(0, 1, SparseMatrix { rows: 1, cols: 1, row_starts: &[0, 1], columns: &[0], values: &[1.0] }),
            order(
                1,
                2,
                SparseMatrix {
                    rows: 2,
                    cols: 2,
                    row_starts: &[0, 1, 3],
                    columns: &[1, 0, 1],
                    values: &[1.0, -2.0, 2.0],
                },
            ),
        ]
    }

    #[test]
    fn the_window_raises_the_order_as_it_fills() {
        let tables = tables();
        let mut window = SampleWindow::<2>::EMPTY;
        let mut output = [0.0; 2];
        assert!(!window.warm_up(&[3.0], &tables, &mut output), "one sample supports order 0 only");
        assert_eq!((window.order(), output, window.samples()), (0, [3.0, 0.0], &[0.0, 3.0]));
        assert!(window.warm_up(&[4.0], &tables, &mut output), "two samples support the full order");
        assert_eq!((window.order(), window.samples()), (1, &[0.0, 3.0]), "the caller pushes the sample");
        window.push(&[4.0]);
        window.push(&[5.0]);
        assert_eq!(window.samples(), &[4.0, 5.0]);
        window.set_order(7, &tables);
        assert_eq!(window.order(), 1, "clamped to the full order");
        window.set_order(0, &tables);
        assert_eq!(window.order(), 0);
    }

    #[test]
    fn a_window_with_tables_of_orders_0_and_2_only_jumps_from_0_to_2() {
        // A least-squares agent's tables: order 0 (the sample) and the full order 2 over 3 samples.
        let [zeroth, first] = tables();
        let full = OrderTables { order: 2, window_len: 3, ..first };
        let tables = [zeroth, full];
        let mut window = SampleWindow::<3>::EMPTY;
        let mut output = [0.0; 3];
        for (sample, expected_order) in [(1.0, 0), (2.0, 0)] {
            assert!(!window.warm_up(&[sample], &tables, &mut output));
            assert_eq!((window.order(), window.table_index(&tables), output[0]), (expected_order, 0, sample));
        }
        assert!(window.warm_up(&[3.0], &tables, &mut output), "three samples support the full order");
        assert_eq!((window.order(), window.table_index(&tables)), (2, 1));
        window.set_order(1, &tables);
        assert_eq!((window.order(), window.table_index(&tables)), (0, 0), "order 1 has no table: order 0 runs");
        window.set_order(5, &tables);
        assert_eq!((window.order(), window.table_index(&tables)), (2, 1), "clamped to the full order");
    }

    #[test]
    fn the_dense_difference_reads_each_channel_of_e_kron_i() {
        // E = [[1, 2, 3], [4, 5, 6]] for q = 2: E ⊗ I_2 is 4 × 6.
        let e = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]];
        let mut difference = [[0.0; 6]; 4];
        for (d, row) in e.iter().enumerate() {
            for (j, &w) in row.iter().enumerate() {
                for i in 0..2 {
                    difference[d * 2 + i][j * 2 + i] = w;
                }
            }
        }
        let window = [1.0, -1.0, 0.5, 2.0, -3.0, 0.25];
        let expected: [f64; 4] = core::array::from_fn(|r| difference[r].iter().zip(&window).map(|(a, b)| a * b).sum());
        // The window before the newest sample [−3, 0.25] was pushed.
        let before = [7.0, 8.0, 1.0, -1.0, 0.5, 2.0];
        assert_eq!(differentiate_dense(&difference, &before, &[-3.0, 0.25]), expected);
        assert_eq!(expected, [1.0 + 1.0 - 9.0, -1.0 + 4.0 + 0.75, 4.0 + 2.5 - 18.0, -4.0 + 10.0 + 1.5]);
    }

    #[test]
    fn the_action_is_the_taylor_expansion_of_the_generalised_action() {
        // Two inputs, orders 0..=2, derivative-major.
        let action = [1.0, -1.0, 2.0, 0.5, 3.0, 4.0];
        let inverse_factorials = [1.0, 1.0, 0.5];
        assert_eq!(action_at::<f64, 2>(&action, &inverse_factorials, 0.0), [1.0, -1.0]);
        assert_eq!(action_at::<f64, 2>(&action, &inverse_factorials, 2.0), [1.0 + 4.0 + 6.0, -1.0 + 1.0 + 8.0]);
    }

    #[test]
    fn the_transition_matrix_adds_the_shift_and_subtracts_the_scaled_hessian() {
        let hessian = [[2.0, 0.0], [0.0, 4.0]];
        let t = transition_matrix(&hessian, 1, 0.5, 0.25);
        assert_eq!(t, [[1.0 - 0.125 * 2.0, 0.5], [0.0, 1.0 - 0.125 * 4.0]]);
    }

    #[test]
    fn clamping_puts_u_on_its_limit_and_zeroes_its_higher_orders_only() {
        // Two inputs, orders 0..=2: input 0 above its max, input 1 inside.
        let mut action = [3.0, 0.5, 1.0, -1.0, 2.0, 4.0];
        assert!(clamp_action(&mut action, 2, &[-1.0, -1.0], &[2.0, 1.0]));
        assert_eq!(action, [2.0, 0.5, 0.0, -1.0, 0.0, 4.0]);
        let mut below = [-5.0, 0.5, 1.0, -1.0];
        assert!(clamp_action(&mut below, 2, &[-1.0, -1.0], &[2.0, 1.0]));
        assert_eq!(below, [-1.0, 0.5, 0.0, -1.0]);
        // On the limit exactly is inside: nothing changes.
        let mut on = [2.0, -1.0, 7.0, 7.0];
        assert!(!clamp_action(&mut on, 2, &[-1.0, -1.0], &[2.0, 1.0]));
        assert_eq!(on, [2.0, -1.0, 7.0, 7.0]);
    }

    #[test]
    fn extrapolation_is_exact_for_polynomials_of_its_degree() {
        // Two channels, oldest first: channel 0 samples k², channel 1 samples k³, k = 0..5.
        let window: [f64; 10] = core::array::from_fn(|i| {
            let k = (i / 2) as f64;
            if i % 2 == 0 {
                k * k
            } else {
                k * k * k
            }
        });
        let mut next = [0.0; 2];
        extrapolate(&window, 3, &mut next);
        assert_eq!(next, [25.0, 125.0], "a cubic through the last four samples continues both");
        extrapolate(&window, 2, &mut next);
        assert_eq!(next[0], 25.0, "a parabola continues k²");
        extrapolate(&window, 1, &mut next);
        assert_eq!(next, [2.0 * 16.0 - 9.0, 2.0 * 64.0 - 27.0], "the line through the last two");
        extrapolate(&window, 0, &mut next);
        assert_eq!(next, [16.0, 64.0], "order 0 holds the last sample");
        extrapolate(&window, 9, &mut next);
        assert_eq!(next[0], 25.0, "the degree is capped by the samples the window holds (degree 4 here)");
    }

    #[test]
    fn a_bad_component_is_replaced_and_found() {
        use crate::agent::{all_within, first_outside, Component};
        let sample = [1.0, f64::NAN, -3e12, f64::NEG_INFINITY, 5e-324];
        assert_eq!(substitute(sample, [9.0; 5], 1e12), [1.0, 9.0, 9.0, 9.0, 5e-324]);
        assert!(!all_within(&sample, 1e12) && all_within(&[1.0, -1e12, 5e-324], 1e12));
        let first = first_outside(&sample, 1e12).unwrap();
        assert_eq!((first.component, first.output()), (Component::Output(1), Some(1)));
        assert!(first.value.is_nan());
        assert_eq!(first_outside(&sample[2..], 1e12).unwrap().component, Component::Output(0));
        let input = first.in_input();
        assert_eq!((input.component, input.output()), (Component::Input(1), None));
        assert_eq!(self::sample::<f64, 3>(&[1.0])[0], 1.0);
        assert!(self::sample::<f64, 3>(&[1.0])[1..].iter().all(|v| v.is_nan()), "absent components are missing");
    }

    #[test]
    fn a_pushed_sample_shifts_the_window_by_its_channels() {
        use crate::sparse::push_sample;
        let mut window = [1, 2, 3, 4, 5, 6];
        push_sample(&mut window, &[7, 8]);
        assert_eq!(window, [3, 4, 5, 6, 7, 8]);
        push_sample(&mut window, &[9]);
        assert_eq!(window, [4, 5, 6, 7, 8, 9]);
        push_sample(&mut window, &[]);
        assert_eq!(window, [4, 5, 6, 7, 8, 9], "no channels, no shift");
        push_sample(&mut window, &[0; 7]);
        assert_eq!(window, [4, 5, 6, 7, 8, 9], "a sample longer than the window is not taken");
        push_sample(&mut window, &[10, 11, 12, 13, 14, 15]);
        assert_eq!(window, [10, 11, 12, 13, 14, 15]);
    }

    #[test]
    fn a_set_point_is_the_zeroth_order_of_its_reference() {
        assert_eq!(set_point_reference::<f64, 2, 6>([1.0, 2.0]), [1.0, 2.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(leading::<f64, 2>(&[1.0, 2.0, 3.0]), [1.0, 2.0]);
    }
}
