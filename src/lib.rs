//! placeholder
pub use activeinf_runtime as runtime;
