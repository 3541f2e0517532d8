//! How far the estimator precision is from the ideal S⁻¹ on table 5.1, and
//! what it does to the perception update's right-half-plane roots.

use activeinf_exact::agent_model::shift;
use activeinf_exact::covariance::{temporal_covariance, temporal_precision};
use activeinf_exact::estimator::estimator_covariance;
use activeinf_exact::stencil::{DifferenceMatrix, Stencil};
use activeinf_exact::{to_f64, Matrix, Rational};
use activeinf_sim::runtime_agent::AgentConfig;
use activeinf_sim::stability::{characteristic_polynomial, right_half_plane_roots};

fn r(n: i64, d: i64) -> Rational {
    Rational::new(n.into(), d.into())
}

/// Table 5.1 (A = −1, B = C = 1, σ_w = σ_z = 0.05, s_w = s_z = 1/10,
/// h = 1/1000, backward, o = 1) with the observation precision built from
/// the estimator covariance M instead of S(s_z²): how far M⁻¹ is from
/// S⁻¹ per order, and the right-half-plane roots of `D̃ − α_μ K`,
/// `α_μ = 0.2`, against those with the ideal precision.
#[test]
#[ignore = "prints the comparison; run with --ignored --nocapture"]
fn table_5_1_with_the_estimator_precision() {
    let (h, s, sigma, alpha) = (r(1, 1000), r(1, 10), r(1, 20), r(1, 5));
    let inverse_variance = (&sigma * &sigma).recip();
    for p in [3, 5, 8] {
        let ideal = temporal_precision(p, &s).unwrap();
        let d = shift(p);
        // D̃ − Ã with Ã = −I, and its Π_w-weighted square.
        let state_error_operator = d.add(&Matrix::identity(p + 1));
        let process = state_error_operator.transpose().mul(&ideal.scale(&inverse_variance)).mul(&state_error_operator);
        // Right-half-plane roots, and the largest real part of an
        // eigenvalue (f64 Schur), bracketed exactly: the number of
        // eigenvalues right of σ is the number of right-half-plane roots
        // of det(sI − (F − σI)).
        let roots = |temporal: &Matrix| {
            let gain = process.add(&temporal.scale(&inverse_variance));
            let flow = d.sub(&gain.scale(&alpha));
            let count = right_half_plane_roots(&characteristic_polynomial(&flow));
            let floats = nalgebra::DMatrix::from_fn(p + 1, p + 1, |i, j| to_f64(&flow[(i, j)]));
            let abscissa = floats.complex_eigenvalues().iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
            let right_of = |sigma: f64| {
                let shifted = flow.sub(&Matrix::identity(p + 1).scale(&Rational::from_float(sigma).unwrap()));
                right_half_plane_roots(&characteristic_polynomial(&shifted))
            };
            let margin = 1e-6 * abscissa.abs();
            (count, abscissa, right_of(abscissa - margin), right_of(abscissa + margin))
        };
        let folded = AgentConfig::table_5_1(p).model.fold().unwrap();
        assert_eq!(process.add(&ideal.scale(&inverse_variance)), folded.belief_hessian, "K as the agent folds it");
        let report = |(count, abscissa, left, right): (Option<usize>, f64, Option<usize>, Option<usize>)| {
            format!(
                "{count:?} right-half-plane roots; max Re λ = {abscissa:+.6e} \
                 ({left:?} eigenvalues right of it − 1e-6 rel., {right:?} right of it + 1e-6 rel.)"
            )
        };
        println!("p = {p}, ideal S⁻¹: {}", report(roots(&ideal)));
        for stride in [1, 40] {
            let e = DifferenceMatrix::strided(Stencil::Backward, p, 1, stride);
            let m = estimator_covariance(&e, &h, &s);
            let precision = m.inverse().unwrap();
            let covariance = temporal_covariance(p, &s);
            println!("  stride {stride}, M⁻¹: {}", report(roots(&precision)));
            for row in 0..=p {
                // Diagonal: relative; row: largest difference on the diagonal scale.
                let diagonal = to_f64(&((&precision[(row, row)] - &ideal[(row, row)]) / &ideal[(row, row)]));
                let scaled = (0..=p)
                    .map(|c| {
                        let diff = to_f64(&(&precision[(row, c)] - &ideal[(row, c)])).abs();
                        diff / f64::sqrt(to_f64(&(&ideal[(row, row)] * &ideal[(c, c)])))
                    })
                    .fold(0.0, f64::max);
                let m_diag = to_f64(&((&m[(row, row)] - &covariance[(row, row)]) / &covariance[(row, row)]));
                println!(
                    "    d = {row}: (M⁻¹−S⁻¹)_dd/S⁻¹_dd = {diagonal:+.3e}, \
                     max_c |M⁻¹−S⁻¹|_dc/√(S⁻¹_dd S⁻¹_cc) = {scaled:.3e}, (M−S)_dd/S_dd = {m_diag:+.3e}"
                );
            }
        }
    }
}
