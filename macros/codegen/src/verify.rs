//! Exact proof obligations checked before anything is emitted. A failure is
//! a compile error that names the obligation; nothing is generated.

use activeinf_exact::agent_model::ObservationPrecision;
use activeinf_exact::covariance::temporal_covariance;
use activeinf_exact::spec::ForwardModelKind;
use activeinf_exact::stencil::DifferenceMatrix;
use activeinf_exact::{format_rational, to_f64, Matrix, Rational};
use num_bigint::BigInt;
use num_traits::{One, Zero};

use activeinf_exact::orders::{ExactOrder, TABLE_NAMES};

use crate::derive::Derived;

/// A failed obligation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Violation(pub String);

/// Checks every order of `derived`.
pub fn verify(derived: &Derived) -> syn::Result<()> {
    let model = &derived.model.agent;
    for order in &derived.orders {
        let result = verify_order(order, model, &derived.model.sample_time);
        if let Err(Violation(what)) = result {
            return Err(syn::Error::new(
                derived.model.span,
                format!("verification failed at embedding order {}: {what}; no code was emitted", order.order),
            ));
        }
    }
    if !derived.flow_generators.is_empty() {
        let agent = &derived.model.agent;
        crate::flow_check::check(
            &derived.flow_generators,
            (agent.states(), agent.inputs(), agent.order),
            &derived.model.sample_time,
            (&derived.model.perception_rate, &derived.model.action_rate),
        )
        .map_err(|what| syn::Error::new(derived.model.span, format!("{what}; no code was emitted")))?;
    }
    Ok(())
}

fn verify_order(
    order: &ExactOrder,
    model: &activeinf_exact::agent_model::AgentModel,
    h: &Rational,
) -> Result<(), Violation> {
    moment_conditions(&order.stencil)?;
    let expected_difference = order.stencil.for_channels(h, model.outputs());
    if expected_difference != order.difference {
        return Err(Violation("the emitted difference matrix is not E ⊗ I_q of the verified stencil".into()));
    }
    let k = order.order;
    inverse_identity(
        "process",
        &temporal_covariance(k, &model.process.smoothness),
        &order.factors.process_temporal_precision,
    )?;
    // The estimator covariance is the one derive formed (forming it again would
    // double the cost of a long least-squares window); exact's tests check it
    // against a second implementation, the direct convolution.
    let ideal;
    let observation_covariance = match (model.observation_precision, &order.estimator_covariance) {
        (ObservationPrecision::Ideal, _) => {
            ideal = temporal_covariance(k, &model.observation.smoothness);
            &ideal
        }
        (ObservationPrecision::Estimator, Some(covariance)) => covariance,
        (ObservationPrecision::Estimator, None) => {
            return Err(Violation("the estimator precision was derived without its covariance".into()))
        }
    };
    inverse_identity("observation", observation_covariance, &order.factors.observation_temporal_precision)?;
    forward_model_relations(order, model)?;
    representable(order)
}

/// Every constant that will be emitted is a finite f64 once rounded.
pub fn representable(order: &ExactOrder) -> Result<(), Violation> {
    for (name, m) in TABLE_NAMES.iter().zip(order.tables()) {
        for (r, row) in m.row_iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                if !to_f64(v).is_finite() {
                    return Err(Violation(format!(
                        "{name}[{r}][{c}] = {} is beyond the range of f64: rescale the model (sample time, smoothness, \
                         σ or plant entries) or lower the embedding order",
                        abbreviated(v)
                    )));
                }
            }
        }
    }
    Ok(())
}

fn abbreviated(v: &Rational) -> String {
    let text = format_rational(v);
    if text.len() > 40 {
        format!("{}… ({} characters)", &text[..30], text.len())
    } else {
        text
    }
}

/// `Σ_j j^i w_j = d! δ_{id}` for every row `d` and every `i` below the row's
/// sample count.
pub fn moment_conditions(e: &DifferenceMatrix) -> Result<(), Violation> {
    for d in 0..=e.order {
        let count = e.moments[d];
        let mut factorial = BigInt::one();
        for m in 2..=d {
            factorial *= m;
        }
        for (i, moment) in e.row_moments(d, count).into_iter().enumerate() {
            let expected = if i == d { Rational::from_integer(factorial.clone()) } else { Rational::zero() };
            if moment != expected {
                return Err(Violation(format!(
                    "{} row {d} (accuracy {}) violates its moment condition i = {i}: Σ j^{i} w_j = {}, expected {}",
                    e.least_squares_degree
                        .map_or_else(|| format!("{} stencil", e.stencil), |m| format!("least-squares degree-{m}")),
                    e.accuracy,
                    format_rational(&moment),
                    format_rational(&expected)
                )));
            }
        }
    }
    Ok(())
}

/// `S · S⁻¹ = I`.
pub fn inverse_identity(which: &str, covariance: &Matrix, precision: &Matrix) -> Result<(), Violation> {
    if covariance.mul(precision) == Matrix::identity(covariance.rows()) {
        Ok(())
    } else {
        Err(Violation(format!("S·S⁻¹ ≠ I for the {which} noise temporal precision")))
    }
}

/// The relations that define the Markov G̃, checked column by column: the
/// generalised motion from rest, `x^(0) = 0`, `x^(k+1) = A x^(k) + B u^(k)`,
/// `y^(k) = C x^(k) + D u^(k)`, driven by each unit generalised input
/// `ũ = e_(j, i)`, gives column `j·l + i` of G̃.
pub fn markov_relations(order: &ExactOrder, model: &activeinf_exact::agent_model::AgentModel) -> Result<(), Violation> {
    let g = &order.factors.forward.matrix;
    let (n, q, l, p) = (model.states(), model.outputs(), model.inputs(), order.order);
    for column in 0..l * (p + 1) {
        let (input_order, input) = (column / l, column % l);
        let mut state = vec![Rational::zero(); n];
        for k in 0..=p {
            let unit = |j: usize| if k == input_order && j == input { Rational::one() } else { Rational::zero() };
            let u: Vec<Rational> = (0..l).map(unit).collect();
            let mut y = model.c.mul_vec(&state);
            if let Some(d) = &model.d {
                y.iter_mut().zip(d.mul_vec(&u)).for_each(|(y, du)| *y += du);
            }
            for (i, y) in y.iter().enumerate() {
                if g[(k * q + i, column)] != *y {
                    return Err(Violation(format!(
                        "G̃[{}][{column}] is not the response of y^({k}) to u^({input_order}) in the generalised \
                         motion from rest (the Markov forward model)",
                        k * q + i
                    )));
                }
            }
            let bu = model.b.mul_vec(&u);
            state = model.a.mul_vec(&state).into_iter().zip(bu).map(|(ax, bu)| ax + bu).collect();
        }
    }
    Ok(())
}

/// The relations that define G̃, of the kind the input names.
pub fn forward_model_relations(
    order: &ExactOrder,
    model: &activeinf_exact::agent_model::AgentModel,
) -> Result<(), Violation> {
    match (order.factors.forward.kind, model.forward_model) {
        (ForwardModelKind::SteadyState, ForwardModelKind::SteadyState) => steady_state_relations(order, model),
        (ForwardModelKind::Markov, ForwardModelKind::Markov) => markov_relations(order, model),
        (built, named) => Err(Violation(format!(
            "G̃ was built as the {} forward model but the input names `forward_model: {}`",
            built.name(),
            named.name()
        ))),
    }
}

/// The relations of eq. 5.6 that define G̃: `A M_1 = −B`, `A M_{j+1} = M_j`,
/// and block `(d, k)` of G̃ equals `C M_{k−d+1}` (plus D on the diagonal)
/// above the diagonal and zero below it.
pub fn steady_state_relations(
    order: &ExactOrder,
    model: &activeinf_exact::agent_model::AgentModel,
) -> Result<(), Violation> {
    let forward = &order.factors.forward;
    let gains = &forward.state_gains;
    let (q, l) = (model.outputs(), model.inputs());
    let minus_b = model.b.scale(&-Rational::one());
    if gains.is_empty() || model.a.mul(&gains[0]) != minus_b {
        return Err(Violation("G̃ violates eq. 5.6: A x^(p) + B u^(p) ≠ 0 for x^(p) = M₁ u^(p)".into()));
    }
    for j in 1..gains.len() {
        if model.a.mul(&gains[j]) != gains[j - 1] {
            return Err(Violation(format!("G̃ violates eq. 5.6: A M_{} ≠ M_{}", j + 1, j)));
        }
    }
    let p = order.order;
    for row in 0..=p {
        for col in 0..=p {
            let block = forward.matrix.block(row * q, col * l, q, l);
            let expected = if col < row {
                Matrix::zeros(q, l)
            } else {
                let mut expected = model.c.mul(&gains[col - row]);
                if let (Some(d), true) = (&model.d, row == col) {
                    expected = expected.add(d);
                }
                expected
            };
            if block != expected {
                return Err(Violation(format!(
                    "G̃ block ({row}, {col}) does not satisfy the steady-state relations of eq. 5.6"
                )));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::derive::derive;
    use activeinf_exact::stencil::Stencil;
    use quote::quote;

    fn r(n: i64, d: i64) -> Rational {
        Rational::new(n.into(), d.into())
    }

    fn derived() -> Derived {
        let spec = crate::parse::parse(quote! {
            T {
                plant: { A: [[-1, 1/2], [0, -2]], B: [[1], [1/3]], C: [[1, 0]] },
                embedding_order: 3,
                sample_time: 0.01,
                process_noise: { sigma: [0.05, 0.1], smoothness: 0.1 },
                observation_noise: { sigma: [0.05], smoothness: 0.2 },
                learning_rate: { perception: 0.2, action: 0.1 },
            }
        })
        .unwrap();
        derive(crate::validate::validate(spec).unwrap()).unwrap()
    }

    #[test]
    fn a_correct_derivation_passes() {
        verify(&derived()).unwrap();
    }

    #[test]
    fn a_corrupted_stencil_weight_is_rejected() {
        let mut e = DifferenceMatrix::new(Stencil::Backward, 4, 2);
        e.weights[(3, 2)] += r(1, 1_000_000);
        let err = moment_conditions(&e).unwrap_err();
        assert!(err.0.contains("row 3"), "{}", err.0);
        // Each stencil, each row: any corrupted weight is caught.
        for stencil in Stencil::ALL {
            let clean = DifferenceMatrix::new(stencil, 5, 2);
            for d in 0..=5 {
                for c in 0..clean.window_len() {
                    let mut bad = clean.clone();
                    bad.weights[(d, c)] += r(1, 7);
                    assert!(moment_conditions(&bad).is_err(), "{stencil} ({d},{c})");
                }
            }
        }
    }

    #[test]
    fn a_corrupted_precision_is_rejected() {
        let mut d = derived();
        d.orders[2].factors.process_temporal_precision[(1, 1)] += r(1, 10_000);
        let err = verify(&d).unwrap_err().to_string();
        assert!(err.contains("S·S⁻¹ ≠ I for the process noise") && err.contains("order 2"), "{err}");
    }

    #[test]
    fn a_corrupted_forward_model_is_rejected() {
        let mut d = derived();
        d.orders[3].factors.forward.matrix[(0, 2)] += r(1, 3);
        let err = verify(&d).unwrap_err().to_string();
        assert!(err.contains("G̃ block (0, 2)"), "{err}");
        let mut d = derived();
        d.orders[1].factors.forward.matrix[(1, 0)] = r(1, 1);
        assert!(verify(&d).unwrap_err().to_string().contains("G̃ block (1, 0)"));
        let mut d = derived();
        d.orders[2].factors.forward.state_gains[1][(0, 0)] += r(1, 2);
        assert!(verify(&d).unwrap_err().to_string().contains("eq. 5.6"));
    }

    fn derived_markov() -> Derived {
        let spec = crate::parse::parse(quote! {
            T {
                plant: { A: [[0, 1], [0, 0]], B: [[0], [1]], C: [[1, 0]], D: [[1/4]] },
                embedding_order: 3,
                sample_time: 0.01,
                process_noise: { sigma: [0.05, 0.1], smoothness: 0.1 },
                observation_noise: { sigma: [0.05], smoothness: 0.2 },
                learning_rate: { perception: 0.2, action: 0.1 },
                forward_model: markov,
                prior_dynamics: [[0, 1], [-4, -4]],
            }
        })
        .unwrap();
        derive(crate::validate::validate(spec).unwrap()).unwrap()
    }

    #[test]
    fn a_markov_forward_model_is_verified() {
        verify(&derived_markov()).unwrap();
        for (row, col) in [(2, 0), (0, 0), (0, 3), (3, 1)] {
            let mut d = derived_markov();
            d.orders[3].factors.forward.matrix[(row, col)] += r(1, 5);
            let err = verify(&d).unwrap_err().to_string();
            assert!(err.contains(&format!("G̃[{row}][{col}]")) && err.contains("from rest"), "{err}");
        }
        let mut d = derived_markov();
        d.orders[2].factors.forward.kind = ForwardModelKind::SteadyState;
        assert!(verify(&d).unwrap_err().to_string().contains("built as the steady_state forward model"));
    }

    #[test]
    fn constants_beyond_f64_are_rejected() {
        let spec = crate::parse::parse(quote! {
            T {
                plant: { A: [[-1]], B: [[1]], C: [[1]] },
                embedding_order: 12,
                sample_time: 1e-40,
                process_noise: { sigma: [0.05], smoothness: 0.1 },
                observation_noise: { sigma: [0.05], smoothness: 0.1 },
                learning_rate: { perception: 0.2, action: 0.1 },
            }
        })
        .unwrap();
        let d = derive(crate::validate::validate(spec).unwrap()).unwrap();
        let err = verify(&d).unwrap_err().to_string();
        assert!(err.contains("beyond the range of f64"), "{err}");
    }

    #[test]
    fn a_corrupted_difference_matrix_is_rejected() {
        let mut d = derived();
        d.orders[3].difference[(2, 1)] += r(1, 1);
        assert!(verify(&d).unwrap_err().to_string().contains("difference matrix"));
    }
}
