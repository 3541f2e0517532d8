//! Helpers shared by the unit tests of this crate.

use crate::Rational;

/// The rational `n/d`.
pub(crate) fn r(n: i64, d: i64) -> Rational {
    Rational::new(n.into(), d.into())
}
