//! The continuous reference: every player broadcasts at every check (the limit of continuous
//! communication as check_period → step).

use super::{CheckInput, Decision, TriggerLaw};
use rand_chacha::ChaCha8Rng;

#[derive(Debug, Clone, Copy)]
pub struct Continuous;

impl TriggerLaw for Continuous {
    fn decide(&mut self, _i: usize, _input: &CheckInput, _rng: &mut ChaCha8Rng) -> Decision {
        Decision::fixed(true)
    }
}
