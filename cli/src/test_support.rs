//! Helpers shared by the unit tests of the command-line tool.

use activeinf_exact::Rational;

/// The rational `n/d`.
pub(crate) fn r(n: i64, d: i64) -> Rational {
    Rational::new(n.into(), d.into())
}
