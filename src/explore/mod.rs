//! The space around one configuration: other digraphs ([`topology`]) and grids of parameters
//! ([`grid`]), for the `robust`, `sweep` and `tune` audits. Every point is a game file with some
//! values replaced and validated again, so it is audited exactly as a file written by hand.

pub mod grid;
pub mod topology;
pub mod tune;
