//! `nse-check robust`: does the guarantee survive the network the players will really have?
//! Every digraph with `--failures k` links of the file's removed, and/or `--random M` members
//! of a named family on the file's N players, each audited as the game file with its `[graph]`
//! table replaced ([`super::assess`]): σ_i = K/d_i^in and every other rule follow the new
//! digraph exactly as for a file written by hand.

use super::{assess, AssessOptions, Assessment};
use crate::config::overrides::Override;
use crate::config::Problem;
use crate::explore::topology::{self, Family, Link, Variant};
use crate::network::Digraph;
use rayon::prelude::*;
use serde::Serialize;

/// The flags of `robust`.
#[derive(Debug, Clone)]
pub struct RobustOptions {
    /// Links removed per case (`--failures`; 0 with `--random` only).
    pub failures: usize,
    /// Random members of `family` (`--random`).
    pub random: usize,
    pub family: Option<Family>,
    /// The seed of the family's draws (`--seed`; member m depends on (seed, m) only).
    pub seed: u64,
    pub assess: AssessOptions,
}

/// One digraph and its audit.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct RobustCase {
    /// The links removed from the file's digraph, `[from, to]` 1-based as in the file (empty
    /// for a member of a random family).
    pub removed: Vec<[usize; 2]>,
    /// The digraph's edges, for a member of a random family (to reproduce it with `--set`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub edges: Option<Vec<[usize; 2]>>,
    pub strongly_connected: bool,
    #[serde(flatten)]
    pub assessment: Assessment,
}

/// The report of `robust`.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct RobustReport {
    pub players: usize,
    /// The file's own digraph, audited the same way.
    pub file: Assessment,
    pub failures: usize,
    pub family: Option<String>,
    pub cases: Vec<RobustCase>,
    /// Links whose loss alone breaks the guarantee the file has (it disconnects the digraph or
    /// the verdict fails without it); empty when the file has no guarantee.
    pub critical_links: Vec<[usize; 2]>,
    /// The fraction of cases whose verdict holds (`null` without cases).
    pub certified_fraction: Option<f64>,
    /// `robust` when the file's verdict holds and every case's does.
    pub robust: bool,
}

impl RobustReport {
    /// 0 when the file's guarantee survives every case, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        if self.robust {
            0
        } else {
            1
        }
    }
}

/// The `--set` that replaces the `[graph]` table by `g`'s edges and weights.
fn graph_set(g: &Digraph) -> Override {
    let links = topology::links(g);
    let edges: Vec<String> = links
        .iter()
        .map(|l| {
            let [f, t] = l.one_based();
            format!("[{f}, {t}]")
        })
        .collect();
    let weights: Vec<String> = links
        .iter()
        .map(|l| format!("{:?}", g.weight(l.to, l.from)))
        .collect();
    Override {
        path: vec!["graph".into()],
        value: format!(
            "{{ edges = [{}], weights = [{}] }}",
            edges.join(", "),
            weights.join(", ")
        ),
    }
}

fn one_based(links: &[Link]) -> Vec<[usize; 2]> {
    links.iter().map(Link::one_based).collect()
}

/// Audits one variant of the digraph (a disconnected one is not audited: no theorem covers it).
fn case(text: &str, sets: &[Override], v: &Variant, random: bool, o: &AssessOptions) -> RobustCase {
    let assessment = if v.strongly_connected {
        let mut all = sets.to_vec();
        all.push(graph_set(&v.graph));
        assess(text, &all, o)
    } else {
        let removed: Vec<String> = v
            .removed
            .iter()
            .map(|l| format!("{} → {}", l.from + 1, l.to + 1))
            .collect();
        Assessment::failed(format!(
            "without {} the digraph is not strongly connected: no player set hears every other",
            removed.join(", ")
        ))
    };
    RobustCase {
        removed: one_based(&v.removed),
        edges: random.then(|| one_based(&topology::links(&v.graph))),
        strongly_connected: v.strongly_connected,
        assessment,
    }
}

/// Runs the `robust` audit on the game file `text` (with `sets` applied first) whose validated
/// form is `problem`.
pub fn robust(
    text: &str,
    sets: &[Override],
    problem: &Problem,
    options: &RobustOptions,
) -> Result<RobustReport, crate::Error> {
    let arg = |e: topology::TopologyError| crate::Error::Argument(e.to_string());
    let file = assess(text, sets, &options.assess);
    let mut variants: Vec<(Variant, bool)> = Vec::new();
    if options.failures > 0 {
        variants.extend(
            topology::link_failures(&problem.network, options.failures)
                .map_err(arg)?
                .into_iter()
                .map(|v| (v, false)),
        );
    }
    if options.random > 0 {
        let family = options.family.ok_or_else(|| {
            crate::Error::Argument(
                "--random needs --family (er:P, ring+chords:K or geometric:R)".into(),
            )
        })?;
        variants.extend(
            topology::family_members(family, problem.players(), options.random, options.seed)
                .map_err(arg)?
                .into_iter()
                .map(|v| (v, true)),
        );
    }
    let cases: Vec<RobustCase> = variants
        .par_iter()
        .map(|(v, random)| case(text, sets, v, *random, &options.assess))
        .collect();
    // the links whose loss alone breaks the guarantee: from the single failures (computed
    // here when the cases removed more than one link at a time)
    let critical_links = if !file.holds() {
        Vec::new()
    } else if options.failures == 1 {
        cases
            .iter()
            .filter(|c| c.removed.len() == 1 && !c.assessment.holds())
            .map(|c| c.removed[0])
            .collect()
    } else {
        topology::link_failures(&problem.network, 1)
            .map_err(arg)?
            .par_iter()
            .map(|v| case(text, sets, v, false, &options.assess))
            .filter(|c| !c.assessment.holds())
            .map(|c| c.removed[0])
            .collect()
    };
    let holding = cases.iter().filter(|c| c.assessment.holds()).count();
    let certified_fraction = (!cases.is_empty()).then(|| holding as f64 / cases.len() as f64);
    Ok(RobustReport {
        players: problem.players(),
        robust: file.holds() && holding == cases.len(),
        file,
        failures: options.failures,
        family: options.family.map(|f| f.name()),
        cases,
        critical_links,
        certified_fraction,
    })
}
