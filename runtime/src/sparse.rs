//! Constant sparse matrices and the table-driven update that generated
//! agents use while their window fills (the embedding order grows from 0 to
//! p one sample at a time, and each order has its own precision matrices).
//! At the full order generated code runs unrolled straight-line updates
//! instead; this path keeps the warm-up small in code size.
//!
//! Nothing here can panic: every index is read with `get` or through
//! iterators, so the optimiser sees no bounds check on the path of a
//! generated agent's step. The tables are well formed by construction (the
//! generator and the run-time agent write them); an entry out of range would
//! read as zero and a scratch too short would leave the update undone.

use crate::scalar::Scalar;

/// A constant matrix in compressed-row form holding only the entries that
/// are not exactly zero.
#[derive(Debug, Clone, Copy)]
pub struct SparseMatrix<'a, S = f64> {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// `row_starts[r]..row_starts[r + 1]` indexes row `r`'s entries.
    pub row_starts: &'a [u32],
    /// Column of each entry.
    pub columns: &'a [u32],
    /// Value of each entry.
    pub values: &'a [S],
}

impl<S: Scalar> SparseMatrix<'_, S> {
    /// `out[r] = Σ_c M[r][c] x[c]` for `r < rows`.
    pub fn mul_into(&self, x: &[S], out: &mut [S]) {
        for (r, slot) in out.iter_mut().enumerate().take(self.rows) {
            *slot = self.row_dot(r, x);
        }
    }

    /// The columns and values of row `r` (empty for a row out of range).
    #[inline]
    fn row(&self, r: usize) -> impl Iterator<Item = (usize, S)> + '_ {
        let start = self.row_starts.get(r).map_or(0, |&s| s as usize);
        let end = self.row_starts.get(r + 1).map_or(start, |&e| e as usize);
        let columns = self.columns.get(start..end).unwrap_or(&[]);
        let values = self.values.get(start..end).unwrap_or(&[]);
        columns.iter().zip(values).map(|(&c, &v)| (c as usize, v))
    }

    /// `Σ_c M[r][c] x[c]`, in column order from −0 (as `Iterator::sum` of
    /// floats starts since Rust 1.82; written out so that older compilers
    /// give the same bits, and an empty or all −0 sum stays −0).
    pub fn row_dot(&self, r: usize, x: &[S]) -> S {
        self.row(r).map(|(c, v)| v * x.get(c).copied().unwrap_or(S::ZERO)).fold(-S::ZERO, |sum, term| sum + term)
    }

    /// `out[c] += Σ_r M[r][c] x[r]` for `c < cols`: the product with `Mᵀ`,
    /// added to `out`.
    pub fn transpose_mul_add(&self, x: &[S], out: &mut [S]) {
        for (r, &xr) in x.iter().enumerate().take(self.rows) {
            for (c, v) in self.row(r) {
                if let Some(slot) = out.get_mut(c) {
                    *slot += v * xr;
                }
            }
        }
    }

    /// `xᵀ M x`.
    pub fn quadratic_form(&self, x: &[S]) -> S {
        x.iter().take(self.rows).enumerate().map(|(r, &xr)| xr * self.row_dot(r, x)).sum()
    }

    /// Number of stored (non-zero) entries: the multiply-adds of one product.
    pub fn nonzeros(&self) -> usize {
        self.values.len()
    }
}

/// The constant matrices of one embedding order `k` (see
/// `activeinf_exact::agent_model` for their definitions).
#[derive(Debug, Clone, Copy)]
pub struct OrderTables<'a, S = f64> {
    /// The embedding order k.
    pub order: usize,
    /// Samples the difference matrix reads (the newest `window_len`).
    pub window_len: usize,
    /// `E_k ⊗ I_q` with rows divided by `h^d`.
    pub difference: SparseMatrix<'a, S>,
    /// `D̃ − Ã`.
    pub state_error_operator: SparseMatrix<'a, S>,
    /// `C̃`.
    pub output: SparseMatrix<'a, S>,
    /// `Π_w`.
    pub process_precision: SparseMatrix<'a, S>,
    /// `Π_z`.
    pub observation_precision: SparseMatrix<'a, S>,
    /// The generalised forward model G̃.
    pub forward_model: SparseMatrix<'a, S>,
}

/// Mutable agent state the table-driven routines work on.
#[derive(Debug)]
pub struct AgentState<'s, S = f64> {
    /// Number of states n.
    pub states: usize,
    /// Number of inputs l.
    pub inputs: usize,
    /// Belief μ̃ (full length `n(p+1)`).
    pub belief: &'s mut [S],
    /// Generalised action ũ (full length `l(p+1)`).
    pub action: &'s mut [S],
    /// ỹ (full length `q(p+1)`).
    pub output: &'s [S],
    /// The generalised reference μ̃_ref (full length `n(p+1)`).
    pub reference: &'s [S],
    /// Scratch of length at least [`OrderTables::scratch_len`] for the full order.
    pub scratch: &'s mut [S],
}

/// The scratch sizes, the same for either scalar (written once, on the
/// f64 tables, so that a call needs no type annotation).
impl OrderTables<'_> {
    /// Scratch [`OrderTables::update`] needs for `n` states, `q` outputs and
    /// `l` inputs at embedding order `k`: `(3n + 2q + l)(k + 1)`.
    pub const fn scratch_len(n: usize, q: usize, l: usize, k: usize) -> usize {
        (3 * n + 2 * q + l) * (k + 1)
    }

    /// Scratch [`OrderTables::update_exponential`] needs: that of
    /// [`OrderTables::update`] and one rate of change per entry of μ̃ and ũ.
    pub const fn exponential_scratch_len(n: usize, q: usize, l: usize, k: usize) -> usize {
        Self::scratch_len(n, q, l, k) + (n + l) * (k + 1)
    }
}

impl<S: Scalar> OrderTables<'_, S> {
    /// ỹ of this order from the newest `window_len` samples of a window of
    /// `q`-channel samples stored oldest first.
    pub fn differentiate(&self, window: &[S], q: usize, out: &mut [S]) {
        let start = window.len().saturating_sub(self.window_len * q);
        self.difference.mul_into(window.get(start..).unwrap_or(&[]), out);
    }

    /// One forward-Euler step of eq. 5.4–5.5 at this order with time step
    /// `dt`, in the factored form of `activeinf_exact::agent_model`; entries of μ̃ and ũ
    /// above this order are left as they are.
    pub fn update(&self, state: AgentState<'_, S>, rates: crate::agent::LearningRates<S>, dt: S) {
        let n = state.states;
        let n_k = n * (self.order + 1);
        let l_k = state.inputs * (self.order + 1);
        let Some((belief_gradient, action_gradient)) =
            self.gradients(state.belief, state.output, state.reference, n, state.inputs, state.scratch)
        else {
            return;
        };
        // In place from the lowest order up: μ̃[r] reads μ̃[r + n] before it changes.
        for (r, &gradient) in belief_gradient.iter().enumerate() {
            let drift = if r + n < n_k { state.belief.get(r + n).copied().unwrap_or(S::ZERO) } else { S::ZERO };
            if let Some(mu) = state.belief.get_mut(r) {
                *mu += dt * (drift - rates.perception * gradient);
            }
        }
        for (u, &g) in state.action.iter_mut().take(l_k).zip(action_gradient.iter()) {
            *u += dt * rates.action * g;
        }
    }

    /// One sample of eq. 5.4–5.5 at this order as the exact flow of their
    /// linear dynamics with ỹ held (`integrator: exponential`): with
    /// `z = [μ̃; ũ]` and `z' = J z + c` the rates of change the Euler step
    /// multiplies by `dt`, `z ← z + Ψ (J z + c)`, where `flow` is
    /// `Ψ = ∫₀ʰ e^{Jτ} dτ` for this order's J, row-major over the full-order
    /// `[μ̃; ũ]` (`n(p+1) + l(p+1)` square; rows and columns of the orders
    /// above this one are not read). Entries of μ̃ and ũ above this order
    /// are left as they are.
    pub fn update_exponential(&self, state: AgentState<'_, S>, rates: crate::agent::LearningRates<S>, flow: &[S]) {
        let n = state.states;
        let n_k = n * (self.order + 1);
        let l_k = state.inputs * (self.order + 1);
        let (np, size) = (state.belief.len(), state.belief.len() + state.action.len());
        let Some((rate, scratch)) = state.scratch.split_at_mut_checked(n_k + l_k) else { return };
        let Some((belief_gradient, action_gradient)) =
            self.gradients(state.belief, state.output, state.reference, n, state.inputs, scratch)
        else {
            return;
        };
        let (belief_rate, action_rate) = rate.split_at_mut(n_k.min(rate.len()));
        for ((r, slot), &gradient) in belief_rate.iter_mut().enumerate().zip(belief_gradient) {
            let drift = if r + n < n_k { state.belief.get(r + n).copied().unwrap_or(S::ZERO) } else { S::ZERO };
            *slot = drift - rates.perception * gradient;
        }
        for (slot, &g) in action_rate.iter_mut().zip(action_gradient.iter()) {
            *slot = rates.action * g;
        }
        // The active entries of [μ̃; ũ]: μ̃'s first n_k and ũ's first l_k.
        let column = |i: usize| if i < n_k { i } else { np + i - n_k };
        let rate = &*rate;
        let step = |r: usize| {
            rate.iter()
                .enumerate()
                .map(|(i, &x)| flow.get(r * size + column(i)).copied().unwrap_or(S::ZERO) * x)
                .sum::<S>()
        };
        for r in 0..n_k {
            let change = step(r);
            if let Some(mu) = state.belief.get_mut(r) {
                *mu += change;
            }
        }
        for i in 0..l_k {
            let change = step(np + i);
            if let Some(u) = state.action.get_mut(i) {
                *u += change;
            }
        }
    }

    /// `∂F/∂μ̃` and `−∂F/∂ũ` at this order, in `scratch` (at least
    /// [`OrderTables::scratch_len`] for this order).
    fn gradients<'s>(
        &self,
        belief: &[S],
        output: &[S],
        reference: &[S],
        n: usize,
        inputs: usize,
        scratch: &'s mut [S],
    ) -> Option<(&'s [S], &'s [S])> {
        let n_k = n * (self.order + 1);
        let q_k = self.output.rows;
        let l_k = inputs * (self.order + 1);
        let (deviation, rest) = scratch.split_at_mut_checked(n_k)?;
        let (weighted_state_error, rest) = rest.split_at_mut_checked(n_k)?;
        let (output_error, rest) = rest.split_at_mut_checked(q_k)?;
        let (weighted_output_error, rest) = rest.split_at_mut_checked(q_k)?;
        let (belief_gradient, rest) = rest.split_at_mut_checked(n_k)?;
        let action_gradient = rest.get_mut(..l_k)?;
        let belief = belief.get(..n_k)?;
        // ε_μ = (D̃−Ã)_k (μ̃ − μ̃_ref): the order-k prior ξ̃_k = (D̃−Ã)_k μ̃_ref
        // is not a truncation of the full-order one, so it is not stored.
        // ε_μ lives in the gradient's storage until Π_w ε_μ is formed.
        for ((d, &mu), &r) in deviation.iter_mut().zip(belief).zip(reference) {
            *d = mu - r;
        }
        self.state_error_operator.mul_into(deviation, belief_gradient);
        self.process_precision.mul_into(belief_gradient, weighted_state_error);
        for ((r, e), y) in output_error.iter_mut().enumerate().zip(output) {
            *e = *y - self.output.row_dot(r, belief);
        }
        // −Π_z ε_y, so that both gradients below are sums.
        self.observation_precision.mul_into(output_error, weighted_output_error);
        for e in weighted_output_error.iter_mut() {
            *e = -*e;
        }
        // ∂F/∂μ̃ = (D̃−Ã)ᵀ Π_w ε_μ − C̃ᵀ Π_z ε_y and −∂F/∂ũ = −G̃ᵀ Π_z ε_y.
        belief_gradient.fill(S::ZERO);
        self.state_error_operator.transpose_mul_add(weighted_state_error, belief_gradient);
        self.output.transpose_mul_add(weighted_output_error, belief_gradient);
        action_gradient.fill(S::ZERO);
        self.forward_model.transpose_mul_add(weighted_output_error, action_gradient);
        Some((belief_gradient, action_gradient))
    }

    /// Free energy of eq. 5.3 at this order; `scratch` needs `n(k+1) + q(k+1)`.
    pub fn free_energy(
        &self,
        belief: &[S],
        output: &[S],
        reference: &[S],
        states: usize,
        outputs: usize,
        scratch: &mut [S],
    ) -> S {
        let n_k = states * (self.order + 1);
        let q_k = outputs * (self.order + 1);
        let (eps_mu, rest) = scratch.split_at_mut(n_k.min(scratch.len()));
        let rest_len = rest.len();
        let eps_y = &mut rest[..q_k.min(rest_len)];
        let (belief_k, reference_k) = (&belief[..n_k.min(belief.len())], &reference[..n_k.min(reference.len())]);
        for (r, e) in eps_mu.iter_mut().enumerate() {
            *e = self.state_error_operator.row_dot(r, belief_k) - self.state_error_operator.row_dot(r, reference_k);
        }
        for ((r, e), y) in eps_y.iter_mut().enumerate().zip(output) {
            *e = *y - self.output.row_dot(r, belief);
        }
        S::HALF * (self.process_precision.quadratic_form(eps_mu) + self.observation_precision.quadratic_form(eps_y))
    }
}

/// The embedding order an on-line agent runs at after `filled` samples: the
/// highest order `k` whose window (`window_lens[k]` samples) is full.
#[inline]
pub fn active_order(window_lens: &[usize], filled: usize) -> usize {
    window_lens.iter().rposition(|&len| len <= filled).unwrap_or(0)
}

/// Index, among an agent's tables of ascending embedding `orders`, of the
/// table it runs from at embedding order `order`: the highest order not
/// above it (0 if none is). An agent keeps tables only for the orders it
/// can run at (`activeinf_exact::stencil::Embedding::live_orders`), e.g. 0
/// and p for a least-squares fit, so an order without a table (handed in by
/// `Agent::observe_generalised`) runs at the next lower one, whose ỹ entries
/// are all given.
#[inline]
pub fn table_index<I>(mut orders: I, order: usize) -> usize
where
    I: DoubleEndedIterator<Item = usize> + ExactSizeIterator,
{
    orders.rposition(|k| k <= order).unwrap_or(0)
}

/// Shifts a window of `q`-channel samples (oldest first) by one sample and
/// writes `sample` as the newest; a window shorter than `sample` is left as
/// it is.
///
/// Element by element rather than with `copy_within` and
/// `copy_from_slice`, whose length checks stay in the code (as calls to
/// `slice_index_fail` and `panic_fmt`) in a release build without LTO:
/// here every index is one the optimiser proves in bounds, and the loop is
/// as fast as `copy_within` (benches/step.rs, within noise).
#[inline(always)]
pub fn push_sample<S: Copy>(window: &mut [S], sample: &[S]) {
    let q = sample.len();
    let Some(kept) = window.len().checked_sub(q) else { return };
    // i < len and i − q < i: the optimiser proves both indices in bounds.
    for i in q..window.len() {
        window[i - q] = window[i];
    }
    for (slot, &value) in window.iter_mut().skip(kept).zip(sample) {
        *slot = value;
    }
}
