//! The periodic reference: every player broadcasts every T_p (`algorithm.periodic.period`),
//! at the first check at or after T_p since its last broadcast.

use super::{CheckInput, Decision, TriggerLaw};
use rand_chacha::ChaCha8Rng;

#[derive(Debug, Clone)]
pub struct Periodic {
    period: f64,
}

impl Periodic {
    pub fn new(period: f64) -> Self {
        Self { period }
    }
}

impl TriggerLaw for Periodic {
    fn decide(&mut self, _i: usize, input: &CheckInput, _rng: &mut ChaCha8Rng) -> Decision {
        // a relative slack absorbs the rounding of k·check_period
        Decision::fixed(input.since_broadcast >= self.period * (1.0 - 1e-9))
    }
}
