//! The validated problem: the types everything downstream may rely on, and the entry points
//! that read a `game.toml` into them.

use super::limits::{self, Limits, Workload};
use super::overrides::Override;
use super::values::SigmaSpec;
use super::ConfigError;
use crate::game::Game;
use crate::network::Digraph;
use serde::Serialize;
use std::path::Path;

/// The trigger law a simulation runs (`simulation.trigger`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum TriggerKind {
    /// (ET_law), the paper's stochastic law.
    Stochastic,
    /// (ET_law) with ξ_i ≡ 1.
    Deterministic,
    /// The static law with a decaying offset (Yu et al. 2022).
    Static,
    /// The dynamic law of Yi et al. (2018) as used by Zhang et al. (2021).
    Dynamic,
    /// Broadcast every `algorithm.periodic.period`.
    Periodic,
    /// Broadcast at every check.
    Continuous,
}

impl TriggerKind {
    pub const ALL: [TriggerKind; 6] = [
        TriggerKind::Stochastic,
        TriggerKind::Deterministic,
        TriggerKind::Static,
        TriggerKind::Dynamic,
        TriggerKind::Periodic,
        TriggerKind::Continuous,
    ];

    pub fn name(self) -> &'static str {
        match self {
            TriggerKind::Stochastic => "stochastic",
            TriggerKind::Deterministic => "deterministic",
            TriggerKind::Static => "static",
            TriggerKind::Dynamic => "dynamic",
            TriggerKind::Periodic => "periodic",
            TriggerKind::Continuous => "continuous",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The Monte Carlo runs the law needs out of `runs` asked for: only the stochastic law draws
    /// random numbers (ξ_i of (ET_law)); every other law gives the same run each time, so it is
    /// run once. The one rule for the simulator, its work check and the memory estimate.
    pub fn runs_needed(self, runs: u64) -> u64 {
        match self {
            TriggerKind::Stochastic => runs.max(1),
            _ => 1,
        }
    }
}

/// How ξ_i(t) ∈ (a, 1) of (ET_law) is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum XiProcess {
    /// i.i.d. uniform on (a, 1), redrawn at every check.
    Uniform,
    /// A stationary Gaussian AR(1) process z_k = ρ z_{k−1} + √(1−ρ²) w_k mapped through the normal
    /// CDF into (a, 1): uniform marginals, lag-one correlation ρ.
    Ar1 { correlation: f64 },
}

/// The static law: broadcast when e_i² > σ_i‖Σ_j a_ij Δ_ij‖² + c0 e^{−η0 t}.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct StaticLaw {
    pub c0: f64,
    pub eta0: f64,
}

/// The dynamic law: χ_i' = −θ_i χ_i + λ_i(σ_i‖Σ_j a_ij Δ_ij‖² − e_i²), broadcast when
/// θ_i(e_i² − σ_i‖Σ_j a_ij Δ_ij‖²) ≥ χ_i.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct DynamicLaw {
    pub theta: Vec<f64>,
    pub lambda: Vec<f64>,
    pub chi0: Vec<f64>,
}

/// The parameters of the algorithm (x_dyn), (y_dyn_et) and of the trigger laws.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Algorithm {
    /// α > 0, step size of (x_dyn).
    pub alpha: f64,
    /// β > 0, step size of (y_dyn_et).
    pub beta: f64,
    /// σ_i > 0 of (eq: rho), resolved per player.
    pub sigma: Vec<f64>,
    /// σ as written in the file.
    pub sigma_spec: SigmaSpec,
    /// η > 0 of (delta).
    pub eta: f64,
    /// κ > 1 of (ET_law).
    pub kappa: f64,
    /// c_i > 0 of (ET_law).
    pub c: Vec<f64>,
    /// a ∈ (0, 1): ξ_i ∈ (a, 1).
    pub a: f64,
    /// δ_i(0) > 0.
    pub delta0: f64,
    pub xi: XiProcess,
    pub static_law: StaticLaw,
    pub dynamic_law: DynamicLaw,
    /// T_p of the periodic law.
    pub period: f64,
}

/// `simulation.horizon` when the file gives none.
pub const DEFAULT_HORIZON: f64 = 35.0;
/// `simulation.step` when the file gives none (the simulator may shorten it, saying so).
pub const DEFAULT_STEP: f64 = 0.0025;
/// `simulation.check_period` when the file gives none (the simulator and `bounds` shorten it to
/// h_max/2 when the sampled theorem needs that, saying so).
pub const DEFAULT_CHECK_PERIOD: f64 = 0.025;

/// `[simulation]`.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Simulation {
    pub x0: Vec<f64>,
    /// Row i is player i's estimate y_i(0) of all players.
    pub y0: Vec<Vec<f64>>,
    pub horizon: f64,
    pub step: f64,
    pub check_period: f64,
    /// `step` and `check_period` were written in the file (else they are the defaults, which the
    /// simulator may shorten to what the sampled theorem needs, saying so).
    pub step_given: bool,
    pub check_period_given: bool,
    pub runs: usize,
    pub seed: u64,
    pub trigger: TriggerKind,
    /// The [`Limits::max_steps`] the file was validated within; the simulator checks it again on
    /// the grid it runs (which it may refine when the file gives no step or check period).
    #[serde(skip)]
    pub max_steps: u64,
}

/// A validated problem: everything downstream may rely on it.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub game: Game,
    pub network: Digraph,
    pub algorithm: Algorithm,
    pub simulation: Option<Simulation>,
}

impl Problem {
    pub fn players(&self) -> usize {
        self.game.players()
    }

    /// Reads and validates a `game.toml` file (within the default [`Limits`] of this machine).
    pub fn from_path(path: &Path) -> Result<Self, ConfigError> {
        Self::from_path_within(path, &Limits::from_system(), &Workload::Problem)
    }

    /// Parses and validates the text of a `game.toml` (within the default [`Limits`]).
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        Self::from_toml_str_within(text, &Limits::from_system(), &Workload::Problem)
    }

    /// Reads and validates a `game.toml` file for `work`: the file's size and then the sizes it
    /// declares are checked against `limits` before anything of size N² is allocated.
    pub fn from_path_within(
        path: &Path,
        limits: &Limits,
        work: &Workload,
    ) -> Result<Self, ConfigError> {
        Self::from_path_with_sets(path, &[], limits, work)
    }

    /// [`Problem::from_path_within`] with the values of `sets` (`--set KEY=VALUE`) replacing
    /// the file's before validation.
    pub fn from_path_with_sets(
        path: &Path,
        sets: &[Override],
        limits: &Limits,
        work: &Workload,
    ) -> Result<Self, ConfigError> {
        let text = read_game_text(path, limits)?;
        Self::from_toml_str_with_sets(&text, sets, limits, work)
    }

    /// Parses and validates the text of a `game.toml` for `work` within `limits`.
    pub fn from_toml_str_within(
        text: &str,
        limits: &Limits,
        work: &Workload,
    ) -> Result<Self, ConfigError> {
        super::validate::problem(text, &[], limits, work)
    }

    /// [`Problem::from_toml_str_within`] with the values of `sets` replacing the file's.
    pub fn from_toml_str_with_sets(
        text: &str,
        sets: &[Override],
        limits: &Limits,
        work: &Workload,
    ) -> Result<Self, ConfigError> {
        super::validate::problem(text, sets, limits, work)
    }
}

/// The text of a game file: refused before reading when parsing it would exceed the memory
/// limit, and when it is not UTF-8.
pub fn read_game_text(path: &Path, limits: &Limits) -> Result<String, ConfigError> {
    let io = |e: std::io::Error| ConfigError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.is_file() {
            let parsing = 32.0 * meta.len() as f64;
            if parsing > limits.max_memory as f64 {
                return Err(ConfigError::TooLarge(format!(
                        "{} is {}: parsing it needs about {}, above the memory limit {} ({}); give --max-memory if the machine has it",
                        path.display(),
                        limits::fmt_bytes(meta.len() as f64),
                        limits::fmt_bytes(parsing),
                        limits::fmt_bytes(limits.max_memory as f64),
                        limits.memory_source
                    )));
            }
        }
    }
    let bytes = std::fs::read(path).map_err(io)?;
    let text = String::from_utf8(bytes).map_err(|e| ConfigError::Syntax {
        line: None,
        message: format!(
            "the file is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ),
    })?;
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::TriggerKind;

    #[test]
    fn only_the_stochastic_law_is_run_more_than_once() {
        for k in TriggerKind::ALL {
            let want = if k == TriggerKind::Stochastic { 7 } else { 1 };
            assert_eq!(k.runs_needed(7), want, "{}", k.name());
            // `runs = 0` still runs the law once
            assert_eq!(k.runs_needed(0), 1, "{}", k.name());
        }
    }
}
