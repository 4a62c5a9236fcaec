//! Tolerances and checks, with one meaning everywhere:
//! a measured value `m` passes against a reference `r` when
//! `|m - r| <= abs_floor` or `|m - r| / max(|m|, |r|) <= rel`.
//! A NaN or missing value on either side fails.

use nlbm_cases::Fidelity;
use serde::{Deserialize, Serialize};

/// An acceptance band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tolerance {
    /// Absolute floor, in the quantity's unit.
    pub abs_floor: f64,
    /// Relative tolerance [-].
    pub rel: f64,
}

impl Tolerance {
    /// An absolute band only.
    pub const fn abs(abs_floor: f64) -> Self {
        Self {
            abs_floor,
            rel: 0.0,
        }
    }

    /// A relative band only.
    pub const fn rel(rel: f64) -> Self {
        Self {
            abs_floor: 0.0,
            rel,
        }
    }

    /// Whether `measured` is within the band around `reference`.
    pub fn accepts(&self, measured: f64, reference: f64) -> bool {
        if !(measured.is_finite() && reference.is_finite()) {
            return false;
        }
        let d = (measured - reference).abs();
        let scale = measured.abs().max(reference.abs());
        d <= self.abs_floor || (scale > 0.0 && d / scale <= self.rel)
    }
}

/// How a measurement is judged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Judgement {
    /// Within a tolerance of a reference.
    Near,
    /// Strictly below a bound (the reference).
    Below,
}

/// The verdict on a check, like pytest's `xfail(strict=True)` for the
/// gates a case declares as [`KnownGap`]s.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The gate is met.
    Pass,
    /// The gate is missed.
    Fail,
    /// A known gap, missed as expected.
    KnownGap,
    /// A known gap that was met: a failure, so that the list of known gaps
    /// stays true (remove the gap from the case's list).
    UnexpectedPass,
}

impl Verdict {
    /// The verdict on a gate met (`passed`) or not, declared a known gap or
    /// not.
    pub const fn of(passed: bool, known_gap: bool) -> Self {
        match (passed, known_gap) {
            (true, false) => Self::Pass,
            (false, false) => Self::Fail,
            (false, true) => Self::KnownGap,
            (true, true) => Self::UnexpectedPass,
        }
    }

    /// Whether it fails the run: [`Verdict::Fail`] and
    /// [`Verdict::UnexpectedPass`] (a known gap fails it only under
    /// `nlbm verify --strict`).
    pub const fn fails_the_run(self) -> bool {
        matches!(self, Self::Fail | Self::UnexpectedPass)
    }
}

/// A gate that the model is known to miss at some fidelities, declared in
/// the case's list ([`crate::cases::VerifyCase::known_gaps`]): its check
/// is [`Verdict::KnownGap`] while it fails and [`Verdict::UnexpectedPass`]
/// (a failure) once it passes. It stays a gate: the report shows its
/// measured distance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KnownGap {
    /// The check's quantity as the report shows it (with the gate's `{}`
    /// filled in, e.g. `nu at input 0.45`).
    pub quantity: &'static str,
    /// The fidelities at which the model misses it.
    pub fidelities: &'static [Fidelity],
    /// Why the model misses it.
    pub reason: &'static str,
    /// Where that is documented: a page of `docs/` and the heading of its
    /// section in quotes, then any other sources
    /// (`docs/valid-ranges.md "Crack paths follow the lattice"; ...`);
    /// `quick_gates` checks that the page and the section exist.
    pub documented: &'static str,
}

impl KnownGap {
    /// Whether this gap is declared for `quantity` at `fidelity`.
    pub fn covers(&self, quantity: &str, fidelity: Fidelity) -> bool {
        self.quantity == quantity && self.fidelities.contains(&fidelity)
    }
}

/// A [`KnownGap`] as stored with its check.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct KnownGapRecord {
    /// Why the model misses the gate.
    pub reason: String,
    /// Where that is documented.
    pub documented: String,
}

impl From<&KnownGap> for KnownGapRecord {
    fn from(g: &KnownGap) -> Self {
        Self {
            reason: g.reason.into(),
            documented: g.documented.into(),
        }
    }
}

/// One measured quantity against its reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// What is measured.
    pub quantity: String,
    /// Its unit.
    pub unit: String,
    /// The measured value (null when the run failed).
    pub measured: Option<f64>,
    /// The reference value, or the bound for [`Judgement::Below`].
    pub reference: Option<f64>,
    /// Where the reference comes from.
    pub source: String,
    /// How it is judged.
    pub judgement: Judgement,
    /// Band for [`Judgement::Near`].
    pub tolerance: Option<Tolerance>,
    /// Why the tolerance is what it is.
    pub reason: String,
    /// Whether the gate is met (false for a known gap missed as expected:
    /// the verdict is [`Check::verdict`]).
    pub passed: bool,
    /// Set when the run behind it failed (divergence, missing reference).
    pub failure: Option<String>,
    /// Set when the gate is a declared known gap.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub known_gap: Option<KnownGapRecord>,
    /// The verdict as recorded; absent in results written before verdicts
    /// were (schema 1), where it is read from `passed`: use
    /// [`Check::verdict`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verdict: Option<Verdict>,
}

impl Check {
    /// `measured` within `tol` of `reference`.
    pub fn near(
        quantity: &str,
        unit: &str,
        measured: f64,
        reference: f64,
        source: &str,
        tol: Tolerance,
        reason: &str,
    ) -> Self {
        Self {
            quantity: quantity.into(),
            unit: unit.into(),
            measured: measured.is_finite().then_some(measured),
            reference: reference.is_finite().then_some(reference),
            source: source.into(),
            judgement: Judgement::Near,
            tolerance: Some(tol),
            reason: reason.into(),
            passed: tol.accepts(measured, reference),
            failure: None,
            known_gap: None,
            verdict: None,
        }
        .judged()
    }

    /// `measured < bound`.
    pub fn below(
        quantity: &str,
        unit: &str,
        measured: f64,
        bound: f64,
        source: &str,
        reason: &str,
    ) -> Self {
        Self {
            quantity: quantity.into(),
            unit: unit.into(),
            measured: measured.is_finite().then_some(measured),
            reference: bound.is_finite().then_some(bound),
            source: source.into(),
            judgement: Judgement::Below,
            tolerance: None,
            reason: reason.into(),
            passed: measured.is_finite() && bound.is_finite() && measured < bound,
            failure: None,
            known_gap: None,
            verdict: None,
        }
        .judged()
    }

    /// The check with its verdict recorded from `passed` and `known_gap`.
    fn judged(mut self) -> Self {
        self.verdict = Some(Verdict::of(self.passed, self.known_gap.is_some()));
        self
    }

    /// The check as the known gap `gap`: [`Verdict::KnownGap`] when it
    /// fails, [`Verdict::UnexpectedPass`] when it passes.
    #[must_use]
    pub fn known_gap(mut self, gap: &KnownGap) -> Self {
        self.known_gap = Some(gap.into());
        self.judged()
    }

    /// The verdict: as recorded, or (results of schema 1, which had no
    /// known gaps) pass or fail.
    pub fn verdict(&self) -> Verdict {
        self.verdict
            .unwrap_or(Verdict::of(self.passed, self.known_gap.is_some()))
    }

    /// How far the measurement is from meeting its gate, in the check's
    /// unit: `|m - r|` for [`Judgement::Near`], `m - bound` for
    /// [`Judgement::Below`] (positive when missed); `None` without a
    /// measured value or reference (a failed run: see `failure`).
    pub fn distance(&self) -> Option<f64> {
        let (m, r) = (self.measured?, self.reference?);
        Some(match self.judgement {
            Judgement::Near => (m - r).abs(),
            Judgement::Below => m - r,
        })
    }

    /// The check with its source named by the run (a reference file).
    pub fn sourced(mut self, source: &str) -> Self {
        self.source = source.into();
        self
    }

    /// A check that could not be made: always failed.
    pub fn failed(quantity: &str, unit: &str, source: &str, reason: &str, failure: String) -> Self {
        Self {
            quantity: quantity.into(),
            unit: unit.into(),
            measured: None,
            reference: None,
            source: source.into(),
            judgement: Judgement::Near,
            tolerance: None,
            reason: reason.into(),
            passed: false,
            failure: Some(failure),
            known_gap: None,
            verdict: None,
        }
        .judged()
    }
}

/// How a [`Gate`] judges its measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// Within `tol` of the reference `of` (`None`: a reference the run
    /// gives, such as the input Poisson's ratio).
    Near {
        /// The reference, when the table fixes it.
        of: Option<f64>,
        /// The band.
        tol: Tolerance,
    },
    /// Strictly below this value.
    Below(f64),
}

/// A gate of a verification case, a row of the table at the top of each
/// case file: what is measured, in what unit, against which reference,
/// how close it must come and why. [`Gate::check`] turns a measurement
/// into the [`Check`] the report shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gate {
    /// What is measured; `{}` stands for the run it is measured on (a
    /// lattice, an input value), given to [`Gate::check`].
    pub quantity: &'static str,
    /// Its unit.
    pub unit: &'static str,
    /// Where the reference comes from (a run may name its file instead:
    /// [`Check::sourced`]).
    pub source: &'static str,
    /// How it is judged.
    pub bound: Bound,
    /// Why the tolerance is what it is.
    pub reason: &'static str,
}

impl Gate {
    /// The quantity on `run` (`run` in place of `{}`).
    pub fn quantity(&self, run: &str) -> String {
        self.quantity.replacen("{}", run, 1)
    }

    /// `measured` on `run` against the table's reference or bound (a gate
    /// whose reference the run gives fails here: use
    /// [`Gate::check_against`]).
    pub fn check(&self, run: &str, measured: f64) -> Check {
        match self.bound {
            Bound::Near { of, .. } => self.check_against(run, measured, of.unwrap_or(f64::NAN)),
            Bound::Below(_) => self.check_against(run, measured, f64::NAN),
        }
    }

    /// `measured` on `run` against `reference` (a [`Bound::Below`] gate
    /// keeps its bound).
    pub fn check_against(&self, run: &str, measured: f64, reference: f64) -> Check {
        let q = self.quantity(run);
        match self.bound {
            Bound::Near { tol, .. } => Check::near(
                &q,
                self.unit,
                measured,
                reference,
                self.source,
                tol,
                self.reason,
            ),
            Bound::Below(bound) => {
                Check::below(&q, self.unit, measured, bound, self.source, self.reason)
            }
        }
    }

    /// The check on `run` could not be made: the run behind it failed.
    pub fn failed(&self, run: &str, failure: String) -> Check {
        Check::failed(
            &self.quantity(run),
            self.unit,
            self.source,
            self.reason,
            failure,
        )
    }
}

/// Relative L2 difference `|a - b| / |b|` of two vector fields sampled at
/// the same points.
pub fn relative_l2<const D: usize>(a: &[[f64; D]], b: &[[f64; D]]) -> f64 {
    let mut num = 0.0;
    let mut den = 0.0;
    for (x, y) in a.iter().zip(b) {
        for d in 0..D {
            num += (x[d] - y[d]).powi(2);
            den += y[d] * y[d];
        }
    }
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        f64::NAN
    }
}

/// Observed order of convergence `log(e1/e2) / log(h1/h2)` of errors `e`
/// at spacings `h`, by least squares over all points (slope of log e
/// against log h).
pub fn observed_order(h: &[f64], e: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = h
        .iter()
        .zip(e)
        .filter(|(h, e)| **h > 0.0 && **e > 0.0 && e.is_finite())
        .map(|(h, e)| (h.ln(), e.ln()))
        .collect();
    if pts.len() < 2 {
        return f64::NAN;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn tolerance_has_one_meaning() {
        let t = Tolerance {
            abs_floor: 1e-3,
            rel: 0.01,
        };
        assert!(t.accepts(1.0, 1.0099)); // rel
        assert!(!t.accepts(1.0, 1.02));
        assert!(t.accepts(0.0, 5e-4)); // abs floor
        assert!(!t.accepts(f64::NAN, 1.0));
        assert!(!t.accepts(1.0, f64::NAN));
        let c = Check::near("q", "-", f64::NAN, 1.0, "s", t, "r");
        assert!(!c.passed && c.measured.is_none());
    }

    const GAP: KnownGap = KnownGap {
        quantity: "q at 1",
        fidelities: &[Fidelity::Quick],
        reason: "why",
        documented: "where",
    };

    #[test]
    fn a_known_gap_is_strict_like_xfail() {
        use Verdict::*;
        // (gate met, declared a known gap) -> verdict, fails the run
        for (passed, gap, v, fails) in [
            (true, false, Pass, false),
            (false, false, Fail, true),
            (false, true, KnownGap, false),
            (true, true, UnexpectedPass, true),
        ] {
            assert_eq!(Verdict::of(passed, gap), v);
            assert_eq!(v.fails_the_run(), fails, "{v:?}");
        }
        let band = Tolerance::abs(0.01);
        let missed = Check::near("q at 1", "-", 0.42, 0.45, "s", band, "r");
        assert_eq!(missed.verdict(), Fail);
        let gap = missed.known_gap(&GAP);
        assert_eq!(gap.verdict(), KnownGap);
        assert!(!gap.passed, "the gate is still missed");
        assert_eq!(
            gap.known_gap.as_ref().map(|g| g.reason.as_str()),
            Some("why")
        );
        // the measured distance, in the check's unit
        assert!((gap.distance().unwrap_or(f64::NAN) - 0.03).abs() < 1e-12);
        let met = Check::near("q at 1", "-", 0.449, 0.45, "s", band, "r").known_gap(&GAP);
        assert_eq!(met.verdict(), UnexpectedPass);
        // a run that gave no value: a known gap without a distance
        let none = Check::failed("q at 1", "-", "s", "r", "diverged".into()).known_gap(&GAP);
        assert_eq!((none.verdict(), none.distance()), (KnownGap, None));
        // a bound: how far above it
        let below = Check::below("b", "-", 0.05, 0.03, "s", "r");
        assert!((below.distance().unwrap_or(f64::NAN) - 0.02).abs() < 1e-12);
        assert!(GAP.covers("q at 1", Fidelity::Quick));
        assert!(!GAP.covers("q at 1", Fidelity::Standard));
        assert!(!GAP.covers("q at 2", Fidelity::Quick));
    }

    #[test]
    fn a_check_of_schema_1_reads_its_verdict_from_passed() {
        let text = r#"{"quantity": "q", "unit": "-", "measured": 1.0, "reference": 2.0,
            "source": "s", "judgement": "near", "tolerance": null, "reason": "r",
            "passed": false, "failure": null}"#;
        let c: Check = serde_json::from_str(text).unwrap();
        assert_eq!((c.verdict, c.verdict()), (None, Verdict::Fail));
        // written again as it was read: no verdict added to a kept case
        let again = serde_json::to_string(&c).unwrap();
        assert!(
            !again.contains("verdict") && !again.contains("known_gap"),
            "{again}"
        );
        let c = Check::near("q", "-", 1.0, 1.0, "s", Tolerance::abs(0.1), "r").known_gap(&GAP);
        let again = serde_json::to_string(&c).unwrap();
        assert!(again.contains(r#""verdict":"unexpected_pass""#), "{again}");
        let back: Check = serde_json::from_str(&again).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn observed_order_of_a_power_law() {
        let h = [0.1, 0.05, 0.025];
        let e: Vec<f64> = h.iter().map(|h| 3.0 * h * h).collect();
        assert!((observed_order(&h, &e) - 2.0).abs() < 1e-12);
    }
}
