//! The two words every stability analysis shares: the tangential form
//! analysed and the verdict on a lattice.

use std::fmt;

/// How the tangential interaction is formed (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TangentialForm {
    /// The force kernel as implemented: the paper's pair force `ks t / l0`
    /// with the least-squares strain. Non-symmetric stiffness.
    Paper,
    /// The Hessian of the lattice energy of the least-squares strain.
    Variational,
    /// A pairwise shear spring on the relative displacement.
    Pairwise,
}

impl TangentialForm {
    /// All three, in the order of the model notes' table.
    pub const ALL: [TangentialForm; 3] = [
        TangentialForm::Variational,
        TangentialForm::Paper,
        TangentialForm::Pairwise,
    ];

    /// `paper`, `variational`, `pairwise`.
    pub fn name(&self) -> &'static str {
        match self {
            TangentialForm::Paper => "paper",
            TangentialForm::Variational => "variational",
            TangentialForm::Pairwise => "pairwise",
        }
    }

    /// Whether the stiffness of this form is symmetric.
    pub fn is_symmetric(&self) -> bool {
        !matches!(self, TangentialForm::Paper)
    }
}

impl fmt::Display for TangentialForm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Sign of the stability measure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The minimum ratio is positive (above the marginal tolerance).
    Stable,
    /// The minimum ratio is zero to within the tolerance: a mechanism
    /// (zero-energy mode at a nonzero wave vector).
    Marginal,
    /// The minimum ratio is negative: some mode grows.
    Unstable,
}

impl Verdict {
    /// Classifies `ratio` with `|ratio| <= tol` marginal.
    pub fn of(ratio: f64, tol: f64) -> Self {
        if ratio > tol {
            Verdict::Stable
        } else if ratio >= -tol {
            Verdict::Marginal
        } else {
            Verdict::Unstable
        }
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Verdict::Stable => "stable",
            Verdict::Marginal => "marginal",
            Verdict::Unstable => "unstable",
        })
    }
}
