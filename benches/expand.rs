//! Expansion time of `activeinf!`: `activeinf_codegen::try_expand` on the
//! tokens of one invocation, for the largest model within the documented
//! caps (n = q = l = 6, p = 12) and for growing embedding order at n = q = l = 1
//! and n = q = l = 6. Before the criterion runs, one expansion per model is
//! timed phase by phase (parse, validate, derive, verify, emit) to show where
//! the time goes, including the least-squares and estimator-precision models
//! of [`NAMED`]. A user's build runs the macro unoptimised; to time that,
//! `cargo bench --bench expand --profile dev -- nomatch`.

use std::fmt::Write as _;
use std::hint::black_box;
use std::time::{Duration, Instant};

use activeinf_codegen::{derive, emit, parse, try_expand, validate, verify};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use proc_macro2::TokenStream;

/// Embedding orders of the growth series.
const ORDERS: [usize; 5] = [0, 3, 6, 9, 12];
/// The largest models the caps admit: n = q = l with n(p + 1) ≤ 28.
const CAP_BOUNDARY: [(usize, usize); 6] = [(1, 12), (2, 12), (3, 8), (4, 6), (5, 4), (6, 3)];

/// An invocation body with `n` states, outputs and inputs and embedding
/// order `p`. A has a diagonal of −1.5 … −4 and off-diagonal entries of at
/// most 0.2 (strictly diagonally dominant, so stable and invertible, as
/// validation requires); all entries are short decimals, as a user would
/// write them.
fn model(n: usize, p: usize, o: usize) -> String {
    let entry = |i: usize, j: usize, salt: usize| {
        let v = ((i * 7 + j * 3 + salt) % 9) as i64 - 4; // −4 … 4
        format!("{:.1}", v as f64 / 10.0)
    };
    let matrix = |rows: usize, cols: usize, f: &dyn Fn(usize, usize) -> String| {
        let rows: Vec<String> =
            (0..rows).map(|i| format!("[{}]", (0..cols).map(|j| f(i, j)).collect::<Vec<_>>().join(", "))).collect();
        format!("[{}]", rows.join(", "))
    };
    let a = matrix(n, n, &|i, j| {
        if i == j {
            format!("{:.1}", -1.5 - 0.5 * i as f64)
        } else {
            format!("{:.2}", entry(i, j, 0).parse::<f64>().unwrap() / 2.0)
        }
    });
    let b = matrix(n, n, &|i, j| if i == j { "1".into() } else { entry(i, j, 1) });
    let c = matrix(n, n, &|i, j| if i == j { "1".into() } else { entry(i, j, 2) });
    let sigma = |v: f64| format!("[{}]", vec![format!("{v}"); n].join(", "));
    let mut text = String::new();
    write!(
        text,
        "Agent {{ plant: {{ A: {a}, B: {b}, C: {c} }}, embedding_order: {p}, accuracy: {o}, stencil: backward, \
         sample_time: 0.001, process_noise: {{ sigma: {}, smoothness: 0.1 }}, \
         observation_noise: {{ sigma: {}, smoothness: 0.1 }}, learning_rate: {{ perception: 0.2, action: 0.1 }} }}",
        sigma(0.05),
        sigma(0.05)
    )
    .unwrap();
    text
}

/// Models beyond the growth series: the least-squares fit with the
/// estimator precision of `examples/configs/stable-p8.toml` (the slowest
/// model a user is likely to write) and the estimator precision on the
/// thesis's stencil and at the cap boundary.
const NAMED: [(&str, &str); 3] = [
    (
        "stable-p8 (least squares 512, degree 8, estimator)",
        "StableP8 { plant: { A: [[-1]], B: [[1]], C: [[1]] }, embedding_order: 8, stencil: least_squares, \
         window: 512, degree: 8, sample_time: 0.001, process_noise: { sigma: [0.05], smoothness: 0.1 }, \
         observation_noise: { sigma: [0.05], smoothness: 0.1, precision: estimator }, \
         learning_rate: { perception: 1/5, action: 3/200 } }",
    ),
    (
        "thesis p=3, estimator",
        "Thesis { plant: { A: [[-1]], B: [[1]], C: [[1]] }, embedding_order: 3, sample_time: 0.001, \
         process_noise: { sigma: [0.05], smoothness: 0.1 }, \
         observation_noise: { sigma: [0.05], smoothness: 0.1, precision: estimator }, \
         learning_rate: { perception: 0.2, action: 0.1 } }",
    ),
    (
        "n=q=l=1 p=12 least squares 64, degree 12, estimator",
        "Wide { plant: { A: [[-1]], B: [[1]], C: [[1]] }, embedding_order: 12, stencil: least_squares, \
         window: 64, degree: 12, sample_time: 0.001, process_noise: { sigma: [0.05], smoothness: 0.1 }, \
         observation_noise: { sigma: [0.05], smoothness: 0.1, precision: estimator }, \
         learning_rate: { perception: 0.2, action: 0.1 } }",
    ),
];

fn tokens(n: usize, p: usize, o: usize) -> TokenStream {
    model(n, p, o).parse().expect("the generated invocation is valid Rust tokens")
}

/// One expansion, phase by phase; returns the phase times and the size of
/// the emitted code.
fn phases(input: TokenStream) -> ([Duration; 5], usize) {
    let t0 = Instant::now();
    let spec = parse::parse(input).expect("parses");
    let t1 = Instant::now();
    let model = validate::validate(spec).expect("validates");
    let t2 = Instant::now();
    let derived = derive::derive(model).expect("derives");
    let t3 = Instant::now();
    verify::verify(&derived).expect("verifies");
    let t4 = Instant::now();
    let code = emit::controller::emit(&derived, None);
    let t5 = Instant::now();
    let size = code.to_string().len();
    ([t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4], size)
}

fn report_phases() {
    eprintln!("phase times of one expansion (ms): parse, validate, derive, verify, emit | total | emitted characters");
    let mut models: Vec<(usize, usize, usize)> = ORDERS.iter().map(|&p| (1, p, 1)).collect();
    models.extend(CAP_BOUNDARY.iter().map(|&(n, p)| (n, p, 1)));
    // The largest accuracy order only lengthens the window (E has p + o columns).
    models.push((4, 6, 8));
    let mut inputs: Vec<(String, String)> =
        models.into_iter().map(|(n, p, o)| (format!("n=q=l={n} p={p:2} o={o}"), model(n, p, o))).collect();
    inputs.extend(NAMED.iter().map(|(label, text)| (label.to_string(), text.to_string())));
    for (label, text) in inputs {
        let input = || text.parse::<TokenStream>().expect("the benchmark models are valid Rust tokens");
        // Best of three for the quick ones, to keep one-off effects out.
        let first = phases(input());
        let repeat = if first.0.iter().sum::<Duration>() < Duration::from_secs(1) { 2 } else { 0 };
        let runs: Vec<([Duration; 5], usize)> =
            std::iter::once(first).chain((0..repeat).map(|_| phases(input()))).collect();
        let best = runs.iter().min_by_key(|(t, _)| t.iter().sum::<Duration>()).unwrap();
        let ms: Vec<String> = best.0.iter().map(|d| format!("{:9.3}", d.as_secs_f64() * 1e3)).collect();
        let total: Duration = best.0.iter().sum();
        eprintln!("{label}: {} | {:9.3} | {}", ms.join(" "), total.as_secs_f64() * 1e3, best.1);
    }
}

/// Inside `derive` for the largest model: the factors of every warm-up order
/// are derived from scratch, so the time per order (and the forward model at the full order
/// alone) shows how the total builds up. Also: how much of the emitted code
/// is the exact rationals spelled out as string literals.
fn report_largest() {
    let (n, p) = (2, 12);
    let model = validate::validate(parse::parse(tokens(n, p, 1)).unwrap()).unwrap();
    let agent = &model.agent;
    let mut line = String::new();
    let mut sum = Duration::ZERO;
    for k in 0..=p {
        let start = Instant::now();
        black_box(agent.with_order(k).factors().unwrap());
        let t = start.elapsed();
        sum += t;
        write!(line, " {k}:{:.0}", t.as_secs_f64() * 1e3).unwrap();
    }
    eprintln!("n=q=l={n} p={p}: factors per order (ms){line}; sum {:.0} ms", sum.as_secs_f64() * 1e3);
    let start = Instant::now();
    black_box(
        activeinf_exact::forward::forward_model(agent.forward_model, &agent.a, &agent.b, &agent.c, None, p).unwrap(),
    );
    eprintln!("n=q=l={n} p={p}: forward model G̃ alone {:.0} ms", start.elapsed().as_secs_f64() * 1e3);
    let code = try_expand(tokens(n, p, 1)).unwrap();
    let (mut strings, mut total) = (0usize, 0usize);
    fn walk(stream: TokenStream, strings: &mut usize, total: &mut usize) {
        for tree in stream {
            match tree {
                proc_macro2::TokenTree::Group(g) => walk(g.stream(), strings, total),
                proc_macro2::TokenTree::Literal(l) => {
                    let text = l.to_string();
                    *total += text.len();
                    if text.starts_with('"') {
                        *strings += text.len();
                    }
                }
                other => *total += other.to_string().len(),
            }
        }
    }
    walk(code, &mut strings, &mut total);
    eprintln!(
        "n=q=l={n} p={p}: emitted tokens {total} characters, of which string literals (the _EXACT rationals) {strings}"
    );
}

fn expansion(c: &mut Criterion) {
    report_phases();
    report_largest();
    let mut group = c.benchmark_group("expand/n=q=l=1");
    for p in ORDERS {
        let input = tokens(1, p, 1);
        try_expand(input.clone()).expect("the benchmark models are valid");
        group.bench_with_input(BenchmarkId::new("p", p), &input, |b, input| {
            b.iter(|| try_expand(black_box(input.clone())).unwrap())
        });
    }
    group.finish();
    let mut group = c.benchmark_group("expand/cap boundary n(p+1) ≤ 28");
    for (n, p) in CAP_BOUNDARY {
        let input = tokens(n, p, 1);
        try_expand(input.clone()).expect("the benchmark models are valid");
        group.bench_with_input(BenchmarkId::new(format!("n=q=l={n}"), p), &input, |b, input| {
            b.iter(|| try_expand(black_box(input.clone())).unwrap())
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    targets = expansion
}
criterion_main!(benches);
