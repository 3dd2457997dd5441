//! The trigger laws, one file per law behind [`TriggerLaw`]; a new law is one new file and one
//! arm in [`law_for`].
//!
//! Every law sees, at a check instant t and for player i, the event error
//! e_i² = e_{x_i}² + ‖e_{y_i}‖² of (e_x), (e_y) and the consensus term ‖Σ_j a_ij Δ_ij‖² of
//! (consensus_e), and decides whether i broadcasts (γ_i(t) = 1).

mod continuous;
mod deterministic;
mod dynamic;
mod periodic;
mod static_law;
mod stochastic;

pub use continuous::Continuous;
pub use deterministic::Deterministic;
pub use dynamic::Dynamic;
pub use periodic::Periodic;
pub use static_law::Static;
pub use stochastic::{Stochastic, XiSampler};

use crate::config::{Algorithm, TriggerKind};
use rand_chacha::ChaCha8Rng;

/// What a law sees of player i at a check.
#[derive(Debug, Clone, Copy)]
pub struct CheckInput {
    /// The check instant t.
    pub t: f64,
    /// e_{x_i}(t)² + ‖e_{y_i}(t)‖², (e_x) and (e_y).
    pub e2: f64,
    /// ‖Σ_j a_ij Δ_ij(t)‖², (consensus_e).
    pub consensus2: f64,
    /// t − t_k^i, the time since i last broadcast.
    pub since_broadcast: f64,
}

/// A law's decision for one player at one check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// γ_i(t) = 1.
    pub broadcast: bool,
    /// The random ξ_i(t) decided it: the same state with another ξ ∈ (a, 1) could have given the
    /// other decision (only the stochastic law sets this).
    pub xi_decisive: bool,
    /// c_i ρ_i/δ_i when ρ_i > 0 and δ_i > 0 (the stochastic law only): ξ decides exactly when it
    /// lies in (ln κ, ln(κ/a)).
    pub scaled_rho: Option<f64>,
}

impl Decision {
    pub fn fixed(broadcast: bool) -> Self {
        Self {
            broadcast,
            xi_decisive: false,
            scaled_rho: None,
        }
    }
}

/// A triggering law.
pub trait TriggerLaw: Send {
    /// Whether [`TriggerLaw::advance`] must be called at every integration step (the law has an
    /// internal state driven by e_i²).
    fn needs_step_state(&self) -> bool {
        false
    }

    /// Advances the law's internal state of player i over `dt` with the event error e_i² at the
    /// start and end of the step and the (held) consensus term.
    fn advance(&mut self, _i: usize, _dt: f64, _e2_start: f64, _e2_end: f64, _consensus2: f64) {}

    /// γ_i(t) at a check.
    fn decide(&mut self, i: usize, input: &CheckInput, rng: &mut ChaCha8Rng) -> Decision;
}

/// The law `kind` with the parameters of `algorithm`.
pub fn law_for(kind: TriggerKind, algorithm: &Algorithm, players: usize) -> Box<dyn TriggerLaw> {
    match kind {
        TriggerKind::Stochastic => Box::new(Stochastic::new(algorithm, players)),
        TriggerKind::Deterministic => Box::new(Deterministic::new(algorithm)),
        TriggerKind::Static => Box::new(Static::new(algorithm)),
        TriggerKind::Dynamic => Box::new(Dynamic::new(algorithm)),
        TriggerKind::Periodic => Box::new(Periodic::new(algorithm.period)),
        TriggerKind::Continuous => Box::new(Continuous),
    }
}

/// ρ_i(t) = e_i² − σ_i ‖Σ_j a_ij Δ_ij‖², (eq: rho).
pub fn rho(input: &CheckInput, sigma_i: f64) -> f64 {
    input.e2 - sigma_i * input.consensus2
}

/// δ_i(t) = δ_0 e^{−ηt}, the exact solution of (delta).
pub fn delta(delta0: f64, eta: f64, t: f64) -> f64 {
    delta0 * (-eta * t).exp()
}
