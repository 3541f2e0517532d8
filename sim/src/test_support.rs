//! Helpers shared by the unit tests of this crate.

use activeinf_exact::{parse_rational, Rational};

/// The number `text` spells, exactly (`"0.05"` is 1/20).
pub(crate) fn q(text: &str) -> Rational {
    parse_rational(text).unwrap()
}
