//! The unpublished root package of the waiter workspace.
//!
//! It exists to own the workspace-wide tests in `tests/` and the
//! cross-crate, peer-comparing criterion benchmarks in `benches/`; it has no
//! API of its own.
#![warn(missing_docs)]
