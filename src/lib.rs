//! placeholder
#![no_std]
pub use activeinf_macros::activeinf;
pub use activeinf_runtime as runtime;

#[doc(hidden)]
pub mod __private {
    pub use activeinf_runtime::agent::{Agent, Dimensions, LearningRates};
    pub use activeinf_runtime::sparse::{push_sample, AgentState, OrderTables, SparseMatrix};
}
