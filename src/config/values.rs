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
#[derive(Debug, Clone, PartialEq, serde::Serialize, schemars::JsonSchema)]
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

/// A number for a message, exactly as stored: the shortest decimal that reads back to the same
/// binary64, in scientific notation when it is very large or very small (`1e300`, `1e-320`,
/// never a 301-digit decimal).
pub fn fmt_exact(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The significant digits and the decimal exponent of a decimal literal (`-1.50e3` → ("15", 3)),
/// `None` when it is not a plain decimal number.
fn decimal_digits(text: &str) -> Option<(String, i64)> {
    let t = text.trim().trim_start_matches(['+', '-']).replace('_', "");
    let (mantissa, exponent) = match t.find(['e', 'E']) {
        Some(p) => (&t[..p], t[p + 1..].parse::<i64>().ok()?),
        None => (&t[..], 0),
    };
    let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
    if int.is_empty() && frac.is_empty()
        || !int.chars().chain(frac.chars()).all(|c| c.is_ascii_digit())
    {
        return None;
    }
    let all = format!("{int}{frac}");
    let lead = all.len() - all.trim_start_matches('0').len();
    let digits = all.trim_matches('0').to_string();
    // value = 0.digits × 10^(point) with point = len(int) − lead + exponent
    let point = int.len() as i64 - lead as i64 + exponent;
    Some((
        digits,
        if all.trim_matches('0').is_empty() {
            0
        } else {
            point
        },
    ))
}

/// Whether the literal `text` of the file is not exactly `value` as written: it has more digits
/// than a binary64 keeps (`1.0000000000000001` is read as 1), or lies beyond its range
/// (`1e-400` is read as 0).
pub fn literal_rounds(text: &str, value: f64) -> bool {
    match (decimal_digits(text), decimal_digits(&format!("{value:e}"))) {
        (Some(written), Some(stored)) => written != stored,
        _ => false,
    }
}

/// `simulation.seed`: any u64, as a TOML integer or, since TOML integers stop at 2^63 − 1 in
/// some tools, as a string of digits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seed(pub u64);

struct SeedVisitor;

impl Visitor<'_> for SeedVisitor {
    type Value = Seed;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a whole number from 0 to 18446744073709551615 (or the same as a string)")
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Seed, E> {
        u64::try_from(v).map(Seed).map_err(|_| {
            E::custom(format!(
                "must be a whole number from 0 to 18446744073709551615, got {v}"
            ))
        })
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Seed, E> {
        Ok(Seed(v))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Seed, E> {
        v.trim()
            .replace('_', "")
            .parse::<u64>()
            .map(Seed)
            .map_err(|_| {
                E::custom(format!(
                    "{v:?} is not a whole number from 0 to 18446744073709551615"
                ))
            })
    }
}

impl<'de> Deserialize<'de> for Seed {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(SeedVisitor)
    }
}

/// The one number format of the reports: six significant digits without trailing zeros
/// (`245.373`, `0.003888`, `2`), scientific below 10⁻³ and from 10⁶ on (`1.5e-8`).
pub fn fmt_num(x: f64) -> String {
    /// `text` without the zeros that end its fraction (and without a bare `.`).
    fn trim(text: &str) -> &str {
        if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.')
        } else {
            text
        }
    }
    let a = x.abs();
    if x == 0.0 {
        "0".into()
    } else if !x.is_finite() {
        format!("{x}")
    } else if (1e-3..1e6).contains(&a) {
        let decimals = (5 - a.log10().floor() as i32).max(0) as usize;
        let text = format!("{x:.decimals$}");
        // rounding may carry into a seventh digit (999999.5): then scientific
        if text
            .trim_start_matches('-')
            .split('.')
            .next()
            .map_or(0, str::len)
            > 6
        {
            return format!("{x:.5e}");
        }
        trim(&text).to_string()
    } else {
        let text = format!("{x:.5e}");
        match text.split_once('e') {
            Some((m, e)) => format!("{}e{e}", trim(m)),
            None => text,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_number_format() {
        assert_eq!(fmt_num(245.373193), "245.373");
        assert_eq!(fmt_num(0.0038880), "0.003888");
        assert_eq!(fmt_num(2.0), "2");
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(-1.18e-8), "-1.18e-8");
        assert_eq!(fmt_num(2.453732e6), "2.45373e6");
        assert_eq!(fmt_num(999999.7), "1.00000e6");
        assert_eq!(fmt_num(0.037395), "0.037395");
    }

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

    #[test]
    fn numbers_in_messages_are_short_and_exact() {
        assert_eq!(fmt_exact(-1e300), "-1e300");
        assert_eq!(fmt_exact(1e-320), "1e-320");
        assert_eq!(fmt_exact(0.0025), "0.0025");
        assert_eq!(fmt_exact(35.022), "35.022");
        assert_eq!(fmt_exact(1.0), "1");
        assert_eq!(fmt_exact(0.0), "0");
        assert_eq!(fmt_exact(f64::NAN), "NaN");
    }

    #[test]
    fn literals_that_a_double_cannot_hold() {
        assert!(literal_rounds("1.0000000000000001", 1.0));
        assert!(literal_rounds("1e-400", 0.0));
        assert!(!literal_rounds("1.075", 1.075));
        assert!(!literal_rounds("0.1", 0.1));
        assert!(!literal_rounds("1_000.0", 1000.0));
        assert!(!literal_rounds("-2.50e-3", -0.0025));
        assert!(!literal_rounds("0.0", 0.0));
        assert!(!literal_rounds("nan", f64::NAN));
    }
}
