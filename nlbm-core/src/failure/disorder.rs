//! Seeded strength disorder: each bond's critical energy is the paper's
//! `w0` times a factor drawn from a Weibull distribution of modulus `m`
//! and unit mean, so that the mean critical energy, and with it the mean
//! fracture energy a straight cut dissipates, stays the calibrated one;
//! the weakest bonds break earlier, which shifts the strength down.
//!
//! The factor of a bond is a function of the seed and the bond's identity
//! (its lower-index end and stencil index) alone: a counter-based draw
//! (SplitMix64 of the three), so that it is the same whichever thread, in
//! whichever order, asks for it, and the same after a resume from a
//! checkpoint. Nothing is stored per bond.

use super::criterion::{BondLoad, Compression, Critical, Failure, FailureCriterion, ScreenBound};
use crate::invalid::{InvalidParameter, Parameter};

/// The smallest Weibull modulus accepted [-]: below 1 the factors span so
/// many decades that the weakest bonds of a lattice break under loads at
/// round-off level, and the mean is dominated by rare very strong bonds.
pub const MIN_WEIBULL_MODULUS: f64 = 1.0;

/// A Weibull distribution of bond strength factors, from a seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disorder {
    /// Weibull modulus `m` [-] (shape; larger is narrower): the
    /// coefficient of variation of the factors is about `1.2 / m`.
    pub modulus: f64,
    /// The seed [-]: the same seed gives the same factors.
    pub seed: u64,
}

impl Disorder {
    /// A disorder of modulus `m` and `seed`.
    ///
    /// # Errors
    /// [`InvalidParameter`] naming `weibull_modulus` when `m` is not a
    /// finite number of at least [`MIN_WEIBULL_MODULUS`].
    pub fn new(modulus: f64, seed: u64) -> Result<Self, InvalidParameter> {
        let d = Self { modulus, seed };
        d.validate()?;
        Ok(d)
    }

    /// Checks the modulus.
    ///
    /// # Errors
    /// As [`Disorder::new`].
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        if self.modulus.is_finite() && self.modulus >= MIN_WEIBULL_MODULUS {
            Ok(())
        } else {
            Err(InvalidParameter {
                parameter: Parameter::WeibullModulus,
                value: self.modulus,
                allowed: format!(
                    "must be a finite number >= {MIN_WEIBULL_MODULUS} [-] (below it the \
                     weakest bonds break under round-off loads)"
                ),
            })
        }
    }

    /// The critical-energy factor of bond `bond` (stencil index) at
    /// `particle`, its lower-index end [-]: `(-ln U)^(1/m) / Gamma(1 + 1/m)`
    /// with `U` uniform on (0, 1), a Weibull draw of unit mean.
    pub fn factor(&self, particle: usize, bond: usize) -> f64 {
        let u = uniform(self.seed, particle as u64, bond as u64);
        (-u.ln()).powf(1.0 / self.modulus) / gamma_1p(1.0 / self.modulus)
    }
}

/// SplitMix64's finaliser: a bijection of `u64` whose output bits each
/// depend on every input bit.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number on the open interval (0, 1) from the seed and a
/// bond's identity: 53 random bits, shifted off zero by half a unit.
fn uniform(seed: u64, particle: u64, bond: u64) -> f64 {
    const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;
    let h = mix(mix(mix(seed.wrapping_add(GOLDEN)) ^ particle).wrapping_add(GOLDEN) ^ bond);
    ((h >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

/// `Gamma(1 + x)` for `x` in (0, 1] [-], by Lanczos' approximation (g = 7,
/// 9 terms: relative error below 1e-15 there).
fn gamma_1p(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    // Gamma(1 + x) = Gamma(z + 1) with z = x
    let z = x;
    let mut a = C[0];
    for (k, c) in C.iter().enumerate().skip(1) {
        a += c / (z + k as f64);
    }
    let t = z + G + 0.5;
    (2.0 * std::f64::consts::PI).sqrt() * t.powf(z + 0.5) * (-t).exp() * a
}

/// The paper's criterion with each bond's critical energy scaled by its
/// [`Disorder`] factor: bond `(i, k)` breaks when `w > f(i, k) w0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disordered {
    /// The criterion whose `w0` is scaled.
    pub base: Failure,
    /// The factors.
    pub disorder: Disorder,
    /// The smallest factor of the lattice's breakable bonds [-], for the
    /// fused check's screen ([`Disordered::new`]).
    pub min_factor: f64,
}

impl Disordered {
    /// The criterion on a lattice whose breakable bonds are `bonds`
    /// (lower-index end, stencil index): their smallest factor bounds the
    /// screen.
    ///
    /// # Errors
    /// [`InvalidParameter`] for a modulus out of range
    /// ([`Disorder::validate`]) or a base criterion out of range.
    pub fn new(
        base: Failure,
        disorder: Disorder,
        bonds: impl Iterator<Item = (usize, usize)>,
    ) -> Result<Self, InvalidParameter> {
        base.validate()?;
        disorder.validate()?;
        let min_factor = bonds
            .map(|(i, k)| disorder.factor(i, k))
            .fold(f64::INFINITY, f64::min);
        Ok(Self {
            base,
            disorder,
            min_factor,
        })
    }

    /// The critical energy of the bond a load is on [J/m^6].
    #[inline]
    fn critical_energy(&self, load: &BondLoad) -> f64 {
        self.base.critical_energy * self.disorder.factor(load.particle, load.bond)
    }
}

impl FailureCriterion for Disordered {
    #[inline]
    fn breaks(&self, load: &BondLoad) -> bool {
        (self.base.compression == Compression::Breaks || load.stretch >= 0.0)
            && load.energy > self.critical_energy(load)
    }

    /// As the paper's criterion, at the bond's own critical energy.
    #[inline]
    fn critical(&self, unit: &BondLoad) -> Option<Critical> {
        if self.base.compression == Compression::Holds && unit.stretch < 0.0 {
            return None;
        }
        let w0 = self.critical_energy(unit);
        (unit.energy > 0.0).then(|| Critical {
            factor: (w0 / unit.energy).sqrt(),
            energy: w0,
        })
    }

    fn screen(&self) -> Option<ScreenBound> {
        // no bounds on an empty lattice: examine bond by bond
        self.min_factor.is_finite().then(|| ScreenBound {
            energy: self.base.critical_energy * self.min_factor,
            tension_only: self.base.compression == Compression::Holds,
        })
    }

    fn validate(&self) -> Result<(), InvalidParameter> {
        self.base.validate()?;
        self.disorder.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_matches_known_values() {
        // Gamma(2) = 1, Gamma(1.5) = sqrt(pi) / 2, Gamma(1 + 1/6) from
        // tables (Abramowitz and Stegun 6.1): 0.927719333...
        assert!((gamma_1p(1.0) - 1.0).abs() < 1e-14);
        assert!((gamma_1p(0.5) - std::f64::consts::PI.sqrt() / 2.0).abs() < 1e-14);
        assert!((gamma_1p(1.0 / 6.0) - 0.927_719_333_1).abs() < 1e-9);
    }

    #[test]
    fn factors_have_unit_mean_and_the_weibull_spread() {
        // 200,000 draws: the sample mean's standard error is cv / sqrt(n)
        // = 0.194 / 447 = 4.3e-4 at m = 6; 5 standard errors allowed
        let d = Disorder::new(6.0, 42).expect("valid");
        let n = 200_000;
        let f: Vec<f64> = (0..n).map(|i| d.factor(i / 9, i % 9)).collect();
        let mean = f.iter().sum::<f64>() / n as f64;
        let var = f.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        assert!((mean - 1.0).abs() < 5.0 * 4.3e-4, "mean {mean}");
        // the Weibull coefficient of variation at m = 6:
        // sqrt(Gamma(1 + 2/m) / Gamma(1 + 1/m)^2 - 1) = 0.1938
        let cv = var.sqrt() / mean;
        assert!((cv - 0.1938).abs() < 0.003, "cv {cv}");
        // the median: ln(2)^(1/m) / Gamma(1 + 1/m) = 1.0141
        let mut s = f.clone();
        s.sort_by(f64::total_cmp);
        let median = s[n / 2];
        assert!((median - 1.0141).abs() < 0.003, "median {median}");
    }

    #[test]
    fn a_factor_depends_on_the_seed_and_the_bond_only() {
        let a = Disorder::new(6.0, 1).expect("valid");
        let b = Disorder::new(6.0, 2).expect("valid");
        assert_eq!(a.factor(10, 3), a.factor(10, 3));
        assert_ne!(a.factor(10, 3), b.factor(10, 3));
        assert_ne!(a.factor(10, 3), a.factor(10, 4));
        assert_ne!(a.factor(10, 3), a.factor(11, 3));
    }

    #[test]
    fn a_modulus_below_one_is_refused_with_its_name() {
        let e = Disorder::new(0.5, 1).expect_err("refused");
        assert_eq!(e.parameter, Parameter::WeibullModulus);
        assert!(e.to_string().contains("weibull_modulus"), "{e}");
        assert!(Disorder::new(f64::NAN, 1).is_err());
    }
}
