//! One pipeline per command: plain data in (a validated [`crate::config::Problem`] and the
//! command's options), one report type out. The report is the same whether printed as text or
//! serialised as JSON ([`crate::report`]). This is the only module that uses several engines.

pub mod bounds;
pub mod certify;
pub mod explore;
pub mod ne;
pub mod simulate;
pub mod suggest;

pub use bounds::{bounds, BoundsOptions, BoundsReport};
pub use certify::{certify, CertifyOptions, CertifyReport};
pub use ne::{ne, NeOptions, NeReport};
pub use simulate::{
    compare, prerequisites, run_compare, run_simulate, simulate, theorems, CompareOptions,
    CompareReport, SimReport, SimulateOptions,
};

use crate::config::Problem;
use crate::theorem::TheoremInputs;

/// Theorem 1's inputs at the problem's parameters, from Lemma 1's pair and the game constants
/// (the way `nse-check bounds` builds them).
pub fn theorem_inputs(
    problem: &Problem,
    lyapunov: &crate::lyapunov::LyapunovSummary,
    game: &crate::game::GameConstants,
) -> TheoremInputs {
    let alg = &problem.algorithm;
    TheoremInputs::assemble(
        lyapunov,
        game,
        problem.network.laplacian_norm(),
        &crate::theorem::Parameters {
            players: problem.players(),
            alpha: alg.alpha,
            beta: alg.beta,
            sigma: &alg.sigma,
            eta: alg.eta,
            kappa: alg.kappa,
            a: alg.a,
            c: &alg.c,
        },
    )
}

/// Lemma 1's failure on `problem`, with its likely cause in the input when there is one: the
/// weights of the digraph (and the pinning gain a) span a range whose small eigenvalues of
/// H_j = L + diag(a_·j) double precision cannot resolve beside the large ones (relative
/// spacing 2.2e-16: past a ratio of about 1e12 the smallest eigenvalue has no correct digit).
pub fn lemma1_failed(problem: &Problem, e: crate::lyapunov::LyapunovError) -> crate::Error {
    let g = &problem.network;
    let n = g.players();
    let mut largest = (0.0f64, 0, 0);
    let mut smallest = f64::INFINITY;
    for i in 0..n {
        for j in 0..n {
            let w = g.weight(i, j);
            if w > largest.0 {
                largest = (w, i, j);
            }
            if w > 0.0 {
                smallest = smallest.min(w);
            }
        }
    }
    let floor = smallest.min(problem.algorithm.a);
    let ratio = largest.0 / floor;
    if ratio > 1e12 {
        let (w, i, j) = largest;
        crate::Error::Argument(format!(
            "graph: the weight a_{}{} = {w:.3e} (player {} hears player {}) is {ratio:.1e} times the smallest of the weights and algorithm.a ({floor:.3e}); past about 1e12 double precision cannot resolve Lemma 1's H_j = L + diag(a): rescale the weights ({e})",
            i + 1,
            j + 1,
            i + 1,
            j + 1
        ))
    } else {
        e.into()
    }
}
