//! Run-time support for [activeinf](https://docs.rs/activeinf) agents.
//!
//! The core is `#![no_std]` and allocation-free: the [`Agent`] trait and the
//! [`sparse`] tables and sample window that generated agents use. With the
//! `exact` feature, `exact` holds the one implementation of the thesis's
//! algebra in exact rationals; with `std` and `exact` there are the
//! run-time-parameter agent (`dynamic`), coloured noise (`noise`),
//! disturbances from CSV (`disturbance`), plants (`plant`) and the thesis's
//! simulation scenarios (`simulation`).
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

#[cfg(feature = "std")]
pub mod disturbance;
#[cfg(feature = "std")]
pub mod noise;
#[cfg(feature = "std")]
pub mod plant;

#[cfg(all(feature = "std", feature = "exact"))]
pub mod baselines;
#[cfg(all(feature = "std", feature = "exact"))]
pub mod dynamic;
#[cfg(all(feature = "std", feature = "exact"))]
pub mod simulation;
#[cfg(feature = "analysis")]
pub mod stability;

#[cfg(all(feature = "std", feature = "exact"))]
pub mod fd_study;

pub use agent::Agent;
