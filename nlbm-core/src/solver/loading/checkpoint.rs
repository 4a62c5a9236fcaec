//! What a loading run carries from one increment to the next, so that a
//! resumed run continues bit-identically.

use super::params::LoadingError;
use super::report::LoadingReport;
use crate::bc::Boundary;
use crate::failure::TrackState;
use crate::force::Model;
use crate::invalid::{InvalidParameter, Parameter};
use crate::solver::adr::AdrState;
use crate::space::{Dim, Space, Tensor, Vector};
use crate::state::State;

/// Everything a loading run carries from one increment to the next, taken
/// at the end of an increment. With the model, boundary conditions and
/// initial state built anew from the same input, [`run_resumable`] given
/// this continues bit-identically to a run that was never stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint<const D: usize> {
    /// Increments (events) done [-].
    pub increment: usize,
    /// The report so far (its `stop` is [`Stop::Completed`]).
    pub report: LoadingReport<D>,
    /// The bond log ([`crate::strain::BondState::broken_log`]), pre-cracks
    /// included, in breaking order.
    pub broken: Vec<(usize, usize)>,
    /// What the scheme carries.
    pub scheme: Resume<D>,
}

/// The scheme's part of a [`Checkpoint`].
#[derive(Debug, Clone, PartialEq)]
pub enum Resume<const D: usize> {
    /// [`Scheme::StepPerIncrement`] and [`Scheme::QuasiStatic`] over a
    /// relaxation.
    Relaxation(RelaxationCheckpoint<D>),
    /// [`Scheme::QuasiStatic`] over a static solve.
    Static(StaticCheckpoint<D>),
    /// [`Scheme::Events`].
    Events(EventCheckpoint<D>),
}

impl<const D: usize> Checkpoint<D> {
    /// Whether it was taken during an increment (a quasi-static relaxation
    /// interrupted where it stood) rather than at the end of one.
    pub fn in_progress(&self) -> bool {
        matches!(&self.scheme, Resume::Relaxation(r) if r.in_progress.is_some())
    }
}

impl<const D: usize> Checkpoint<D>
where
    Dim<D>: Space<D>,
{
    /// Checks that the checkpoint was taken by a run of this model from
    /// this initial bond state.
    pub(crate) fn check_fits(
        &self,
        model: &Model<D>,
        state: &State<D>,
    ) -> Result<(), LoadingError> {
        let n = model.len();
        let log = state.bonds.broken_log();
        let fields = match &self.scheme {
            Resume::Relaxation(r) => {
                r.u.len() == n && r.v.len() == n && r.strain.len() == n && r.force.len() == n
            }
            Resume::Static(s) => s.free.len() == n,
            Resume::Events(e) => e.unit.len() == n,
        };
        let fits = fields
            && self.broken.len() >= log.len()
            && self.broken[..log.len()] == *log
            && self
                .broken
                .iter()
                .all(|&(i, k)| i < n && k < 32 && model.lattice.bonds()[i] >> k & 1 == 1);
        if fits {
            Ok(())
        } else {
            Err(InvalidParameter {
                parameter: Parameter::Checkpoint,
                value: self.increment as f64,
                allowed: "a checkpoint of this scene (same lattice, pre-cracks and parameters)"
                    .into(),
            }
            .into())
        }
    }

    fn wrong_scheme(&self, written_by: &str, wanted: &str) -> LoadingError {
        InvalidParameter {
            parameter: Parameter::Checkpoint,
            value: self.increment as f64,
            allowed: format!(
                "a checkpoint of the {wanted} scheme (this one was written by {written_by})"
            ),
        }
        .into()
    }

    /// The checkpoint of a relaxation scheme, checked against `model` and
    /// the initial `state`.
    pub(crate) fn relaxation(
        self,
        model: &Model<D>,
        state: &State<D>,
    ) -> Result<(Self, RelaxationCheckpoint<D>), LoadingError> {
        self.check_fits(model, state)?;
        match self.scheme.clone() {
            Resume::Relaxation(r) => Ok((self, r)),
            _ => Err(self.wrong_scheme(self.written_by(), "relaxation")),
        }
    }

    /// The checkpoint of the quasi-static scheme over a static solve,
    /// checked as [`Checkpoint::relaxation`].
    pub(crate) fn statics(
        self,
        model: &Model<D>,
        state: &State<D>,
    ) -> Result<(Self, StaticCheckpoint<D>), LoadingError> {
        self.check_fits(model, state)?;
        match self.scheme.clone() {
            Resume::Static(s) => Ok((self, s)),
            _ => Err(self.wrong_scheme(self.written_by(), "quasi-static (static solve)")),
        }
    }

    /// Which scheme wrote it, for a message.
    fn written_by(&self) -> &'static str {
        match self.scheme {
            Resume::Relaxation(_) => "a relaxation scheme",
            Resume::Static(_) => "the quasi-static scheme over a static solve",
            Resume::Events(_) => "the event-driven scheme",
        }
    }

    /// The checkpoint of the event-driven scheme, checked as
    /// [`Checkpoint::relaxation`].
    pub(crate) fn events(
        self,
        model: &Model<D>,
        state: &State<D>,
    ) -> Result<(Self, EventCheckpoint<D>), LoadingError> {
        self.check_fits(model, state)?;
        match self.scheme.clone() {
            Resume::Events(e) => Ok((self, e)),
            _ => Err(self.wrong_scheme(self.written_by(), "event-driven")),
        }
    }

    /// The checkpoint at the end of (or during) `increment`: the report
    /// so far, `state`'s bond log and the scheme's part.
    pub(crate) fn taken(
        increment: usize,
        report: &LoadingReport<D>,
        state: &State<D>,
        scheme: Resume<D>,
    ) -> Self {
        Self {
            increment,
            report: report.clone(),
            broken: state.bonds.broken_log().to_vec(),
            scheme,
        }
    }

    /// Brings `bc` and `state` (as freshly built) to the checkpoint's
    /// increment: the prescribed values advanced by one rate per increment,
    /// exactly as the run advanced them, and the run's breaks replayed
    /// ([`Checkpoint::restore_bonds`], whose list it returns).
    pub(crate) fn restore_loading(
        &self,
        model: &Model<D>,
        bc: &mut Boundary<D>,
        state: &mut State<D>,
    ) -> Vec<(usize, usize)> {
        for _ in 0..self.increment {
            bc.advance(1.0);
        }
        self.restore_bonds(model, state)
    }

    /// Breaks in `state` (as freshly built) the bonds the run broke after
    /// it was built, in the logged order; returns them.
    pub(crate) fn restore_bonds(
        &self,
        model: &Model<D>,
        state: &mut State<D>,
    ) -> Vec<(usize, usize)> {
        let todo = self.broken[state.bonds.broken_log().len()..].to_vec();
        for &(i, k) in &todo {
            state.bonds.break_bond(&model.lattice, i, k);
        }
        todo
    }
}

/// What a relaxation scheme carries from one increment to the next, in a
/// [`Checkpoint`].
#[derive(Debug, Clone, PartialEq)]
pub struct RelaxationCheckpoint<const D: usize> {
    /// Largest reaction norm of the converged states so far [N/m^3].
    pub peak_norm: f64,
    /// The relaxation stepper.
    pub adr: AdrState<D>,
    /// Displacement [m].
    pub u: Vec<Vector<D>>,
    /// Relaxation velocity [m/step].
    pub v: Vec<Vector<D>>,
    /// Particle strains of the last evaluation [-].
    pub strain: Vec<Tensor<D>>,
    /// Internal force density of the last evaluation [N/m^3].
    pub force: Vec<Vector<D>>,
    /// `Some(b)`: taken during the relaxation of increment
    /// [`Checkpoint::increment`] (interrupted by the stop hook; the
    /// prescribed values already advanced for it, `b` bonds broken by the
    /// run before it started); resuming continues that relaxation. `None`:
    /// at the end of the increment.
    pub in_progress: Option<usize>,
}

/// What the event-driven scheme carries from one event to the next, in a
/// [`Checkpoint`].
#[derive(Debug, Clone, PartialEq)]
pub struct EventCheckpoint<const D: usize> {
    /// Applied displacement `delta` [m].
    pub displacement: f64,
    /// Free part of the unit-load solution (`u1` minus its prescribed
    /// values) [m per m of applied displacement].
    pub unit: Vec<Vector<D>>,
    /// Relative residual of its solve [-].
    pub residual: f64,
    /// The tracked crack paths ([`crate::failure::CrackPath::Tracked`]),
    /// `None` for the paper's crack paths.
    pub tracks: Option<TrackState>,
}

/// What the quasi-static scheme over a static solve carries from one
/// increment to the next, in a [`Checkpoint`].
#[derive(Debug, Clone, PartialEq)]
pub struct StaticCheckpoint<const D: usize> {
    /// Free part of the last equilibrium's displacement [m] (zero on
    /// constrained components): the next solve's warm start.
    pub free: Vec<Vector<D>>,
    /// The run's peak reaction norm [N/m^3].
    pub peak_norm: f64,
}
