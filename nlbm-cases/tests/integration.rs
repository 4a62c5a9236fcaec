//! Every integration test of nlbm-cases in one test binary: one link of the
//! crate's generic code instead of one per file, which keeps the build of
//! `cargo test` short. Each file below is a module; run one with
//! `cargo test --release -p nlbm-cases --test integration <file>::`.

mod aa_plate;
mod block_solvers;
mod disorder;
mod events;
mod fragments;
mod runner;
mod scene_builtin;
mod scene_fuzz;
mod scene_half_space;
mod scene_keys;
mod scene_stability;
mod sen;
mod tracking;
