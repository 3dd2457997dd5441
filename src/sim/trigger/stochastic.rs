//! (ET_law), the paper's stochastic law: γ_i(t) = 1 iff ξ_i(t) > κ exp(−c_i ρ_i(t)/δ_i(t)).
//!
//! Evaluated in the equivalent form of (no_trigger_con): γ_i = 1 iff
//! ρ_i > (δ_i/c_i)(ln κ − ln ξ_i), which neither overflows nor divides by δ_i when δ_i(t)
//! underflows to 0 (then the law is ρ_i > 0).
//!
//! Since ξ_i ∈ (a, 1), ln κ − ln ξ_i ∈ (ln κ, ln(κ/a)): the randomness decides only when
//! ρ_i ∈ ((δ_i/c_i) ln κ, (δ_i/c_i) ln(κ/a)); below the player never fires, above it always
//! does. That window has width (δ_i(t)/c_i) ln(1/a) and shrinks like e^{−ηt}.

use super::{delta, rho, CheckInput, Decision, TriggerLaw};
use crate::config::{Algorithm, XiProcess};
use rand::RngCore;
use rand_chacha::ChaCha8Rng;

/// A uniform draw on the open interval (0, 1): 53 random bits, centred in their cell.
pub fn open_unit(rng: &mut ChaCha8Rng) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal draw (Box–Muller, one of the pair).
fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = open_unit(rng);
    let u2 = open_unit(rng);
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// erfc(x), with fractional error below 1.2·10⁻⁷ everywhere (Numerical Recipes' Chebyshev fit);
/// only the monotone map of an AR(1) process into (a, 1) uses it.
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

/// Φ(z), the standard normal CDF.
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * erfc(-z / std::f64::consts::SQRT_2)
}

/// The process ξ_i(t) ∈ (a, 1) of (ET_law), one state per player.
#[derive(Debug, Clone)]
pub struct XiSampler {
    process: XiProcess,
    a: f64,
    /// AR(1) states z_i (None before the first draw).
    z: Vec<Option<f64>>,
}

impl XiSampler {
    pub fn new(process: XiProcess, a: f64, players: usize) -> Self {
        Self {
            process,
            a,
            z: vec![None; players],
        }
    }

    /// ξ_i at the next check: uniform on (a, 1), or a + (1 − a) Φ(z_i) with the stationary AR(1)
    /// z_i ← ρ z_i + √(1 − ρ²) w, w ~ N(0, 1), z_i(first) ~ N(0, 1) (uniform marginals).
    pub fn draw(&mut self, i: usize, rng: &mut ChaCha8Rng) -> f64 {
        let u = match self.process {
            XiProcess::Uniform => open_unit(rng),
            XiProcess::Ar1 { correlation } => {
                let w = standard_normal(rng);
                let z = match self.z[i] {
                    None => w,
                    Some(z) => correlation * z + (1.0 - correlation * correlation).sqrt() * w,
                };
                self.z[i] = Some(z);
                // keep ξ strictly inside (a, 1) even where Φ rounds to 0 or 1
                normal_cdf(z).clamp(f64::EPSILON, 1.0 - f64::EPSILON)
            }
        };
        self.a + (1.0 - self.a) * u
    }
}

/// (ET_law).
#[derive(Debug, Clone)]
pub struct Stochastic {
    kappa: f64,
    a: f64,
    c: Vec<f64>,
    sigma: Vec<f64>,
    delta0: f64,
    eta: f64,
    xi: XiSampler,
}

impl Stochastic {
    pub fn new(alg: &Algorithm, players: usize) -> Self {
        Self {
            kappa: alg.kappa,
            a: alg.a,
            c: alg.c.clone(),
            sigma: alg.sigma.clone(),
            delta0: alg.delta0,
            eta: alg.eta,
            xi: XiSampler::new(alg.xi, alg.a, players),
        }
    }
}

impl TriggerLaw for Stochastic {
    fn decide(&mut self, i: usize, input: &CheckInput, rng: &mut ChaCha8Rng) -> Decision {
        // ξ_i is redrawn at every check, whatever the state, so the stream stays aligned
        let xi = self.xi.draw(i, rng);
        let r = rho(input, self.sigma[i]);
        let scale = delta(self.delta0, self.eta, input.t) / self.c[i];
        let low = scale * self.kappa.ln();
        let high = scale * (self.kappa / self.a).ln();
        Decision {
            broadcast: r > scale * (self.kappa.ln() - xi.ln()),
            xi_decisive: r > low && r < high,
            scaled_rho: (r > 0.0 && scale > 0.0).then(|| r / scale),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn normal_cdf_by_hand() {
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-7);
        assert!((normal_cdf(1.0) - 0.841_344_746).abs() < 1e-7);
        assert!((normal_cdf(-1.959_963_985) - 0.025).abs() < 1e-7);
    }

    #[test]
    fn xi_stays_in_the_open_interval_with_the_right_mean() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for process in [XiProcess::Uniform, XiProcess::Ar1 { correlation: 0.9 }] {
            let mut s = XiSampler::new(process, 0.05, 1);
            let n = 200_000;
            let mut sum = 0.0;
            for _ in 0..n {
                let x = s.draw(0, &mut rng);
                assert!(x > 0.05 && x < 1.0);
                sum += x;
            }
            // E ξ = (a + 1)/2 = 0.525 for uniform marginals; AR(1) with ρ = 0.9 has an
            // effective sample size n(1 − ρ)/(1 + ρ) ≈ 10⁴, so a 5σ band is ≈ 0.014
            let mean = sum / n as f64;
            assert!((mean - 0.525).abs() < 0.015, "{process:?}: {mean}");
        }
    }
}
