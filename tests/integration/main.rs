//! The integration tests, one binary (one link of the library instead of one per file): a
//! module per topic, the shared references in `common`. The tests that count allocations
//! with a `#[global_allocator]` (tests/alloc.rs, tests/real_alloc.rs, tests/plan_cache.rs)
//! stay binaries of their own, where nothing else allocates beside them.

mod common;

mod accuracy;
mod dense_proptest;
mod dynamics;
mod dynamics_errata;
mod dynamics_limits;
mod multilevel;
mod multilevel_toeplitz;
mod overflow;
mod paradiag;
mod paradiag_errors;
mod real_products;
mod solve;
mod threads;
mod toeplitz;
mod toeplitz_contract;
mod toeplitz_solve;
