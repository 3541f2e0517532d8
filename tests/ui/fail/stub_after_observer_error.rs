// After an error in an observer's invocation the type still exists, as a
// stub with the generated observer's items and the trait of its input: its
// uses below add no errors of their own, and only the bad key is reported.
use activeinf::runtime::{HiddenCauseObserver, Observer};

activeinf::activeinf! {
    /// Unknown input with a misspelt key.
    Estimated {
        role: observer,
        input: unknown,
        input_prior: { mean: [0.5], sigma: [54.6] },
        plant: { A: [[-1, 1], [0, -2]], B: [[1], [0]], C: [[1, 0]] },
        embedding_order: 3,
        sample_time: 0.01,
        proces_noise: { sigma: [0.05, 0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
    }
}

fn through_trait<O: HiddenCauseObserver>(observer: &mut O, y: f64) -> f64 {
    observer.observe(&[y]);
    observer.input()[0]
}

fn main() {
    let mut observer = Estimated::default().with_learning_rate(Estimated::DEFAULT_LEARNING_RATE);
    let x = observer.observe([0.1]);
    let v = through_trait(&mut observer, x[0] + x[1]);
    let estimate: [f64; 2] = observer.state();
    println!("{v} {estimate:?} {:?} {}", observer.input(), Observer::missing_samples(&observer));
}
