//! How messages show numbers and counts, and the closest known word for a
//! suggestion.

use alloc::format;
use alloc::string::{String, ToString};
use alloc::vec::Vec;

use num_traits::{Signed, Zero};

use crate::{format_rational, Rational};

/// A value as a message shows it: a decimal when it has a short one
/// (`-0.05`, as written in the input), otherwise a fraction (`1/3`), and in
/// exponent form, 17 significant digits, when either would be longer than
/// [`SHOWN_LENGTH`] characters (`1e400`, `≈1.2345678901234568e-320`).
pub(crate) fn shown(value: &Rational) -> String {
    let text = short_decimal(value).unwrap_or_else(|| format_rational(value));
    if text.len() <= SHOWN_LENGTH {
        text
    } else {
        scientific(value)
    }
}

/// The longest plain text [`shown`] writes.
const SHOWN_LENGTH: usize = 32;

/// `value` as a decimal with at most 24 places, if it has one.
fn short_decimal(value: &Rational) -> Option<String> {
    let denominator = value.denom();
    let mut scale = num_bigint::BigInt::from(1);
    for places in 0..=24 {
        if (&scale % denominator).is_zero() {
            let digits = (value.numer() * (&scale / denominator)).abs().to_string();
            let sign = if value.is_negative() { "-" } else { "" };
            if places == 0 {
                return Some(format!("{sign}{digits}"));
            }
            let digits = format!("{digits:0>width$}", width = places + 1);
            let (whole, fraction) = digits.split_at(digits.len() - places);
            return Some(format!("{sign}{whole}.{fraction}"));
        }
        scale *= 10;
    }
    None
}

/// A nonzero `value` as `d.ddde±x` with 17 significant digits, truncated,
/// after `≈` unless they are exact.
fn scientific(value: &Rational) -> String {
    let magnitude = value.abs();
    if magnitude.is_zero() {
        return "0".into();
    }
    let ten = Rational::from_integer(10.into());
    // 10^e ≤ |value| < 10^(e+1), starting from the digit counts.
    let mut e = magnitude.numer().to_string().len() as i64 - magnitude.denom().to_string().len() as i64;
    let power = |e: i64| {
        let p = num_traits::pow(ten.clone(), e.unsigned_abs() as usize);
        if e < 0 {
            p.recip()
        } else {
            p
        }
    };
    while power(e) > magnitude {
        e -= 1;
    }
    while power(e + 1) <= magnitude {
        e += 1;
    }
    let scaled = &magnitude / power(e) * power(16);
    let digits = scaled.trunc().to_integer().to_string();
    let approximate = if scaled.is_integer() { "" } else { "≈" };
    let (lead, rest) = digits.split_at(1);
    let rest = rest.trim_end_matches('0');
    let sign = if value.is_negative() { "-" } else { "" };
    let point = if rest.is_empty() { "" } else { "." };
    format!("{approximate}{sign}{lead}{point}{rest}e{e}")
}

/// `n` and the noun in the right number ("1 row", "2 rows").
pub(crate) fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// The known word closest to `word` (case-insensitive edit distance), if it
/// is close: at most a third of its length away. Used for suggestions on
/// unknown keys and names.
pub fn closest<'a>(word: &str, known: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let lower = word.to_lowercase();
    let best = known.into_iter().map(|k| (edit_distance(&lower, &k.to_lowercase()), k)).min();
    match best {
        Some((distance, k)) if distance <= 1.max(k.len() / 3) => Some(k),
        _ => None,
    }
}

pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut current = alloc::vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let substitute = previous[j] + usize::from(ca != *cb);
            current.push(substitute.min(previous[j + 1] + 1).min(current[j] + 1));
        }
        previous = current;
    }
    previous[b.len()]
}
