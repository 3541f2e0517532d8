//! The research reproductions of `activeinf`, as the examples of this crate
//! (`cargo run --release -p activeinf-research --example NAME`), and what
//! they share to run in a test.
//!
//! Every example runs to its end in a test of its own (`cargo test -p
//! activeinf-research`), so that a rule added later cannot break one
//! unseen. Where a full run takes minutes, the test runs the example's
//! short mode ([`Length::Short`]): the same code paths over fewer seeds and
//! grid points. `ACTIVEINF_EXAMPLE_SHORT=1` selects it from the command line.

use std::path::PathBuf;

/// How much of its work an example does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Length {
    /// Every seed and grid point: the numbers the docs record.
    Full,
    /// A few seeds and grid points, for a test that the example runs to its
    /// end; its numbers are not the recorded ones.
    Short,
}

impl Length {
    /// The environment variable that selects the short mode when it is `1`.
    pub const VARIABLE: &'static str = "ACTIVEINF_EXAMPLE_SHORT";

    /// [`Length::Short`] if [`Length::VARIABLE`] is `1`, else [`Length::Full`].
    pub fn from_env() -> Length {
        match std::env::var_os(Self::VARIABLE) {
            Some(value) if value == "1" => Length::Short,
            _ => Length::Full,
        }
    }

    /// Whether this is the short mode.
    pub fn is_short(self) -> bool {
        self == Length::Short
    }

    /// All of `items` in full; in the short mode at most `count` of them,
    /// spread evenly from the first on.
    pub fn subset<T: Clone>(self, items: &[T], count: usize) -> Vec<T> {
        if self == Length::Full || items.len() <= count {
            return items.to_vec();
        }
        let count = count.max(1);
        (0..count).map(|i| items[i * items.len() / count].clone()).collect()
    }
}

/// An empty folder in the system's temporary directory for the output of
/// `example` in its test, named after the example and the process.
pub fn scratch_dir(example: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("activeinf-research-{example}-{}", std::process::id()));
    // A folder left by an earlier process of the same id would only add files.
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_full_length_keeps_every_item() {
        let items: Vec<u32> = (0..10).collect();
        assert_eq!(Length::Full.subset(&items, 3), items);
    }

    #[test]
    fn the_short_length_spreads_its_items_evenly() {
        let items: Vec<u32> = (0..10).collect();
        assert_eq!(Length::Short.subset(&items, 3), [0, 3, 6]);
        assert_eq!(Length::Short.subset(&items, 5), [0, 2, 4, 6, 8]);
        assert_eq!(Length::Short.subset(&items, 20), items);
        assert_eq!(Length::Short.subset(&items, 0), [0]);
    }
}
