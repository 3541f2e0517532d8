//! Helpers shared by the integration tests of the root crate.

// Each test binary includes this module and uses a subset of it.
#![allow(dead_code, unused_macros)]

use activeinf_exact::{parse_rational, Rational};

#[macro_use]
mod models;

/// The number `text` spells, exactly (`"0.05"` is 1/20).
pub fn q(text: &str) -> Rational {
    parse_rational(text).unwrap()
}
