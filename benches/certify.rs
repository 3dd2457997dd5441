//! `nse-check certify` timings (issue #6 bars: N = 5 under 5 s, N = 10 under 60 s).
//! Run: `cargo bench --features sdp --bench certify`.
//!
//! `n5_*` and `n10_continuous`: one iteration is the rate certificate of one configuration
//! (`best_rate`: γ = 0, then k-section to the resolution of `STEPS` halvings, two SDP solves per
//! round, every candidate verified a posteriori; no σ-scale search, no grid).
//! `n10_event_certify*`: one iteration is the whole default `nse-check certify <file>` (event
//! mode: the rate search and the σ-scale search sharing each round's two solves, then the
//! comparison), as the command line runs it; `n10_event_certify` with σ_i = 0.8/d_i (not
//! certifiable: γ = 0 fails and only the σ search runs), `n10_event_certify_certifiable` with
//! σ_i = 0.1/d_i (certified: both searches run to the end).

use criterion::{criterion_group, criterion_main, Criterion};
use nse_check::certify::lmi::{LqSystem, WStructure};
use nse_check::certify::{
    best_rate, certify as certify_command, CertProblem, CertifyMode, CertifyOptions,
};
use nse_check::config::Problem;
use nse_check::game::PseudoGradient;
use std::path::Path;
use std::time::Duration;

const STEPS: usize = 8;

/// N players, M_ij = q_i (1 + [i = j]) with q_i = 1 + i/10, ring + chords, α = 0.05, β = 3,
/// trigger thresholds `sigma` (e.g. "0.8/d_in").
fn generated(n: usize, sigma: &str) -> Problem {
    let m: Vec<String> = (0..n)
        .map(|i| {
            let q = 1.0 + 0.1 * i as f64;
            let row: Vec<String> = (0..n)
                .map(|j| format!("{}", q * if i == j { 2.0 } else { 1.0 }))
                .collect();
            format!("[{}]", row.join(", "))
        })
        .collect();
    let b: Vec<String> = (0..n)
        .map(|i| format!("{}", -10.0 - 2.0 * i as f64))
        .collect();
    let mut edges: Vec<String> = (0..n)
        .map(|i| format!("[{}, {}]", i + 1, (i + 1) % n + 1))
        .collect();
    for i in (0..n).step_by(2) {
        edges.push(format!("[{}, {}]", (i + 2) % n + 1, i + 1));
    }
    let text = format!(
        "[game]\nlower = 0.0\nupper = 16.0\n[game.cost]\nmodel = \"linear_quadratic\"\nmatrix = [{}]\noffset = [{}]\n[graph]\nedges = [{}]\n[algorithm]\nalpha = 0.05\nbeta = 3.0\nsigma = \"{}\"\neta = 10.0\nkappa = 1.075\nc = 1.0\na = 0.05\n",
        m.join(", "),
        b.join(", "),
        edges.join(", "),
        sigma
    );
    Problem::from_toml_str(&text).expect("generated game is valid")
}

fn cert(p: &Problem, mode: CertifyMode, sigma_scale: f64) -> CertProblem {
    let (m, _) = p.game.cost.affine().expect("LQ");
    let alg = &p.algorithm;
    let sys = LqSystem::new(m, &p.network, alg.alpha, alg.beta);
    let k: Vec<f64> = alg
        .c
        .iter()
        .map(|c| (alg.kappa.ln() - alg.a.ln()) / c)
        .collect();
    let sigma =
        (mode == CertifyMode::Event).then(|| alg.sigma.iter().map(|s| s * sigma_scale).collect());
    CertProblem::new(sys, WStructure::Star, sigma, alg.eta, k)
}

fn benches(c: &mut Criterion) {
    let example = Problem::from_path(Path::new("examples/spectrum_access.toml")).expect("example");
    let mut g = c.benchmark_group("certify");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    let n5c = cert(&example, CertifyMode::Continuous, 1.0);
    g.bench_function("n5_example_continuous", |b| {
        b.iter(|| best_rate(&n5c, STEPS).expect("solve"))
    });
    // σ_i · 0.05: a certifiable event-mode case
    let n5e = cert(&example, CertifyMode::Event, 0.05);
    g.bench_function("n5_example_event", |b| {
        b.iter(|| best_rate(&n5e, STEPS).expect("solve"))
    });
    let p10 = generated(10, "0.8/d_in");
    let n10c = cert(&p10, CertifyMode::Continuous, 1.0);
    g.bench_function("n10_continuous", |b| {
        b.iter(|| best_rate(&n10c, STEPS).expect("solve"))
    });
    // the configured σ_i = 0.8/d_i are not certifiable here: γ = 0 fails, then the σ search
    let defaults = CertifyOptions::default();
    assert_eq!(defaults.mode, CertifyMode::Event);
    g.bench_function("n10_event_certify", |b| {
        b.iter(|| certify_command(&p10, &defaults).expect("certify"))
    });
    // σ_i = 0.1/d_i are certifiable: the whole rate search runs beside the σ-scale search
    let p10c = generated(10, "0.1/d_in");
    g.bench_function("n10_event_certify_certifiable", |b| {
        b.iter(|| {
            let r = certify_command(&p10c, &defaults).expect("certify");
            assert!(r.verified);
            r
        })
    });
    g.finish();
}

criterion_group!(certify, benches);
criterion_main!(certify);
