//! Run-time support for [activeinf](https://docs.rs/activeinf) agents.
//!
//! The core is `#![no_std]` and allocation-free: the [`Agent`] trait, the
//! sample [`window`] and the [`sparse`] tables that generated agents use during
//! warm-up. With the `exact` feature, [`exact`] holds the one implementation
//! of the thesis's algebra in exact rationals.
#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "alloc")]
extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

pub mod agent;
pub mod sparse;

#[cfg(feature = "exact")]
pub mod exact;

pub use agent::Agent;
