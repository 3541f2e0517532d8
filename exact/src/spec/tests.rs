//! The rules of the specification, one test per group.

use super::text::{edit_distance, shown};
use super::*;
use crate::observer::ObserverInput;
use crate::stencil::Embedding;
use crate::{parse_rational, Matrix, Rational};
use alloc::string::ToString;
use alloc::vec;
use alloc::vec::Vec;

fn q(text: &str) -> Rational {
    parse_rational(text).unwrap()
}

#[test]
fn suggestions_are_close_words_only() {
    assert_eq!(closest("bakward", STENCIL_NAMES), Some("backward"));
    assert_eq!(closest("zzz", STENCIL_NAMES), None);
    assert_eq!(edit_distance("kitten", "sitting"), 3);
}

#[test]
fn values_show_as_written() {
    let cases = [("-0.05", "-0.05"), ("0", "0"), ("1e-3", "0.001"), ("12.5", "12.5"), ("1/3", "1/3"), ("-7", "-7")];
    for (text, expected) in cases {
        assert_eq!(shown(&q(text)), expected);
    }
}

#[test]
fn a_bad_sigma_names_its_entry() {
    let error = check_sigma("observation_noise", &[q("0.05"), q("-0.05")], Some(2)).unwrap_err();
    assert_eq!(error.key.as_str(), "observation_noise.sigma[1]");
    assert_eq!(error.key.list(), "observation_noise.sigma");
    assert_eq!(KeyPath::from("plant.A").list(), "plant.A");
    assert_eq!(KeyPath::from("odd[x]").list(), "odd[x]");
}

#[test]
fn shapes_name_the_matrix() {
    assert!(check_plant_shapes((1, 1), (1, 1), (1, 1), None).is_empty());
    let errors = check_plant_shapes((2, 2), (1, 1), (1, 3), Some((2, 2)));
    let keys: Vec<&str> = errors.iter().map(|e| e.key.as_str()).collect();
    assert_eq!(keys, ["plant.B", "plant.C", "plant.D"]);
    assert_eq!(errors[0].to_string(), "B has 1 row but A has 2 states; expected 2 rows, one per state");
}

#[test]
fn ranges_and_signs() {
    assert!(check_order(MAX_ORDER).is_ok());
    assert!(check_order(MAX_ORDER + 1).unwrap_err().to_string().contains("(2p−1)!!/(2s²)^p"));
    assert_eq!(check_accuracy(0).unwrap_err().key.as_str(), "accuracy");
    assert!(check_sample_time(&q("0")).is_err());
    // Out-of-range values are shown in exponent form, not hundreds of digits.
    let huge = check_sample_time(&q("1e400")).unwrap_err().to_string();
    assert!(huge.starts_with("1e400 is too large"), "{huge}");
    let tiny = check_sample_time(&q("1e-400")).unwrap_err().to_string();
    assert!(tiny.starts_with("1e-400 is too small"), "{tiny}");
    assert_eq!(shown(&(q("1") / q("3") * q("1e-40"))), "≈3.3333333333333333e-41");
    assert_eq!(shown(&q("-25e30")), "-2.5e31");
    assert_eq!(shown(&q("-0.05")), "-0.05");
    assert!(check_rate("action", &q("0")).is_ok());
    assert!(check_rate("action", &q("-1/10")).is_err());
    let (sigma, smoothness) = ([q("0.05")], q("0"));
    let parts = SpecParts {
        process_sigma: Some(&sigma),
        process_smoothness: Some(&smoothness),
        a: Some(&Matrix::identity(2)),
        ..SpecParts::default()
    };
    let errors = check_parts(&parts);
    let keys: Vec<&str> = errors.iter().map(|e| e.key.as_str()).collect();
    assert_eq!(keys, ["process_noise.sigma", "process_noise.smoothness"]);
    let ls = Embedding::LeastSquares { degree: 3, window: 3 };
    assert_eq!(check_embedding(&ls, 4).len(), 2);
}

#[test]
fn prior_dynamics_must_be_square_and_stable() {
    let m = |rows: &[&[i64]]| {
        Matrix::from_rows(
            rows.iter().map(|row| row.iter().map(|&v| Rational::from_integer(v.into())).collect()).collect(),
        )
    };
    assert!(check_prior_dynamics(&m(&[&[0, 1], &[-4, -4]]), Some(2)).is_ok());
    let e = check_prior_dynamics(&m(&[&[0, 1], &[0, 0]]), Some(2)).unwrap_err();
    assert_eq!(e.key.as_str(), "prior_dynamics");
    assert!(e.to_string().contains("not stable") && e.to_string().contains("A − BK"), "{e}");
    let e = check_prior_dynamics(&m(&[&[-1]]), Some(2)).unwrap_err();
    assert!(e.to_string().contains("1 × 1 but A has 2 states"), "{e}");
    let a = m(&[&[0, 1], &[0, 0]]);
    let prior = m(&[&[0, 1], &[1, -1]]);
    let parts = SpecParts { a: Some(&a), prior_dynamics: Some(&prior), ..SpecParts::default() };
    assert_eq!(check_parts(&parts).len(), 1);
}

#[test]
fn a_singular_a_needs_the_markov_forward_model() {
    let singular = Matrix::from_rows(alloc::vec![alloc::vec![q("0"), q("1")], alloc::vec![q("0"), q("0")]]);
    let e = check_forward_model(&singular, ForwardModelKind::SteadyState).unwrap_err();
    assert_eq!(e.key.as_str(), "plant.A");
    let text = e.to_string();
    assert!(text.contains("`forward_model: markov`") && text.contains("forward_model = \"markov\""), "{text}");
    assert!(check_forward_model(&singular, ForwardModelKind::Markov).is_ok());
    assert!(check_forward_model(&Matrix::identity(2), ForwardModelKind::SteadyState).is_ok());
    let parts = |kind| SpecParts { a: Some(&singular), forward_model: kind, ..SpecParts::default() };
    assert_eq!(check_parts(&parts(Some(ForwardModelKind::SteadyState))).len(), 1);
    assert!(check_parts(&parts(Some(ForwardModelKind::Markov))).is_empty());
    // An unknown forward model was reported by its reader: nothing to add.
    assert!(check_parts(&parts(None)).is_empty());
}

#[test]
fn forward_model_names() {
    for kind in [ForwardModelKind::SteadyState, ForwardModelKind::Markov] {
        assert_eq!(ForwardModelKind::from_name(kind.name()), Ok(kind));
    }
    assert_eq!(ForwardModelKind::default(), ForwardModelKind::SteadyState);
    let e = ForwardModelKind::from_name("markow").unwrap_err();
    assert_eq!(e.key.as_str(), "forward_model");
    assert!(
        e.to_string().contains("unknown forward model `markow`") && e.to_string().contains("did you mean `markov`?")
    );
}

#[test]
fn integrator_names() {
    for kind in [Integrator::Euler, Integrator::Exponential] {
        assert_eq!(Integrator::from_name(kind.name()), Ok(kind));
    }
    assert_eq!(Integrator::default(), Integrator::Euler);
    let e = Integrator::from_name("exponentail").unwrap_err();
    assert_eq!(e.key.as_str(), "integrator");
    assert!(e.to_string().contains("did you mean `exponential`?"), "{e}");
    for kind in [PlantIntegration::Euler, PlantIntegration::Zoh] {
        assert_eq!(PlantIntegration::from_name(kind.name()), Ok(kind));
    }
    assert!(check_update_form(Integrator::Euler, Some(UpdateForm::Transition)).is_ok());
    assert!(check_update_form(Integrator::Exponential, None).is_ok());
    let e = check_update_form(Integrator::Exponential, Some(UpdateForm::Factored)).unwrap_err();
    assert_eq!(e.key.as_str(), "update_form");
    let e = PlantIntegration::from_name("zoj").unwrap_err();
    assert_eq!(e.key.as_str(), "plant_integration");
    assert!(e.to_string().contains("did you mean `zoh`?"), "{e}");
}

#[test]
fn input_limits_name_their_entry() {
    let limits = |min: &[&str], max: &[&str]| InputLimits {
        min: min.iter().map(|t| q(t)).collect(),
        max: max.iter().map(|t| q(t)).collect(),
    };
    assert!(check_input_limits(&limits(&["-1", "-2"], &["1", "1/3"]), Some(2)).is_empty());
    let errors = check_input_limits(&limits(&["-1", "1/2"], &["1", "1/3"]), Some(2));
    assert_eq!(errors.len(), 1);
    assert_eq!(errors[0].key.as_str(), "input_limits.max[1]");
    assert_eq!(errors[0].key.list(), "input_limits.max");
    assert!(errors[0].to_string().contains("1/3 of input 1 is not above its lower limit 0.5"), "{}", errors[0]);
    // Equal limits leave no room either.
    assert_eq!(check_input_limits(&limits(&["1"], &["1"]), Some(1)).len(), 1);
    let errors = check_input_limits(&limits(&["-1"], &["1", "2"]), Some(1));
    let keys: Vec<&str> = errors.iter().map(|e| e.key.as_str()).collect();
    assert_eq!(keys, ["input_limits.max"]);
    assert!(errors[0].to_string().starts_with("2 upper limits for 1 input of B"), "{}", errors[0]);
    // Through the one checker, with B's columns.
    let b = Matrix::identity(1);
    let bad = limits(&["2"], &["1"]);
    let parts = SpecParts { b: Some(&b), input_limits: Some(&bad), ..SpecParts::default() };
    assert_eq!(check_parts(&parts)[0].key.as_str(), "input_limits.max[0]");
    assert!(limits(&["-1"], &["1"]).contain(&[q("1")]) && !limits(&["-1"], &["1"]).contain(&[q("11/10")]));
}

#[test]
fn single_precision_needs_an_output_range_and_forward_euler() {
    assert_eq!(ScalarType::from_name("f32"), Ok(ScalarType::F32));
    assert_eq!(ScalarType::from_name("f64").map(ScalarType::name), Ok("f64"));
    let unknown = ScalarType::from_name("f33").unwrap_err();
    assert_eq!(unknown.key.as_str(), "scalar");
    assert!(unknown.expected.contains("did you mean `f32`"), "{unknown}");
    let range = OutputRange { min: vec![q("-1/2")], max: vec![q("3")] };
    assert!(check_scalar(ScalarType::F64, None, Integrator::Exponential).is_empty(), "f64 needs neither");
    assert!(check_scalar(ScalarType::F32, Some(&range), Integrator::Euler).is_empty());
    let keys = |errors: Vec<SpecError>| errors.into_iter().map(|e| e.key.to_string()).collect::<Vec<_>>();
    assert_eq!(keys(check_scalar(ScalarType::F32, None, Integrator::Exponential)), ["scalar", "integrator"]);
    // Bounds per output, each lower below its upper, named by entry; through the one checker.
    let c = Matrix::identity(2);
    let two = OutputRange { min: vec![q("0"), q("1")], max: vec![q("1"), q("1")] };
    let parts = SpecParts { c: Some(&c), output_range: Some(&two), ..SpecParts::default() };
    let errors = check_parts(&parts);
    assert_eq!(keys(errors.clone()), ["output_range.max[1]"]);
    assert!(errors[0].problem.contains("upper bound 1 of output 1 is not above its lower bound 1"), "{}", errors[0]);
    let errors = check_output_range(&range, Some(2));
    assert_eq!(keys(errors.clone()), ["output_range.min", "output_range.max"]);
    assert!(errors[0].to_string().starts_with("1 lower bound for 2 outputs of C"), "{}", errors[0]);
}

#[test]
fn steady_state_inputs_solve_the_equilibrium_in_least_squares() {
    let m = |rows: &[&[&str]]| Matrix::from_rows(rows.iter().map(|r| r.iter().map(|t| q(t)).collect()).collect());
    // x' = −x + u at x = 2: u = 2, exactly.
    assert_eq!(steady_state_input(&m(&[&["-1"]]), &m(&[&["1"]]), &[q("2")]), Some((vec![q("2")], true)));
    // x' = −3x + 2u at x = 1/3: u = 1/2.
    assert_eq!(steady_state_input(&m(&[&["-3"]]), &m(&[&["2"]]), &[q("1/3")]), Some((vec![q("1/2")], true)));
    // Two states, one input: A x = (−1, −2) needs B u = (1, 2), which
    // u (1, 1)ᵀ cannot give; least squares: u = (1 + 2)/2.
    let a = m(&[&["-1", "0"], &["0", "-2"]]);
    let b = m(&[&["1"], &["1"]]);
    assert_eq!(steady_state_input(&a, &b, &[q("1"), q("1")]), Some((vec![q("3/2")], false)));
    // Two inputs acting alike: no unique u_ss.
    assert_eq!(steady_state_input(&m(&[&["-1"]]), &m(&[&["1", "1"]]), &[q("1")]), None);
}

#[test]
fn observer_inputs_name_their_entry() {
    assert_eq!(Role::from_name("observer"), Ok(Role::Observer));
    assert!(Role::from_name("observr").unwrap_err().expected.contains("did you mean `observer`"));
    assert_eq!(InputKind::from_name("unknown"), Ok(InputKind::Unknown));
    assert_eq!(InputKind::from_name("measured").unwrap_err().key.as_str(), "input");
    let prior = |mean: &[&str], sigma: &[&str]| ObserverInput::Unknown {
        order: 2,
        prior: crate::observer::InputPrior {
            mean: mean.iter().map(|v| q(v)).collect(),
            sigma: sigma.iter().map(|v| q(v)).collect(),
            smoothness: Some(q("0")),
        },
    };
    let keys = |errors: Vec<SpecError>| errors.into_iter().map(|e| e.key.to_string()).collect::<Vec<_>>();
    assert_eq!(
        keys(check_observer_input(&prior(&["0.5"], &["1", "0"]), Some(1), Some(2))),
        ["input_prior.sigma", "input_prior.smoothness"]
    );
    assert_eq!(
        keys(check_observer_input(&prior(&["0.5"], &["0"]), Some(1), Some(2))),
        ["input_prior.sigma[0]", "input_prior.smoothness"]
    );
    assert_eq!(keys(check_observer_input(&ObserverInput::Known { order: 13 }, Some(1), Some(3))), ["input_order"]);
    assert!(check_observer_input(&ObserverInput::Known { order: 2 }, Some(1), Some(2)).is_empty());
    // A known input's order above p is refused, an unknown input's is not.
    assert_eq!(keys(check_observer_input(&ObserverInput::Known { order: 4 }, Some(1), Some(3))), ["input_order"]);
    assert!(check_observer_input(&ObserverInput::Known { order: 4 }, Some(1), None).is_empty());
}

#[test]
fn matrices_from_text() {
    assert_eq!(parse_matrix("[[1e-3]]").unwrap(), Matrix::from_rows(alloc::vec![alloc::vec![q("1/1000")]]));
    let cases = [
        ("[]", "no rows"),
        ("[[]]", "row 1 is empty"),
        ("[[1, 2], [3]]", "row 2 has 1 entry but row 1 has 2"),
        ("[[1, x]]", "`x` is not a number"),
        ("[[1,,2]]", "expected a number"),
        ("[[1]] junk", "found `junk`"),
        ("[[1], [2]", "ends there"),
        ("1", "starts with `[[`"),
        ("[[[1]]]", "expected a number"),
        ("[[1 2]]", "`1 2` is not a number"),
    ];
    for (text, needle) in cases {
        let e = parse_matrix(text).unwrap_err().to_string();
        assert!(e.contains(needle), "{text}: {e}");
    }
    assert_eq!(parse_matrix("[[1, 2], [3]]").unwrap_err().column, 10);
}

#[test]
fn an_integrator_needs_a_prior_of_its_own() {
    let m = |rows: &[&[&str]]| Matrix::from_rows(rows.iter().map(|r| r.iter().map(|t| q(t)).collect()).collect());
    let double_integrator = m(&[&["0", "1"], &["0", "0"]]);
    let e = check_thesis_prior(&double_integrator, ForwardModelKind::Markov).unwrap_err();
    assert_eq!(e.key.as_str(), "plant.A");
    assert!(e.expected.contains("`prior_dynamics: [[..]]`") && e.expected.contains("examples/position.rs"), "{e}");
    // An invertible A feels every set point; steady state refuses a singular A itself.
    assert!(check_thesis_prior(&m(&[&["-1", "0"], &["0", "-2"]]), ForwardModelKind::Markov).is_ok());
    assert!(check_thesis_prior(&double_integrator, ForwardModelKind::SteadyState).is_ok());
    let prior = m(&[&["0", "1"], &["-4", "-4"]]);
    let parts = |thesis_prior, prior_dynamics| SpecParts {
        a: Some(&double_integrator),
        forward_model: Some(ForwardModelKind::Markov),
        prior_dynamics,
        thesis_prior,
        ..SpecParts::default()
    };
    assert_eq!(check_parts(&parts(true, None)).len(), 1);
    assert!(check_parts(&parts(false, Some(&prior))).is_empty());
    // Unknown (a reader that reported its prior_dynamics): nothing to add.
    assert!(check_parts(&parts(false, None)).is_empty());
}
