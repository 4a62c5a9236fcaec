//! `NLBM_KERNEL_ISA=baseline` runs the kernels compiled for the x86-64
//! baseline instead of the machine's vector units
//! (`nlbm_core::vector_units`), to measure what the dispatch gains; the
//! results are the same either way.

use nlbm_core::vector_units::{self, Isa};

/// Applies `NLBM_KERNEL_ISA` (`baseline` or `native`, the default) and
/// prints the choice.
pub fn from_env() {
    let isa = match std::env::var("NLBM_KERNEL_ISA").as_deref() {
        Ok("baseline") => Isa::Baseline,
        _ => Isa::Native,
    };
    vector_units::set_isa(isa);
    let name = match isa {
        Isa::Baseline => "baseline",
        Isa::Native => vector_units::native_name(),
    };
    eprintln!("kernels compiled for: {name}");
}
