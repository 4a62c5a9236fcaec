//! Every integration test of nlbm-core in one test binary: one link of the
//! crate's generic code instead of one per file, which keeps the build of
//! `cargo test` short. Each file below is a module; run one with
//! `cargo test --release -p nlbm-core --test integration <file>::`.

mod bad_input;
mod calibration;
mod common;
mod criterion;
mod cut_energy;
mod direct;
mod events;
mod fracture;
mod import_graph;
mod invariance;
mod kernels;
mod quasi_static;
mod stability;
mod statics;
mod surface;
mod uniaxial;
mod variational;
