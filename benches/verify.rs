//! The a-posteriori check of `certify` on its own (proofs/certify.md §4): the shifted Cholesky
//! test [`is_positive_definite`] and the floating-point λ_min it aims its margin with, at the
//! sizes of −Φ_γ in continuous mode (N² + 2N: 440 at 20 players, 2600 at 50). No solver: the
//! matrix is a fixed SPD matrix (a Gram matrix plus a spread diagonal) of that size.
//! Run: `cargo bench --bench verify`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::DMatrix;
use nse_check::certify::verify::{is_positive_definite, lambda_min};
use std::time::Duration;

/// XXᵀ/n + diag(10⁻³ i): positive definite, condition number ~10³·n.
fn spd(n: usize) -> DMatrix<f64> {
    let x = DMatrix::<f64>::from_fn(n, n, |i, j| {
        (((i * 7919 + j * 104_729) % 1000) as f64) / 1000.0 - 0.5
    });
    let mut a = &x * x.transpose() / n as f64;
    for i in 0..n {
        a[(i, i)] += 1e-3 * i as f64;
    }
    a
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("verify");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    for n in [440, 2600] {
        let a = spd(n);
        g.bench_with_input(BenchmarkId::new("cholesky", n), &a, |b, a| {
            b.iter(|| assert!(is_positive_definite(a, 0.0, 0.0).passed))
        });
        g.bench_with_input(BenchmarkId::new("lambda_min", n), &a, |b, a| {
            b.iter(|| assert!(lambda_min(a) > 0.0))
        });
    }
    g.finish();
}

criterion_group!(verify, benches);
criterion_main!(verify);
