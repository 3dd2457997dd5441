//! `bounds` on random strongly connected digraphs and random linear-quadratic games,
//! N = 10, 50, 100, 200 in group `bounds` and N = 500 in its own group `bounds_large` (issue #11:
//! N = 200 under 2 s, N = 500 under 90 s in release). Criterion takes at least 10 samples, so
//! `bounds_large` runs the N = 500 audit at least 11 times; filter it out with `-- bounds/`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::{DMatrix, DVector};
use nse_check::audit::{bounds, BoundsOptions};
use nse_check::config::Problem;
use nse_check::game::{CostModel, Game, LinearQuadratic};
use nse_check::network::Digraph;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod support;

/// The algorithm's parameters (the trigger laws' own parameters take their defaults).
const ALGORITHM: &str = "[algorithm]
alpha = 0.01
beta = 10.0
sigma = 0.01
eta = 1.0
kappa = 1.1
c = 1.0
a = 0.5
delta0 = 1.0
";

/// A ring through every node plus each other edge with probability 3/N (average in-degree ≈ 4),
/// written as a game file and validated.
fn random_problem(n: usize, seed: u64) -> Problem {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n {
        a[((i + 1) % n, i)] = 1.0;
    }
    let p = (3.0 / n as f64).min(1.0);
    for i in 0..n {
        for j in 0..n {
            if i != j && a[(i, j)] == 0.0 && r.random_bool(p) {
                a[(i, j)] = r.random_range(0.5..1.5);
            }
        }
    }
    let g = DMatrix::from_fn(n, n, |_, _| r.random_range(-1.0..1.0));
    let m = &g * g.transpose() / n as f64 + DMatrix::identity(n, n);
    let b = DVector::from_fn(n, |_, _| r.random_range(-1.0..1.0));
    let game = Game {
        lower: DVector::from_element(n, -10.0),
        upper: DVector::from_element(n, 10.0),
        cost: CostModel::LinearQuadratic(LinearQuadratic {
            matrix: m,
            offset: b,
        }),
    };
    let network = Digraph::from_adjacency(a).expect("valid digraph");
    support::problem(&support::lq_game_file(&game, &network, ALGORITHM))
}

fn bench_bounds(c: &mut Criterion) {
    let mut group = c.benchmark_group("bounds");
    group.sample_size(10);
    for n in [10usize, 50, 100, 200] {
        let problem = random_problem(n, n as u64);
        group.bench_with_input(BenchmarkId::from_parameter(n), &problem, |bch, p| {
            bch.iter(|| bounds(p, &BoundsOptions::default()).expect("bounds runs"))
        });
    }
    group.finish();
}

fn bench_bounds_large(c: &mut Criterion) {
    let mut group = c.benchmark_group("bounds_large");
    group.sample_size(10);
    group.measurement_time(std::time::Duration::from_secs(30));
    let n = 500usize;
    let problem = random_problem(n, n as u64);
    group.bench_with_input(BenchmarkId::from_parameter(n), &problem, |bch, p| {
        bch.iter(|| bounds(p, &BoundsOptions::default()).expect("bounds runs"))
    });
    group.finish();
}

criterion_group!(benches, bench_bounds, bench_bounds_large);
criterion_main!(benches);
