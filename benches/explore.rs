//! `tune` and `robust --failures 1` on `examples/spectrum_access.toml` (targets: each under
//! 60 s in release). `tune` twice: on the example as shipped (checks every 0.025, which the
//! theorem certifies nowhere, so the search ends without audits) and checked every 2e-5 over a
//! horizon of 0.05 (certified points, each audited and simulated with 4 runs); and, in a build
//! with `--features sdp`, `tune_example_auto`: the command as a user runs it
//! (`nse-check tune examples/spectrum_access.toml`: `--certificate auto`, 4 runs), where the LMI
//! certifies points at the file's check period.

use criterion::{criterion_group, criterion_main, Criterion};
use nse_check::audit::explore::robust::{robust, RobustOptions};
use nse_check::audit::explore::tune::{tune, CertificateChoice, TuneOptions};
use nse_check::audit::explore::AssessOptions;
use nse_check::config::overrides::Override;
use nse_check::config::{Limits, Problem, Workload};
use std::hint::black_box;

const EXAMPLE: &str = "examples/spectrum_access.toml";

fn setup(sets: &[&str]) -> (String, Vec<Override>, Problem, Limits) {
    let text = std::fs::read_to_string(EXAMPLE).expect("the example");
    let sets: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    let limits = Limits::from_system();
    let p = Problem::from_toml_str_with_sets(&text, &sets, &limits, &Workload::Bounds)
        .expect("a valid game file");
    (text, sets, p, limits)
}

fn explore(c: &mut Criterion) {
    let mut g = c.benchmark_group("explore");
    g.sample_size(10);
    for (name, sets) in [
        ("tune_example", vec![]),
        (
            "tune_example_checks_2e-5",
            vec![
                "simulation.check_period=0.00002",
                "simulation.step=0.00002",
                "simulation.horizon=0.05",
            ],
        ),
    ] {
        let (text, sets, p, limits) = setup(&sets);
        let options = TuneOptions {
            min_rate: None,
            certificate: CertificateChoice::Theorem,
            runs: 4,
            limits,
        };
        g.bench_function(name, |b| {
            b.iter(|| black_box(tune(&text, &sets, &p, &options).unwrap()))
        });
    }
    if cfg!(feature = "sdp") {
        let (text, sets, p, limits) = setup(&[]);
        let options = TuneOptions {
            min_rate: None,
            certificate: CertificateChoice::for_this_build(),
            runs: 4,
            limits,
        };
        g.bench_function("tune_example_auto", |b| {
            b.iter(|| {
                let r = tune(&text, &sets, &p, &options).unwrap();
                assert!(r.certified);
                black_box(r)
            })
        });
    }
    let (text, sets, p, limits) = setup(&[]);
    let options = RobustOptions {
        failures: 1,
        random: 0,
        family: None,
        seed: 1,
        assess: AssessOptions {
            simulate: true,
            runs: None,
            limits,
        },
    };
    g.bench_function("robust_example_failures_1", |b| {
        b.iter(|| black_box(robust(&text, &sets, &p, &options).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, explore);
criterion_main!(benches);
