//! The static law the paper compares against (after Yu et al. 2022): γ_i = 1 iff
//! e_i² > σ_i ‖Σ_j a_ij Δ_ij‖² + c_0 e^{−η_0 t}.
//!
//! The paper gives no c_0, η_0; the defaults (`algorithm.static`) are c_0 = δ_0 and η_0 = η, so
//! the static law has the same decaying offset as the deterministic law up to the factor
//! ln κ / c_i, and only the rule differs.

use super::{CheckInput, Decision, TriggerLaw};
use crate::config::Algorithm;
use rand_chacha::ChaCha8Rng;

#[derive(Debug, Clone)]
pub struct Static {
    sigma: Vec<f64>,
    c0: f64,
    eta0: f64,
}

impl Static {
    pub fn new(alg: &Algorithm) -> Self {
        Self {
            sigma: alg.sigma.clone(),
            c0: alg.static_law.c0,
            eta0: alg.static_law.eta0,
        }
    }
}

impl TriggerLaw for Static {
    fn decide(&mut self, i: usize, input: &CheckInput, _rng: &mut ChaCha8Rng) -> Decision {
        let offset = self.c0 * (-self.eta0 * input.t).exp();
        Decision::fixed(input.e2 > self.sigma[i] * input.consensus2 + offset)
    }
}
