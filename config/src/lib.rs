//! The experiment model of `activeinf`: what the command-line tool and the
//! examples share, so that an example runs the very agent
//! `activeinf simulate CONFIG` runs. The configuration reader and its checks
//! ([`config`]), recorded data ([`data`]), the one CSV reader ([`table`]) and
//! how a command fails ([`error`]).

pub mod config;
pub mod data;
pub mod error;
pub mod table;
