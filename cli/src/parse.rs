//! Reading exact numbers, lists and matrices from option values, and the
//! limits on orders.
//!
//! Every error names the option it came from and quotes the offending text,
//! so a one-line message is enough to fix the command line.

use activeinf_exact::spec::{self, SpecError};
use activeinf_exact::{parse_rational, Matrix, Rational};

use crate::error::{usage, Failure};

/// A specification error found in the value of `flag`.
pub fn flag_error(flag: &str, error: &SpecError) -> Failure {
    usage(format!("{flag}: {error}"))
}

/// Checks an embedding order `-p` against [`spec::MAX_ORDER`].
pub fn check_order(p: usize) -> Result<usize, Failure> {
    spec::check_order(p).map_err(|e| flag_error("-p", &e))?;
    Ok(p)
}

/// Checks an accuracy order `-o`: at least 1, at most [`spec::MAX_ACCURACY`].
pub fn check_accuracy(o: usize) -> Result<usize, Failure> {
    spec::check_accuracy(o).map_err(|e| flag_error("-o", &e))?;
    Ok(o)
}

/// One exact number from option `option`.
pub fn number(option: &str, text: &str) -> Result<Rational, Failure> {
    parse_rational(text).map_err(|e| usage(format!("{option}: {e}")))
}

/// The smoothness of `--smoothness`, strictly positive.
pub fn smoothness(option: &str, text: &str) -> Result<Rational, Failure> {
    let value = number(option, text)?;
    spec::positive_smoothness(option, &value).map_err(|e| flag_error(option, &e))?;
    Ok(value)
}

/// A comma-separated list of standard deviations `0.05,1/3`, each strictly
/// positive.
pub fn sigma_list(option: &str, text: &str) -> Result<Vec<Rational>, Failure> {
    let values = list(option, text)?;
    for value in &values {
        spec::positive_sigma(option, value).map_err(|e| flag_error(option, &e))?;
    }
    Ok(values)
}

/// A comma-separated list of exact numbers `-2.5,1/3`, optionally in
/// brackets as in a configuration file (`[-2.5, 1/3]`).
pub fn list(option: &str, text: &str) -> Result<Vec<Rational>, Failure> {
    let trimmed = text.trim();
    let inner = trimmed.strip_prefix('[').and_then(|t| t.strip_suffix(']')).unwrap_or(trimmed);
    if inner.trim().is_empty() {
        return Err(usage(format!("{option}: expected a comma-separated list of numbers, got nothing")));
    }
    inner.split(',').map(|item| number(option, item)).collect()
}

/// A matrix written as rows of exact numbers, `[[-1, 0.5], [1/3, 2]]`, read
/// by [`spec::parse_matrix`]; an error names the option and quotes the text.
pub fn matrix(option: &str, text: &str) -> Result<Matrix, Failure> {
    spec::parse_matrix(text)
        .map_err(|e| usage(format!("{option}: {} (column {} of `{}`)", e.message, e.column, text.trim())))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::r;

    fn message(f: Failure) -> String {
        match f {
            Failure::Usage(m) => m,
            other => panic!("expected a usage error, got {other:?}"),
        }
    }

    #[test]
    fn reads_exact_matrices() {
        let m = matrix("--a", " [ [-1, 0.5] ,[1/3,2 ], ] ").unwrap();
        assert_eq!(m, Matrix::from_rows(vec![vec![r(-1, 1), r(1, 2)], vec![r(1, 3), r(2, 1)]]));
        assert_eq!(matrix("--a", "[[1e-3]]").unwrap(), Matrix::from_rows(vec![vec![r(1, 1000)]]));
    }

    #[test]
    fn refuses_bad_matrices_with_the_option_and_the_text() {
        for (text, needle) in [
            ("", "ends there"),
            ("1", "found `1`"),
            ("[]", "no rows"),
            ("[[]]", "row 1"),
            ("[[1, 2], [3]]", "row 2 has 1 entry but row 1 has 2"),
            ("[[1, x]]", "`x` is not a number"),
            ("[[1,,2]]", "expected a number"),
            ("[[1]] junk", "found `junk`"),
            ("[[1], [2]", "ends there"),
            ("[1, 2]", "expected a row"),
            ("[[[1]]]", "expected a number"),
            ("[[1 2]]", "`1 2` is not a number"),
        ] {
            let m = message(matrix("--b", text).unwrap_err());
            assert!(m.starts_with("--b: "), "{text}: {m}");
            assert!(m.contains(needle), "{text}: {m}");
            assert!(!m.contains('\n'), "{text}: {m}");
        }
    }

    #[test]
    fn lists_and_limits() {
        assert_eq!(sigma_list("--sigma", "0.05, 1/3").unwrap(), vec![r(1, 20), r(1, 3)]);
        assert_eq!(list("--input-min", "[-2.5, 1/3]").unwrap(), vec![r(-5, 2), r(1, 3)]);
        assert_eq!(list("--input-min", "-2.5").unwrap(), vec![r(-5, 2)]);
        assert!(message(list("--input-min", "[]").unwrap_err()).contains("got nothing"));
        assert!(message(sigma_list("--sigma", "0.05,0").unwrap_err()).contains("must be positive"));
        assert!(message(sigma_list("--sigma", "0.05,").unwrap_err()).contains("not a number"));
        assert!(message(check_order(13).unwrap_err()).contains("-p: embedding order 13 exceeds"));
        assert_eq!(check_order(12).unwrap(), 12);
        assert!(check_accuracy(0).is_err() && check_accuracy(9).is_err());
        assert_eq!(check_accuracy(8).unwrap(), 8);
    }
}
