// Observers of both input kinds, with the defaults and with every key.
use activeinf::runtime::{HiddenCauseObserver, KnownInputObserver, Scalar};
activeinf::activeinf! {
    /// Known input, defaults (exponential flow, α = 1, input order 0).
    Measured {
        role: observer,
        input: known,
        plant: { A: [[-1, 1], [0, -2]], B: [[1], [0]], C: [[1, 0]] },
        embedding_order: 3,
        sample_time: 0.01,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
    }
}

activeinf::activeinf! {
    /// Unknown input, least-squares embedding, forward Euler.
    Estimated {
        role: observer,
        input: unknown,
        input_order: 1,
        input_prior: { mean: [0], sigma: [10], smoothness: 0.2 },
        plant: { A: [[-1, 1], [0, -2]], B: [[1], [0]], C: [[1, 0]] },
        embedding_order: 2,
        stencil: least_squares,
        window: 8,
        sample_time: 0.01,
        process_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.01 },
        integrator: euler,
    }
}

fn main() {
    let mut measured = Measured::new();
    let mut estimated = Estimated::default();
    for k in 0..100 {
        let y = [0.01 * k as f64];
        measured.observe(y, [1.0]);
        estimated.observe(y);
    }
    assert!(measured.windows_full() && estimated.windows_full());
    assert!(estimated.input()[0].is_finite() && measured.state().iter().all(|x| x.is_finite()));
    assert_eq!(Measured::WARM_UP, 4);
    // Each implements the runtime trait of its input, generic over the scalar.
    assert_eq!(through_known_input(&mut measured), measured.state()[0]);
    assert_eq!(through_hidden_cause(&mut estimated), estimated.input()[0]);
}

fn through_known_input<S: Scalar, O: KnownInputObserver<S>>(observer: &mut O) -> S {
    observer.observe(&[S::ZERO], &[S::ZERO]);
    observer.observe_missing(&[S::ZERO]);
    observer.state()[0]
}

fn through_hidden_cause<S: Scalar, O: HiddenCauseObserver<S>>(observer: &mut O) -> S {
    observer.observe(&[S::ZERO]);
    observer.observe_missing();
    observer.input()[0]
}
