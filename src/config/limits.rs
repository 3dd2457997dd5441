//! Sizes before allocation: what a command will allocate and how many integration steps it will
//! take, estimated from N, the edges, `runs`, `horizon`, `step` and `check_period` alone, and
//! checked against [`Limits`] before anything of size N² is built.
//!
//! The estimates follow what the code holds at its peak (8 bytes per number):
//! - every command: A (N²), y(0) (N², with `[simulation]`), M (N², linear-quadratic), and the
//!   parsed file (about 32 bytes per byte of text);
//! - `bounds`: the blocks P_j of Lemma 1 for both P strategies, 2·N·N² numbers, plus the
//!   temporaries of the blocks being solved (16 N² per thread) and the equilibrium solve (32 N²);
//! - `ne`: the equilibrium solve (32 N²);
//! - `simulate`, `compare`: the equilibrium, the blocks P_j of the Lyapunov function V
//!   (2·N·N² at the peak: Theorem 1's and the simulator's), the state of the runs in flight
//!   (8 N² per thread); with `--out`, x(t), y(t) of run 0 at every check and its CSV text
//!   (32 bytes per number). The per-run statistics (runs × checks) are not counted: the Monte
//!   Carlo is to stream them in O(N²); the step limit bounds them meanwhile;
//! - `certify`: the blocks H_j (N·N²), the index of the free entries of W ((N + N²)²), the
//!   verification's matrices of the LMI of size d (6 d²), and a lower bound of Clarabel's KKT
//!   system: for each PSD cone of size c after the chordal decomposition (the cliques of the
//!   structure's sparsity, proofs/certify.md §3, §8.5, §9; Clarabel's clique merging only makes
//!   cones larger), the dense t × t Nesterov–Todd scaling block, t = c(c + 1)/2, in the KKT
//!   matrix and the same columns of its LDLᵀ factor, 8 t² bytes, times the solves that run at
//!   once (two probes per round). The real use is higher (8.4 GB against this bound's 1.3 GB
//!   for the star LMI at N = 20 in continuous mode): the [`guard`] stops a run that passes the
//!   limit while it runs.
//!
//! Work: a simulation takes (runs of each random law, one run of a law without randomness) ×
//! checks × steps per check integration steps, refused above [`Limits::max_steps`].

use super::TriggerKind;

pub mod guard;

/// What a command may use.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Bytes a command may plan to allocate.
    pub max_memory: u64,
    /// Where `max_memory` comes from, for messages (`half the physical memory`, `--max-memory`).
    pub memory_source: String,
    /// Integration steps a simulation may take, over all runs and laws.
    pub max_steps: u64,
}

/// The default [`Limits::max_steps`]: about six minutes of the example (N = 5) on two cores.
pub const DEFAULT_MAX_STEPS: u64 = 1_000_000_000;

/// The memory limit when the physical memory cannot be read: 2 GiB.
pub const FALLBACK_MAX_MEMORY: u64 = 2 << 30;

/// The largest `--threads`.
pub const MAX_THREADS: usize = 1024;

impl Limits {
    /// Half the physical memory (the smaller of /proc/meminfo's MemTotal and the cgroup's
    /// memory.max), or 2 GiB when neither can be read; [`DEFAULT_MAX_STEPS`] steps.
    pub fn from_system() -> Self {
        let (max_memory, memory_source) = match physical_memory() {
            Some(bytes) => (bytes / 2, "half the physical memory".to_string()),
            None => (
                FALLBACK_MAX_MEMORY,
                "the default when the physical memory cannot be read".to_string(),
            ),
        };
        Self {
            max_memory,
            memory_source,
            max_steps: DEFAULT_MAX_STEPS,
        }
    }
}

impl Default for Limits {
    fn default() -> Self {
        Self::from_system()
    }
}

/// Bytes of physical memory this process may use: MemTotal of /proc/meminfo, lowered to the
/// cgroup v2 limit when there is one.
pub fn physical_memory() -> Option<u64> {
    let total = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| meminfo_total(&text));
    let cgroup = std::fs::read_to_string("/sys/fs/cgroup/memory.max")
        .ok()
        .and_then(|t| t.trim().parse::<u64>().ok());
    match (total, cgroup) {
        (Some(t), Some(c)) => Some(t.min(c)),
        (t, c) => t.or(c),
    }
}

/// MemTotal (bytes) of the text of /proc/meminfo.
pub fn meminfo_total(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let mut parts = line["MemTotal:".len()..].split_whitespace();
    let value: u64 = parts.next()?.parse().ok()?;
    let unit = match parts.next() {
        None => 1,
        Some(u) if u.eq_ignore_ascii_case("kb") => 1024,
        Some(_) => return None,
    };
    value.checked_mul(unit).filter(|&b| b > 0)
}

/// Parses a size: a number of bytes with an optional unit K, M, G or T (powers of 1024, an
/// optional `B` or `iB` after it): `8G`, `512MiB`, `1.5G`, `100000000`.
pub fn parse_size(text: &str) -> Result<u64, String> {
    let bad = || {
        format!(
            "{text:?} is not a size: give bytes with an optional unit K, M, G or T (powers of 1024), e.g. 8G"
        )
    };
    let t = text.trim();
    let upper = t.to_ascii_uppercase();
    let body = upper
        .strip_suffix("IB")
        .or_else(|| upper.strip_suffix('B'))
        .unwrap_or(&upper);
    let (number, scale) = match body.chars().last() {
        Some('K') => (&body[..body.len() - 1], 1u64 << 10),
        Some('M') => (&body[..body.len() - 1], 1 << 20),
        Some('G') => (&body[..body.len() - 1], 1 << 30),
        Some('T') => (&body[..body.len() - 1], 1 << 40),
        _ => (body, 1),
    };
    let value: f64 = number.trim().parse().map_err(|_| bad())?;
    if !value.is_finite() || value <= 0.0 {
        return Err(format!("{text:?} must be a size > 0, e.g. 8G"));
    }
    let bytes = value * scale as f64;
    if bytes >= u64::MAX as f64 {
        return Err(format!("{text:?} is more bytes than a 64-bit count holds"));
    }
    Ok(bytes as u64)
}

/// A byte count for messages: `96.3 GiB`.
pub fn fmt_bytes(bytes: f64) -> String {
    const UNITS: [&str; 6] = ["bytes", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut value = bytes;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{value:.0} bytes")
    } else if value >= 1024.0 {
        format!("{value:.3e} {}", UNITS[unit])
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}

/// A count for messages: exact below 10^15, scientific above.
pub fn fmt_count(x: f64) -> String {
    if x < 1e15 {
        format!("{x:.0}")
    } else {
        format!("{x:.3e}")
    }
}

/// What a command will do with a problem.
#[derive(Debug, Clone, PartialEq)]
pub enum Workload {
    /// Validation only ([`super::Problem::from_toml_str`]).
    Problem,
    Bounds,
    Ne,
    Certify(CertifyWork),
    Simulate {
        /// The laws to run (`None`: `simulation.trigger`).
        laws: Option<Vec<TriggerKind>>,
        /// `--runs` (`None`: `simulation.runs`).
        runs: Option<u64>,
        /// Worker threads.
        threads: usize,
        /// `--out` keeps x(t), y(t) of run 0.
        out: bool,
    },
}

/// What `certify` will solve, as far as its size goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CertifyWork {
    pub mode: CertifyLoop,
    pub structure: CertifyStructure,
    /// Clock segments K of P(s) (periodic and event modes; the smallest the run uses).
    pub clock_segments: usize,
}

/// The loop `certify` covers (`--mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CertifyLoop {
    Continuous,
    Periodic,
    Event,
}

/// The structure of W (`--structure`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CertifyStructure {
    Star,
    Full,
    Block,
    /// Block from this many players on (the mode's own threshold), star otherwise.
    Auto {
        block_from: usize,
    },
}

/// From this lower bound of one solve's KKT bytes ([`CertifyWork::solver_lower_bound`]) on,
/// `certify` solves its SDPs one at a time, each with two solver threads, instead of two at once
/// on one thread each: the peak memory halves (measured on `proofs/data/g20.toml`, event block,
/// one solve: 2.04 GB on one thread in 49.0 s, on two threads 40.7 s, the same memory), and the
/// searches lose little (two sequential probes narrow a bracket 4×, two at once 3×). Below it
/// (the block certificates up to N = 16 in event mode, 20 in periodic mode and 50 in
/// continuous mode, the star LMI up to N = 9) two solves run at once.
pub const SOLVE_ALONE_FROM_BYTES: f64 = 256.0 * 1024.0 * 1024.0;

impl CertifyWork {
    /// SDP solves `certify` runs at once: 2, or 1 from [`SOLVE_ALONE_FROM_BYTES`] on. Depends on
    /// the problem's size only (never on the machine), so the probes, hence the rates, are the
    /// same everywhere.
    pub fn solves_at_once(&self, n: usize) -> usize {
        if self.solver_lower_bound(n) >= SOLVE_ALONE_FROM_BYTES {
            1
        } else {
            2
        }
    }

    /// Bytes of the lower bound of Clarabel's KKT system for one solve (see the module doc).
    pub fn solver_lower_bound(&self, n: usize) -> f64 {
        let n = n as f64;
        // 8 t² bytes for a PSD cone of size c, t = c(c + 1)/2
        let cone = |c: f64| {
            let t = c * (c + 1.0) / 2.0;
            8.0 * t * t
        };
        let k = self.clock_segments.max(1) as f64;
        let structure = match self.structure {
            CertifyStructure::Auto { block_from } if n >= block_from as f64 => {
                CertifyStructure::Block
            }
            CertifyStructure::Auto { .. } => CertifyStructure::Star,
            other => other,
        };
        let z = n + n * n;
        match (self.mode, structure) {
            // one 2N cone and one N cone (the second-order cones are small)
            (CertifyLoop::Continuous, CertifyStructure::Block) => cone(2.0 * n) + cone(n),
            // event (§11): 2K flow cones of 3N, the jump's hub (3N) and N block cones (3N + 2),
            // K + 1 nodes of 2N
            (CertifyLoop::Event, CertifyStructure::Block) => {
                (2.0 * k + 1.0) * cone(3.0 * n)
                    + n * cone(3.0 * n + 2.0)
                    + (k + 1.0) * cone(2.0 * n)
            }
            // periodic (§10): 2K flow cones of 3N, the jump and K + 1 nodes of 2N
            (_, CertifyStructure::Block) => 2.0 * k * cone(3.0 * n) + (k + 2.0) * cone(2.0 * n),
            // the decay LMI (z, w) and W ≻ 0
            (CertifyLoop::Continuous, CertifyStructure::Full) => cone(z + n) + cone(z),
            // cliques {ε_x, w, ỹ_·j} and {ε_x, ỹ_·j}, one per player
            (CertifyLoop::Continuous, _) => n * (cone(3.0 * n) + cone(2.0 * n)),
            // ξ = (z, e): 2K flow blocks over (ξ, w), the jump block, K nodes P_k ≻ 0
            (mode, CertifyStructure::Full) => {
                let jump = if mode == CertifyLoop::Event {
                    3.0 * z
                } else {
                    2.0 * z
                };
                2.0 * k * cone(2.0 * z + n) + cone(jump) + k * cone(2.0 * z)
            }
            // cliques {ε_x, w, ỹ_·j, e_y·j, e_x,j} (4N + 1), jump 4N + 2 (event) or 3N + 1
            // (periodic), P_k 3N + 1
            (mode, _) => {
                let jump = if mode == CertifyLoop::Event {
                    cone(4.0 * n + 2.0)
                } else {
                    cone(3.0 * n + 1.0)
                };
                n * (2.0 * k * cone(4.0 * n + 1.0) + jump + k * cone(3.0 * n + 1.0))
            }
        }
    }
}

impl Workload {
    /// A cheaper variant of the same command worth naming when this one does not fit.
    fn smaller_alternative(&self, players: usize) -> &'static str {
        match self {
            Workload::Certify(c)
                if c.mode == CertifyLoop::Event
                    && matches!(c.structure, CertifyStructure::Auto { block_from } if players >= block_from) =>
            {
                "; `--mode periodic` (the block certificate of the loop as run when every \
                 player broadcasts at every check, tens of players) fits in far less"
            }
            _ => "",
        }
    }

    fn name(&self) -> &'static str {
        match self {
            Workload::Problem => "reading the file",
            Workload::Bounds => "bounds",
            Workload::Ne => "ne",
            Workload::Certify { .. } => "certify",
            Workload::Simulate { laws: Some(l), .. } if l.len() > 1 => "compare",
            Workload::Simulate { .. } => "simulate",
        }
    }
}

/// The sizes of a file, known before anything of size N is allocated.
#[derive(Debug, Clone, PartialEq)]
pub struct Sizes {
    pub players: usize,
    /// Bytes of the file's text.
    pub text_bytes: usize,
    /// A linear-quadratic game (M is N×N).
    pub linear_quadratic: bool,
    pub simulation: Option<SimSizes>,
}

/// The time grid of `[simulation]`, as [`crate::sim::grid`] lays it.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSizes {
    /// Checks after t = 0.
    pub checks: f64,
    pub steps_per_check: f64,
    /// `simulation.runs`.
    pub runs: u64,
    pub trigger: TriggerKind,
}

/// A command's estimated peak memory and, for a simulation, its integration steps.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    pub bytes: f64,
    /// What dominates `bytes`, in words.
    pub detail: String,
    pub steps: Option<f64>,
    /// (runs, checks, steps per check) behind `steps`.
    pub steps_detail: Option<String>,
}

/// Estimates what `work` needs on a problem of these sizes.
pub fn estimate(sizes: &Sizes, work: &Workload) -> Estimate {
    let n = sizes.players as f64;
    let n2 = n * n;
    let n3 = n2 * n;
    let word = 8.0;
    let mut parts: Vec<(f64, String)> = Vec::new();
    parts.push((32.0 * sizes.text_bytes as f64, "the parsed file".into()));
    let mut problem = n2; // A
    if sizes.linear_quadratic {
        problem += 2.0 * n2; // M as written and as a matrix
    }
    if sizes.simulation.is_some() {
        problem += n2; // y(0)
    }
    parts.push((
        word * problem,
        format!("the problem's N×N matrices (N = {n})"),
    ));
    let threads = match work {
        Workload::Simulate { threads, .. } => (*threads).max(1) as f64,
        _ => rayon::current_num_threads().max(1) as f64,
    };
    let equilibrium = (
        word * 32.0 * n2,
        "the equilibrium solve (32 N²)".to_string(),
    );
    let mut steps = None;
    let mut steps_detail = None;
    match work {
        Workload::Problem => {}
        Workload::Ne => parts.push(equilibrium),
        Workload::Bounds => {
            parts.push((
                word * (2.0 * n3 + 16.0 * threads * n2),
                format!(
                    "Lemma 1's blocks P_j for both strategies (2 N³ = {} numbers)",
                    fmt_count(2.0 * n3)
                ),
            ));
            parts.push(equilibrium);
        }
        Workload::Certify(c) => {
            let nz = n + n2;
            let d = match c.mode {
                CertifyLoop::Continuous => nz + n,
                CertifyLoop::Periodic => 2.0 * nz + n,
                CertifyLoop::Event => 3.0 * nz,
            };
            parts.push((
                word * (n3 + nz * nz + 6.0 * d * d),
                format!("the LMI of size {} and its verification", fmt_count(d)),
            ));
            // two probes per round are solved at once, or one (CertifyWork::solves_at_once)
            let solves = threads.min(c.solves_at_once(sizes.players) as f64);
            parts.push((
                solves * c.solver_lower_bound(sizes.players),
                if solves == 1.0 {
                    "Clarabel's KKT system of one solve at a time, counted from below".to_string()
                } else {
                    format!("Clarabel's KKT systems of {solves} solves at once, counted from below")
                },
            ));
        }
        Workload::Simulate {
            laws,
            runs,
            threads,
            out,
        } => {
            parts.push(equilibrium);
            parts.push((
                word * (2.0 * n3 + 8.0 * (*threads).max(1) as f64 * n2),
                format!(
                    "the blocks P_j of V (2 N³ = {} numbers) and the runs in flight",
                    fmt_count(2.0 * n3)
                ),
            ));
            if let Some(sim) = &sizes.simulation {
                let samples = sim.checks + 1.0;
                if *out {
                    parts.push((
                        32.0 * samples * (n2 + n),
                        format!(
                            "--out: x(t), y(t) of run 0 at {} checks and its CSV",
                            fmt_count(samples)
                        ),
                    ));
                }
                let runs = runs.unwrap_or(sim.runs);
                let laws = laws.clone().unwrap_or_else(|| vec![sim.trigger]);
                let law_runs: f64 = laws.iter().map(|&k| k.runs_needed(runs) as f64).sum();
                steps = Some(law_runs * sim.checks * sim.steps_per_check);
                steps_detail = Some(format!(
                    "{} runs × {} checks × {} steps per check",
                    fmt_count(law_runs),
                    fmt_count(sim.checks),
                    fmt_count(sim.steps_per_check)
                ));
            }
        }
    }
    let bytes = parts.iter().map(|p| p.0).sum();
    let detail = parts
        .iter()
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|p| format!("mostly {}", p.1))
        .unwrap_or_default();
    Estimate {
        bytes,
        detail,
        steps,
        steps_detail,
    }
}

/// Refuses `work` on a problem of these sizes when its estimate exceeds the limits; the error
/// is one line with the estimate and how to lift the limit.
pub fn check(sizes: &Sizes, work: &Workload, limits: &Limits) -> Result<Estimate, String> {
    let e = estimate(sizes, work);
    if e.bytes > limits.max_memory as f64 {
        return Err(format!(
            "{} needs about {} ({}), above the memory limit {} ({}): give --max-memory {} if the machine has it, or a smaller problem{}",
            work.name(),
            fmt_bytes(e.bytes),
            e.detail,
            fmt_bytes(limits.max_memory as f64),
            limits.memory_source,
            suggest_size(e.bytes),
            work.smaller_alternative(sizes.players),
        ));
    }
    if let (Some(steps), Some(detail)) = (e.steps, &e.steps_detail) {
        check_steps(work.name(), steps, detail, limits.max_steps)?;
    }
    Ok(e)
}

/// Refuses `steps` integration steps (`detail` says how they multiply) above `max_steps`, in
/// one line that says how to lift the limit. The simulator calls it again once it has chosen
/// the grid, since a step or check period it shortens (a file without them) multiplies the work.
pub fn check_steps(what: &str, steps: f64, detail: &str, max_steps: u64) -> Result<(), String> {
    if steps > max_steps as f64 {
        return Err(format!(
            "{what} would take {} integration steps ({detail}), above the limit {} (--max-steps): lengthen simulation.step or shorten the horizon, lower runs, or give --max-steps {}",
            fmt_count(steps),
            fmt_count(max_steps as f64),
            fmt_count(steps.ceil()),
        ));
    }
    Ok(())
}

/// The `--max-memory` value that covers `bytes`: `97G`.
fn suggest_size(bytes: f64) -> String {
    let gib = bytes / (1u64 << 30) as f64;
    if gib < 1.0 {
        format!("{}M", (bytes / (1u64 << 20) as f64).ceil().max(1.0))
    } else if gib < 1e6 {
        format!("{}G", gib.ceil())
    } else {
        format!("{:.0}T", (gib / 1024.0).ceil())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_binary_units() {
        assert_eq!(parse_size("8G"), Ok(8 << 30));
        assert_eq!(parse_size("512MiB"), Ok(512 << 20));
        assert_eq!(parse_size("1.5g"), Ok(3 << 29));
        assert_eq!(parse_size("100000000"), Ok(100_000_000));
        assert_eq!(parse_size("2KB"), Ok(2048));
        assert!(parse_size("-1G").is_err());
        assert!(parse_size("lots").is_err());
        assert!(parse_size("1e30T").is_err());
    }

    #[test]
    fn meminfo_is_read_in_kib() {
        let text = "MemTotal:       24683540 kB\nMemFree:        20516052 kB\n";
        assert_eq!(meminfo_total(text), Some(24683540 * 1024));
        assert_eq!(meminfo_total("nothing here"), None);
        assert_eq!(meminfo_total("MemTotal: x kB"), None);
    }

    /// A file without `[simulation]` and the limits of a machine with `max_memory`.
    fn sizes_and_limits(
        players: usize,
        text_bytes: usize,
        linear_quadratic: bool,
        max_memory: u64,
    ) -> (Sizes, Limits) {
        let sizes = Sizes {
            players,
            text_bytes,
            linear_quadratic,
            simulation: None,
        };
        let limits = Limits {
            max_memory,
            memory_source: "test".into(),
            max_steps: DEFAULT_MAX_STEPS,
        };
        (sizes, limits)
    }

    #[test]
    fn a_hundred_thousand_players_are_refused_with_the_estimate() {
        let (sizes, limits) = sizes_and_limits(100_000, 2_000_000, false, 8 << 30);
        let err = check(&sizes, &Workload::Problem, &limits).unwrap_err();
        assert!(err.contains("GiB") && err.contains("--max-memory"), "{err}");
        assert!(!err.contains('\n'));
    }

    fn certify(mode: CertifyLoop, structure: CertifyStructure) -> CertifyWork {
        CertifyWork {
            mode,
            structure,
            clock_segments: 1,
        }
    }

    /// Large SDPs are solved one at a time (each on two threads), the rest two at once; the
    /// thresholds quoted in [`SOLVE_ALONE_FROM_BYTES`]'s doc.
    #[test]
    fn large_sdps_are_solved_one_at_a_time() {
        let block = |mode| certify(mode, CertifyStructure::Block);
        let event = block(CertifyLoop::Event);
        assert_eq!(event.solves_at_once(10), 2);
        assert_eq!(event.solves_at_once(16), 2);
        assert_eq!(event.solves_at_once(17), 1);
        // proofs/data/g20.toml: 5.3 GB with two solves at once
        assert_eq!(event.solves_at_once(20), 1);
        assert_eq!(block(CertifyLoop::Periodic).solves_at_once(20), 2);
        assert_eq!(block(CertifyLoop::Continuous).solves_at_once(50), 2);
        assert_eq!(block(CertifyLoop::Continuous).solves_at_once(60), 1);
        let star = certify(CertifyLoop::Event, CertifyStructure::Star);
        assert_eq!(star.solves_at_once(9), 2);
        assert_eq!(star.solves_at_once(12), 1);
        // the memory estimate counts the solves that run at once
        let sizes = Sizes {
            players: 20,
            text_bytes: 0,
            linear_quadratic: true,
            simulation: None,
        };
        let e = estimate(&sizes, &Workload::Certify(event));
        assert!(
            e.bytes < 1.5 * event.solver_lower_bound(20),
            "{} {}",
            e.bytes,
            e.detail
        );
    }

    #[test]
    fn the_solver_bound_stays_below_what_was_measured() {
        // measured peaks (/usr/bin/time -v, two solves at once; proofs/certify.md §9): star at
        // N = 20 continuous 8.4 GB, block at N = 20 127 MB and at N = 30 522 MB
        let auto = CertifyStructure::Auto { block_from: 12 };
        let star = certify(CertifyLoop::Continuous, CertifyStructure::Star);
        let per_solve = star.solver_lower_bound(20);
        assert!(per_solve > 0.5e9 && 2.0 * per_solve < 8.4e9, "{per_solve}");
        let block = certify(CertifyLoop::Continuous, auto);
        assert!(2.0 * block.solver_lower_bound(20) < 127e6);
        assert!(2.0 * block.solver_lower_bound(30) < 522e6);
        // auto is the star LMI below `block_from` players and the block certificate from there
        assert_eq!(block.solver_lower_bound(10), star.solver_lower_bound(10));
        let event = certify(CertifyLoop::Event, auto);
        let event_star = certify(CertifyLoop::Event, CertifyStructure::Star);
        let event_block = certify(CertifyLoop::Event, CertifyStructure::Block);
        assert_eq!(
            event.solver_lower_bound(10),
            event_star.solver_lower_bound(10)
        );
        assert_eq!(
            event.solver_lower_bound(30),
            event_block.solver_lower_bound(30)
        );
        // the event block certificate's cones (3N + 2 per block) are smaller than the star's
        // cliques (4N + 1, 4N + 2) and more than the periodic block certificate's
        let periodic_block = certify(CertifyLoop::Periodic, CertifyStructure::Block);
        assert!(event_block.solver_lower_bound(30) < 0.25 * event_star.solver_lower_bound(30));
        // measured: N = 10, h = 0.005, `--structure block --mode event`, 350 MB peak in all
        assert!(2.0 * event_block.solver_lower_bound(10) < 350e6);
        assert!(event_block.solver_lower_bound(30) > periodic_block.solver_lower_bound(30));
        // more clock segments, more cones
        let two = CertifyWork {
            clock_segments: 2,
            ..event
        };
        assert!(two.solver_lower_bound(10) > event.solver_lower_bound(10));
    }

    #[test]
    fn certify_in_event_mode_at_thirty_players_is_refused_before_it_starts() {
        let (sizes, limits) = sizes_and_limits(30, 20_000, true, 12 << 30);
        let auto = CertifyStructure::Auto { block_from: 12 };
        let work = Workload::Certify(certify(CertifyLoop::Event, CertifyStructure::Star));
        let err = check(&sizes, &work, &limits).unwrap_err();
        assert!(
            err.contains("Clarabel") && err.contains("--max-memory"),
            "{err}"
        );
        assert!(!err.contains('\n'));
        // the block certificate of the continuous mode fits
        let work = Workload::Certify(certify(CertifyLoop::Continuous, auto));
        assert!(check(&sizes, &work, &limits).is_ok());
    }

    #[test]
    fn bytes_and_counts_print_short() {
        assert_eq!(fmt_bytes(512.0), "512 bytes");
        assert_eq!(fmt_bytes(1.5 * (1u64 << 30) as f64), "1.5 GiB");
        assert_eq!(fmt_count(1400.0), "1400");
        assert_eq!(fmt_count(3.5e15), "3.500e15");
        assert_eq!(suggest_size(80e9), "75G");
    }
}
