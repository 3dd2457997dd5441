//! Value shapes that `game.toml` accepts in several places: a number or one per player,
//! and the relative threshold σ, which may also be the rule `"K/d_in"`.

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use std::fmt;

/// A number broadcast to every player, or one number per player.
#[derive(Debug, Clone, PartialEq)]
pub enum PerPlayer {
    Scalar(f64),
    List(Vec<f64>),
}

impl PerPlayer {
    /// How many players this value fixes (`None` for a scalar, which fits any N).
    pub fn list_len(&self) -> Option<usize> {
        match self {
            PerPlayer::Scalar(_) => None,
            PerPlayer::List(v) => Some(v.len()),
        }
    }

    /// The values, broadcast to `n` players. The caller checked the length.
    pub fn broadcast(&self, n: usize) -> Vec<f64> {
        match self {
            PerPlayer::Scalar(s) => vec![*s; n],
            PerPlayer::List(v) => v.clone(),
        }
    }

    pub fn values(&self) -> Vec<f64> {
        match self {
            PerPlayer::Scalar(s) => vec![*s],
            PerPlayer::List(v) => v.clone(),
        }
    }
}

struct PerPlayerVisitor;

impl<'de> Visitor<'de> for PerPlayerVisitor {
    type Value = PerPlayer;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number or a list of numbers (one per player)")
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<PerPlayer, E> {
        Ok(PerPlayer::Scalar(v))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<PerPlayer, E> {
        Ok(PerPlayer::Scalar(v as f64))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<PerPlayer, E> {
        Ok(PerPlayer::Scalar(v as f64))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<PerPlayer, A::Error> {
        let mut out = Vec::new();
        while let Some(x) = seq.next_element::<f64>()? {
            out.push(x);
        }
        Ok(PerPlayer::List(out))
    }
}

impl<'de> Deserialize<'de> for PerPlayer {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(PerPlayerVisitor)
    }
}

/// The relative thresholds σ_i of (eq: rho), as written in `game.toml`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum SigmaSpec {
    /// One σ for every player.
    Scalar(f64),
    /// σ_i given player by player.
    List(Vec<f64>),
    /// σ_i = K / d_i^in, written `"K/d_in"` (the paper's `0.8/d_in`).
    OverInDegree { numerator: f64 },
}

struct SigmaVisitor;

impl<'de> Visitor<'de> for SigmaVisitor {
    type Value = SigmaSpec;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number, a list of numbers, or a rule \"K/d_in\"")
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<SigmaSpec, E> {
        Ok(SigmaSpec::Scalar(v))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<SigmaSpec, E> {
        Ok(SigmaSpec::Scalar(v as f64))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<SigmaSpec, E> {
        Ok(SigmaSpec::Scalar(v as f64))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<SigmaSpec, E> {
        parse_sigma_rule(v).map_err(E::custom)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<SigmaSpec, A::Error> {
        let mut out = Vec::new();
        while let Some(x) = seq.next_element::<f64>()? {
            out.push(x);
        }
        Ok(SigmaSpec::List(out))
    }
}

impl<'de> Deserialize<'de> for SigmaSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(SigmaVisitor)
    }
}

/// Parses `"K/d_in"` (spaces allowed) into σ_i = K/d_i^in.
pub fn parse_sigma_rule(text: &str) -> Result<SigmaSpec, String> {
    let compact: String = text.chars().filter(|c| !c.is_whitespace()).collect();
    let bad = || format!("sigma rule {text:?} is not of the form \"K/d_in\" (e.g. \"0.8/d_in\")");
    let numerator = compact.strip_suffix("/d_in").ok_or_else(bad)?;
    let k: f64 = numerator.parse().map_err(|_| bad())?;
    Ok(SigmaSpec::OverInDegree { numerator: k })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sigma_rule_parses_the_papers_form() {
        assert_eq!(
            parse_sigma_rule("0.8/d_in").unwrap(),
            SigmaSpec::OverInDegree { numerator: 0.8 }
        );
        assert_eq!(
            parse_sigma_rule(" 2 / d_in ").unwrap(),
            SigmaSpec::OverInDegree { numerator: 2.0 }
        );
        assert!(parse_sigma_rule("0.8/d_out").is_err());
        assert!(parse_sigma_rule("x/d_in").is_err());
    }
}
