//! The research reproductions of `activeinf`, as the examples of this crate.
