//! Where the derivation of one `activeinf!` invocation spends its time,
//! phase by phase. Run it in the profile a user's build gives a proc macro
//! (unoptimised): `cargo run -p activeinf-codegen --example derive_phases`.
//! The model is that of `examples/configs/stable-p8.toml`.

use std::time::Instant;

use activeinf_codegen::{derive, emit, parse, validate, verify};
use activeinf_exact::estimator::estimator_covariance;
use activeinf_exact::orders::derive_order;

const STABLE_P8: &str = "StableP8 {
    plant: { A: [[-1]], B: [[1]], C: [[1]] },
    embedding_order: 8, stencil: least_squares, window: 512, degree: 8, sample_time: 0.001,
    process_noise: { sigma: [0.05], smoothness: 0.1 },
    observation_noise: { sigma: [0.05], smoothness: 0.1, precision: estimator },
    learning_rate: { perception: 1/5, action: 3/200 },
}";

fn main() {
    let text = std::env::args().nth(1).map_or_else(|| STABLE_P8.to_string(), |f| std::fs::read_to_string(f).unwrap());
    let tokens: proc_macro2::TokenStream = text.parse().expect("tokens");
    let time = |what: &str, (t, cpu): (Instant, f64)| {
        println!("{what:<44} {:>9.3} s wall {:>9.3} s cpu", t.elapsed().as_secs_f64(), cpu_seconds() - cpu)
    };

    let t = (Instant::now(), cpu_seconds());
    let model = validate::validate(parse::parse(tokens).expect("parses")).expect("validates");
    time("parse + validate", t);

    let (agent, embedding, h) = (&model.agent, &model.embedding, &model.sample_time);
    let p = agent.order;
    // The orders the agent runs at (for a least-squares fit 0 and p), but the trivial order 0.
    for k in embedding.live_orders(p).into_iter().filter(|&k| k > 0) {
        let t = (Instant::now(), cpu_seconds());
        let stencil = embedding.matrix(k, p);
        time(&format!("order {k}: stencil"), t);
        let t = (Instant::now(), cpu_seconds());
        let m = estimator_covariance(&stencil, h, &agent.observation.smoothness);
        time(&format!("order {k}: estimator covariance E_h R E_hᵀ"), t);
        let t = (Instant::now(), cpu_seconds());
        let precision = m.inverse().expect("invertible");
        time(&format!("order {k}: its inverse"), t);
        let t = (Instant::now(), cpu_seconds());
        let factors = agent.with_order(k).factors_with(precision).expect("factors");
        time(&format!("order {k}: agent factors"), t);
        let t = (Instant::now(), cpu_seconds());
        let _ = agent.with_order(k).fold_factors(factors);
        time(&format!("order {k}: folding"), t);
        let t = (Instant::now(), cpu_seconds());
        let _ = derive_order(agent, embedding, h, k).expect("derives");
        time(&format!("order {k}: derive_order (all of the above)"), t);
    }

    let t = (Instant::now(), cpu_seconds());
    let derived = derive::derive(model).expect("derives");
    time("derive (all orders)", t);
    let t = (Instant::now(), cpu_seconds());
    verify::verify(&derived).expect("verifies");
    time("verify", t);
    let t = (Instant::now(), cpu_seconds());
    let code = emit::controller::emit(&derived, None);
    time("emit", t);
    let t = (Instant::now(), cpu_seconds());
    let size = code.to_string().len();
    time("to_string", t);
    println!("emitted {size} bytes");
}

/// User plus system time of this process so far (Linux `/proc/self/stat`,
/// in clock ticks of 1/100 s); 0 where that file does not exist. On a shared
/// machine this moves less than the wall time.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else { return 0.0 };
    // Fields after the parenthesised command name; utime and stime are the 14th and 15th.
    let fields: Vec<&str> = stat.rsplit_once(')').map_or("", |(_, rest)| rest).split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}
