//! Shared code of the integration and property tests. Each test crate uses a subset of it, so
//! every module allows dead code.
#![allow(clippy::needless_range_loop)] // numerical code indexes by the paper's subscripts

/// Running the binary: `nse`, `write_file`, `assert_cli_rejected`.
#[allow(dead_code)] // each test crate uses a subset
pub mod cli;
/// The continuous-mode algorithm on LQ games: `lq_game`, `assert_under_envelope`.
#[allow(dead_code)] // each test crate uses a subset
pub mod continuous;
/// Game files: `TWO_PLAYER`, `mutate`, `game_file`.
#[allow(dead_code)] // each test crate uses a subset
pub mod files;
/// Seeded random digraphs and games.
#[allow(dead_code)] // each test crate uses a subset
pub mod generators;
/// The exact quantities of the proofs.
#[allow(dead_code)] // each test crate uses a subset
pub mod proofs;
/// Proptest strategies.
#[allow(dead_code)] // each test crate uses a subset
pub mod strategies;
