//! (ET_law) with ξ_i ≡ 1, the deterministic baseline of the paper's Remark after
//! (no_trigger_con): γ_i = 1 iff ρ_i > (δ_i/c_i) ln κ.

use super::{delta, rho, CheckInput, Decision, TriggerLaw};
use crate::config::Algorithm;
use rand_chacha::ChaCha8Rng;

#[derive(Debug, Clone)]
pub struct Deterministic {
    kappa: f64,
    c: Vec<f64>,
    sigma: Vec<f64>,
    delta0: f64,
    eta: f64,
}

impl Deterministic {
    pub fn new(alg: &Algorithm) -> Self {
        Self {
            kappa: alg.kappa,
            c: alg.c.clone(),
            sigma: alg.sigma.clone(),
            delta0: alg.delta0,
            eta: alg.eta,
        }
    }
}

impl TriggerLaw for Deterministic {
    fn decide(&mut self, i: usize, input: &CheckInput, _rng: &mut ChaCha8Rng) -> Decision {
        let scale = delta(self.delta0, self.eta, input.t) / self.c[i];
        Decision::fixed(rho(input, self.sigma[i]) > scale * self.kappa.ln())
    }
}
