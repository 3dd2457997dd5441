//! One pipeline per command: plain data in (a validated [`crate::config::Problem`]), one report
//! type out. The report is the same whether printed as text or serialised as JSON.

pub mod bounds;

pub use bounds::{bounds, BoundsOptions, BoundsReport};
