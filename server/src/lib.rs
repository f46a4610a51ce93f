//! agrivib's binary crate: the HTTP service, the job store and queue, and the command line,
//! over the scenario engine (`agrivib-scenarios`) and the report (`agrivib-report`).
//!
//! - [`cli`]: `agrivib serve | run | scenarios | paper` (clap).
//! - [`serve`]: the service's options and life.
//! - [`http`]: routes, problem documents, authentication, OpenAPI.
//! - [`queue`]: the bounded queue and its worker threads.
//! - [`store`]: the SQLite job store.

pub mod cli;
pub mod http;
pub mod queue;
pub mod serve;
pub mod store;
