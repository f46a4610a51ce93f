//! Shared helpers of the integration tests.
pub mod fmi;
pub mod fmi3;
