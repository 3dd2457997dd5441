//! The dynamic event trigger of Yi, Liu, Dimarogonas and Johansson (2018), as used by Zhang et
//! al. (2021): an internal variable
//!
//!   χ_i' = −θ_i χ_i + λ_i (σ_i ‖Σ_j a_ij Δ_ij‖² − e_i²),  χ_i(0) = χ_0 > 0,
//!
//! and γ_i = 1 iff θ_i (e_i² − σ_i ‖Σ_j a_ij Δ_ij‖²) ≥ χ_i.
//!
//! Yi et al. require θ_i > (1 − λ_i)/β_i with their decay rate β_i and λ_i ∈ [0, 1]; here the
//! decay rate is θ_i itself, so the condition reads θ_i² > 1 − λ_i (checked in `config`). They
//! give no numerical values that transfer to this game; the defaults are θ_i = λ_i = 1 and
//! χ_0 = δ_0.
//!
//! χ_i is integrated at every step by the exponential Euler rule with the trapezoidal mean of
//! e_i² over the step (the consensus term is held between events, so exact over the step).

use super::{CheckInput, Decision, TriggerLaw};
use crate::config::Algorithm;
use rand_chacha::ChaCha8Rng;

#[derive(Debug, Clone)]
pub struct Dynamic {
    sigma: Vec<f64>,
    theta: Vec<f64>,
    lambda: Vec<f64>,
    chi: Vec<f64>,
}

impl Dynamic {
    pub fn new(alg: &Algorithm) -> Self {
        Self {
            sigma: alg.sigma.clone(),
            theta: alg.dynamic_law.theta.clone(),
            lambda: alg.dynamic_law.lambda.clone(),
            chi: alg.dynamic_law.chi0.clone(),
        }
    }

    /// χ_i now.
    pub fn chi(&self, i: usize) -> f64 {
        self.chi[i]
    }
}

impl TriggerLaw for Dynamic {
    fn needs_step_state(&self) -> bool {
        true
    }

    fn advance(&mut self, i: usize, dt: f64, e2_start: f64, e2_end: f64, consensus2: f64) {
        let theta = self.theta[i];
        let drive = self.lambda[i] * (self.sigma[i] * consensus2 - 0.5 * (e2_start + e2_end));
        let decay = (-theta * dt).exp();
        // χ(t + dt) = e^{−θ dt} χ(t) + (1 − e^{−θ dt}) drive / θ
        self.chi[i] = decay * self.chi[i] + (1.0 - decay) * drive / theta;
    }

    fn decide(&mut self, i: usize, input: &CheckInput, _rng: &mut ChaCha8Rng) -> Decision {
        let excess = input.e2 - self.sigma[i] * input.consensus2;
        Decision::fixed(self.theta[i] * excess >= self.chi[i])
    }
}
