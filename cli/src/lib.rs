//! Library part of the `activeinf` command-line tool: what the binary and
//! the examples share beyond the experiment model (`activeinf-config`): the
//! figure builders.

pub mod thesis_figures;
