//! The parts of every `activeinf!` agent that do not depend on its model:
//! the sample window and the embedding order it supports, the Taylor
//! expansion of the action, and the run-time forming of the transition
//! matrix. The generated type keeps its belief, output and action in plain
//! fields, which its unrolled full-order update reads directly, and calls
//! these for the rest.

use crate::sparse::{push_sample, OrderTables};

/// The last output samples of an on-line agent (`LEN = q · WINDOW_LEN`
/// values, oldest sample first) and the embedding order they support.
#[derive(Debug, Clone)]
pub struct SampleWindow<const LEN: usize> {
    samples: [f64; LEN],
    filled: usize,
    order: usize,
}

impl<const LEN: usize> SampleWindow<LEN> {
    /// A window that has seen no sample: embedding order 0.
    pub const EMPTY: Self = SampleWindow { samples: [0.0; LEN], filled: 0, order: 0 };

    /// The samples, oldest first.
    #[inline]
    pub fn samples(&self) -> &[f64; LEN] {
        &self.samples
    }

    /// The embedding order the samples so far support.
    #[inline]
    pub fn order(&self) -> usize {
        self.order
    }

    /// Pushes the output sample `y` (oldest sample out).
    #[inline(always)]
    pub fn push(&mut self, y: &[f64]) {
        push_sample(&mut self.samples, y);
    }

    /// After a [`push`](Self::push) below the full order (the last of
    /// `tables`): counts the sample, raises the order, and tells whether
    /// the full order is now active. If it is, the caller forms ỹ with its
    /// unrolled difference; otherwise ỹ at the active order is written to
    /// `output` from that order's sparse table. Out of line and cold: it
    /// runs for the first few samples only, and keeping its code and stack
    /// frame out of the caller's full-order path keeps that path lean.
    #[cold]
    #[inline(never)]
    pub fn warm_up(&mut self, q: usize, tables: &[OrderTables<'_>], output: &mut [f64]) -> bool {
        let full = tables.len() - 1;
        if self.filled < tables[full].window_len {
            self.filled += 1;
            self.order = tables.iter().rposition(|t| t.window_len <= self.filled).unwrap_or(0);
        }
        if self.order == full {
            return true;
        }
        tables[self.order].differentiate(&self.samples, q, output);
        false
    }

    /// Runs at embedding order `order` (clamped to the full order) as if
    /// its window were just full: for an agent handed ỹ directly.
    pub fn set_order(&mut self, order: usize, tables: &[OrderTables<'_>]) {
        self.order = order.min(tables.len() - 1);
        self.filled = tables[self.order].window_len;
    }
}

/// `[set_point, 0, …]`: a generalised reference whose higher derivatives are
/// zero.
#[inline]
pub fn set_point_reference<const N: usize, const NP: usize>(set_point: [f64; N]) -> [f64; NP] {
    let mut reference = [0.0; NP];
    reference[..N].copy_from_slice(&set_point);
    reference
}

/// The first `L` entries of `values` as an array: a sample from a slice,
/// or the zeroth order of a generalised vector.
#[inline]
pub fn leading<const L: usize>(values: &[f64]) -> [f64; L] {
    let mut first = [0.0; L];
    first.copy_from_slice(&values[..L]);
    first
}

/// The action `τ` seconds after the last update as the Taylor expansion of
/// the generalised action `ũ` (`L` inputs, orders `0..inverse_factorials.len()`),
/// `u(t+τ) = Σ_k ũ⁽ᵏ⁾ τ^k/k!`, by Horner's rule from the highest order down.
#[inline]
pub fn action_at<const L: usize>(action: &[f64], inverse_factorials: &[f64], tau: f64) -> [f64; L] {
    let mut u = [0.0; L];
    for (i, slot) in u.iter_mut().enumerate() {
        *slot = (0..inverse_factorials.len())
            .rev()
            .fold(0.0, |acc, k| acc * tau + inverse_factorials[k] * action[k * L + i]);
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
pub fn clamp_action(action: &mut [f64], inputs: usize, min: &[f64], max: &[f64]) -> bool {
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
            *higher = 0.0;
        }
        clamped = true;
    }
    clamped
}

/// The transition matrix `T = I + hD̃ − hα_μ K` of the perception update for
/// `states` states, sample time `dt` and perception rate `perception`,
/// formed in f64 from the Hessian `K` (entries that are zero for every rate
/// stay zero).
pub fn transition_matrix<const NP: usize>(
    hessian: &[[f64; NP]; NP],
    states: usize,
    dt: f64,
    perception: f64,
) -> [[f64; NP]; NP] {
    let dt_alpha_mu = dt * perception;
    let mut t = [[0.0; NP]; NP];
    for (r, row) in t.iter_mut().enumerate() {
        for (c, entry) in row.iter_mut().enumerate() {
            let identity = if r == c { 1.0 } else { 0.0 };
            let shift = if c == r + states { dt } else { 0.0 };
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
        window.push(&[3.0]);
        assert!(!window.warm_up(1, &tables, &mut output), "one sample supports order 0 only");
        assert_eq!((window.order(), output), (0, [3.0, 0.0]));
        window.push(&[4.0]);
        assert!(window.warm_up(1, &tables, &mut output), "two samples support the full order");
        assert_eq!((window.order(), window.samples()), (1, &[3.0, 4.0]));
        window.push(&[5.0]);
        assert_eq!(window.samples(), &[4.0, 5.0]);
        window.set_order(7, &tables);
        assert_eq!(window.order(), 1, "clamped to the full order");
        window.set_order(0, &tables);
        assert_eq!(window.order(), 0);
    }

    #[test]
    fn the_action_is_the_taylor_expansion_of_the_generalised_action() {
        // Two inputs, orders 0..=2, derivative-major.
        let action = [1.0, -1.0, 2.0, 0.5, 3.0, 4.0];
        let inverse_factorials = [1.0, 1.0, 0.5];
        assert_eq!(action_at::<2>(&action, &inverse_factorials, 0.0), [1.0, -1.0]);
        assert_eq!(action_at::<2>(&action, &inverse_factorials, 2.0), [1.0 + 4.0 + 6.0, -1.0 + 1.0 + 8.0]);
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
    fn a_set_point_is_the_zeroth_order_of_its_reference() {
        assert_eq!(set_point_reference::<2, 6>([1.0, 2.0]), [1.0, 2.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(leading::<2>(&[1.0, 2.0, 3.0]), [1.0, 2.0]);
    }
}
