//! `nse-check certify` timings (bars: N = 5 under 5 s, N = 10 under 60 s).
//! Run: `cargo bench --features sdp --bench certify`.
//!
//! `n5_*` and `n10_continuous`: one iteration is the rate certificate of one configuration
//! (`best_rate`: γ = 0, then k-section to the resolution of `STEPS` halvings, two SDP solves per
//! round, every candidate verified a posteriori; no σ-scale search, no grid).
//! `n5_example_event_monitored`: the same for the continuous-monitoring event LMI of
//! proofs/certify.md §2 (a library reference; the command line no longer reports it).
//! `n5_example_event_sampled`: the event law checked every 0.025 (§8, σ_i · 0.05, one clock
//! segment), the rate certificate alone.
//! `n5_example_periodic_certify`: the whole `nse-check certify --mode periodic` on the example
//! (rate at h = 0.025 and the h_max search, then the comparison; the bar is 20 s).
//! `n10_event_certify*` (only with `NSE_BENCH_N10_EVENT=1`): one iteration is the whole default
//! `nse-check certify <file>` in event mode (the rate, σ-scale and h_max searches sharing each
//! round's two solves, then the comparison); `auto` takes the block certificate of the event law
//! there (proofs/certify.md §11, N ≥ 10). `n10_event_certify` with σ_i = 0.8/d_i,
//! `n10_event_certify_certifiable` with σ_i = 0.1/d_i (certifiable with continuous monitoring;
//! as run, checks every 0.025, the star LMI gives s_max = 0.956, h_max = 0.0239, and the block
//! certificate nothing). `n10_event_certify_star*` (only with `NSE_BENCH_N10_EVENT_STAR=1`:
//! ~10–16 min per iteration, §8.7): the same with `--structure star`.

use criterion::{criterion_group, criterion_main, Criterion};
use nse_check::audit::certify::{certify as certify_command, CertifyOptions};
use nse_check::certify::lmi::{EventData, LqSystem, WStructure};
use nse_check::certify::sampled::SampledLaw;
use nse_check::certify::{best_rate, CertProblem, CertifyMode};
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

/// N players for the block certificate (proofs/certify.md §9): M_ii = 1 + (i mod 3)/4, M_ij =
/// M_ji = 0.3 sin(10(i + j))/√N, the ring and chords of [`generated`], α = 0.14, β = 50.
fn block_game(n: usize) -> Problem {
    let m: Vec<String> = (0..n)
        .map(|i| {
            let row: Vec<String> = (0..n)
                .map(|j| {
                    let v = if i == j {
                        1.0 + 0.25 * (i % 3) as f64
                    } else {
                        0.3 * ((10 * (i + j)) as f64).sin() / (n as f64).sqrt()
                    };
                    format!("{v}")
                })
                .collect();
            format!("[{}]", row.join(", "))
        })
        .collect();
    let b: Vec<String> = (0..n).map(|i| format!("{}", (i as f64).cos())).collect();
    let mut edges: Vec<String> = (0..n)
        .map(|i| format!("[{}, {}]", i + 1, (i + 1) % n + 1))
        .collect();
    for i in (0..n).step_by(2) {
        edges.push(format!("[{}, {}]", (i + 2) % n + 1, i + 1));
    }
    let text = format!(
        "[game]\nlower = -10.0\nupper = 10.0\n[game.cost]\nmodel = \"linear_quadratic\"\nmatrix = [{}]\noffset = [{}]\n[graph]\nedges = [{}]\n[algorithm]\nalpha = 0.14\nbeta = 50.0\nsigma = 0.01\neta = 1.0\nkappa = 1.1\nc = 1.0\na = 0.1\n",
        m.join(", "),
        b.join(", "),
        edges.join(", "),
    );
    Problem::from_toml_str(&text).expect("generated game is valid")
}

fn cert(p: &Problem, mode: CertifyMode, sigma_scale: f64) -> CertProblem {
    cert_with(p, mode, sigma_scale, WStructure::Star)
}

fn cert_with(
    p: &Problem,
    mode: CertifyMode,
    sigma_scale: f64,
    structure: WStructure,
) -> CertProblem {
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
    CertProblem::new(sys, structure, sigma, alg.eta, k)
}

fn benches(c: &mut Criterion) {
    let example = Problem::from_path(Path::new("examples/spectrum_access.toml")).expect("example");
    let mut g = c.benchmark_group("certify");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    let n5c = cert(&example, CertifyMode::Continuous, 1.0);
    g.bench_function("n5_example_continuous", |b| {
        b.iter(|| best_rate(&n5c, STEPS).expect("solve"))
    });
    // σ_i · 0.05: a certifiable event-mode case, continuous monitoring (§2)
    let n5e = cert(&example, CertifyMode::Event, 0.05);
    g.bench_function("n5_example_event_monitored", |b| {
        b.iter(|| best_rate(&n5e, STEPS).expect("solve"))
    });
    // the same σ_i · 0.05, the trigger checked every 0.025 (§8), one clock segment
    let n5s = {
        let (m, _) = example.game.cost.affine().expect("LQ");
        let alg = &example.algorithm;
        let sys = LqSystem::new(m, &example.network, alg.alpha, alg.beta);
        let sigma = alg.sigma.iter().map(|s| s * 0.05).collect();
        let k = vec![(alg.kappa.ln() - alg.a.ln()) / alg.c[0]; alg.c.len()];
        CertProblem::sampled_with_segments(
            sys,
            WStructure::Star,
            0.025,
            SampledLaw::Event(EventData { sigma }),
            alg.eta,
            k,
            1,
        )
    };
    g.bench_function("n5_example_event_sampled", |b| {
        b.iter(|| {
            let r = best_rate(&n5s, STEPS).expect("solve");
            assert!(r.rate.is_some());
            r
        })
    });
    let periodic = CertifyOptions {
        mode: CertifyMode::Periodic,
        ..Default::default()
    };
    g.bench_function("n5_example_periodic_certify", |b| {
        b.iter(|| {
            let r = certify_command(&example, &periodic).expect("certify");
            assert!(r.sampled.as_ref().and_then(|s| s.h_max).is_some());
            r
        })
    });
    let p10 = generated(10, "0.8/d_in");
    let n10c = cert(&p10, CertifyMode::Continuous, 1.0);
    g.bench_function("n10_continuous", |b| {
        b.iter(|| best_rate(&n10c, STEPS).expect("solve"))
    });
    // the block certificate (§9): N = 10 and 20 (the star LMI at N = 20: 380 s, 8.4 GB)
    for n in [10, 20] {
        let blk = cert_with(
            &block_game(n),
            CertifyMode::Continuous,
            1.0,
            WStructure::Block,
        );
        g.bench_function(format!("n{n}_continuous_block"), |b| {
            b.iter(|| {
                let r = best_rate(&blk, STEPS).expect("solve");
                assert!(r.rate.is_some(), "N = {n}: not certified");
                r
            })
        });
    }
    if std::env::var_os("NSE_BENCH_N10_EVENT").is_none() {
        g.finish();
        return;
    }
    // the configured σ_i = 0.8/d_i are not certifiable here: γ = 0 fails, then the σ search
    let defaults = CertifyOptions::default();
    assert_eq!(defaults.mode, CertifyMode::Event);
    g.bench_function("n10_event_certify", |b| {
        b.iter(|| certify_command(&p10, &defaults).expect("certify"))
    });
    // σ_i = 0.1/d_i are certifiable: the whole rate search runs beside the σ-scale search
    let p10c = generated(10, "0.1/d_in");
    g.bench_function("n10_event_certify_certifiable", |b| {
        b.iter(|| certify_command(&p10c, &defaults).expect("certify"))
    });
    if std::env::var_os("NSE_BENCH_N10_EVENT_STAR").is_some() {
        let star = CertifyOptions {
            structure: WStructure::Star,
            ..CertifyOptions::default()
        };
        g.bench_function("n10_event_certify_star", |b| {
            b.iter(|| certify_command(&p10, &star).expect("certify"))
        });
        g.bench_function("n10_event_certify_star_certifiable", |b| {
            b.iter(|| certify_command(&p10c, &star).expect("certify"))
        });
    }
    g.finish();
}

criterion_group!(certify, benches);
criterion_main!(certify);
