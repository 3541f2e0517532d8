//! Library part of the `activeinf` command-line tool: the figure builders
//! that the binary and the examples share.

pub mod thesis_figures;
