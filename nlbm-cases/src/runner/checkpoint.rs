//! Checkpoints of loading runs on disk: `checkpoint.bin`, a little-endian
//! binary image of [`Checkpoint`] (every `f64` by its bits, so a resumed
//! run continues bit-identically), the fields kept for the `.vtu` series
//! (the report's snapshots) included.

use nlbm_core::failure::tracking::{Tip, TrackState};
use nlbm_core::failure::BrokenBond;
use nlbm_core::solver::adr::AdrState;
use nlbm_core::solver::events::EventRow;
use nlbm_core::solver::loading::{
    Breakage, Checkpoint, EventCheckpoint, HistoryRow, LoadingReport, RelaxationCheckpoint, Resume,
    Snapshot, StaticCheckpoint, Stop,
};

/// Why a checkpoint file cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CheckpointError {
    /// Shorter than its contents say.
    #[error("the checkpoint file is truncated")]
    Truncated,
    /// A count that does not fit this machine's `usize`.
    #[error("{0}")]
    Count(#[from] std::num::TryFromIntError),
    /// Written by another version of the format.
    #[error(
        "a checkpoint of format {found} written by another nlbm version (this one reads \
         {reads}): start the run again"
    )]
    Version {
        /// The file's format version.
        found: String,
        /// The version this build reads.
        reads: String,
    },
    /// A scheme tag this build does not know.
    #[error(
        "the checkpoint names scheme tag {0}, which this nlbm version does not know (it reads \
         0: relaxation, 1: events, 2: quasi-static over a static solve, 3: events with \
         tracked crack paths): start the run again"
    )]
    Scheme(usize),
    /// Not a checkpoint at all.
    #[error(
        "not an nlbm checkpoint (signature {})",
        String::from_utf8_lossy(MAGIC)
    )]
    Signature,
    /// A checkpoint of another dimension.
    #[error("a {found}D checkpoint for a {wanted}D scene")]
    Dimension {
        /// The checkpoint's dimension.
        found: usize,
        /// The scene's.
        wanted: usize,
    },
}

/// File signature and format version: 05 holds the fields of the scheme
/// that wrote it, after a tag (0 relaxation, 1 events, 2 quasi-static over
/// a static solve, 3 events followed by their tracked crack paths); 04 (the same without tag 2) and 03 (every field of both
/// relaxation and events) are still read.
const MAGIC: &[u8; 8] = b"NLBMCK05";

/// The previous formats, still read.
const MAGIC_04: &[u8; 8] = b"NLBMCK04";
const MAGIC_03: &[u8; 8] = b"NLBMCK03";

struct W(Vec<u8>);

impl W {
    fn u(&mut self, x: usize) {
        self.0.extend((x as u64).to_le_bytes());
    }
    fn f(&mut self, x: f64) {
        self.0.extend(x.to_bits().to_le_bytes());
    }
    fn fs(&mut self, xs: impl IntoIterator<Item = f64>, n: usize) {
        self.u(n);
        for x in xs {
            self.f(x);
        }
    }
    /// Tracked crack paths: the paths as point lists, then per tip its
    /// path, origin, heading and whether it is active.
    fn tracks(&mut self, t: &TrackState) {
        self.u(t.paths.len());
        for p in &t.paths {
            self.fs(p.iter().flatten().copied(), p.len());
        }
        self.u(t.tips.len());
        for tip in &t.tips {
            self.u(tip.path);
            self.u(tip.origin);
            self.f(tip.heading[0]);
            self.f(tip.heading[1]);
            self.u(usize::from(tip.active));
        }
    }
}

struct Rd<'a>(&'a [u8]);

impl Rd<'_> {
    fn u(&mut self) -> Result<usize, CheckpointError> {
        if self.0.len() < 8 {
            return Err(CheckpointError::Truncated);
        }
        let (a, b) = self.0.split_at(8);
        self.0 = b;
        let mut x = [0u8; 8];
        x.copy_from_slice(a);
        Ok(usize::try_from(u64::from_le_bytes(x))?)
    }
    fn f(&mut self) -> Result<f64, CheckpointError> {
        Ok(f64::from_bits(self.u()? as u64))
    }
    fn tracks(&mut self) -> Result<TrackState, CheckpointError> {
        let np = self.len(1)?;
        let mut paths = Vec::with_capacity(np);
        for _ in 0..np {
            paths.push(self.vecs::<2>()?);
        }
        let nt = self.len(5)?;
        let mut tips = Vec::with_capacity(nt);
        for _ in 0..nt {
            let (path, origin) = (self.u()?, self.u()?);
            let heading = [self.f()?, self.f()?];
            let active = self.u()? == 1;
            // a tip is the last point of its path: a path it names must
            // exist and hold one
            if path >= np || origin >= np || paths[path].is_empty() {
                return Err(CheckpointError::Truncated);
            }
            tips.push(Tip {
                path,
                origin,
                heading,
                active,
            });
        }
        Ok(TrackState { paths, tips })
    }
    fn len(&mut self, per: usize) -> Result<usize, CheckpointError> {
        let n = self.u()?;
        if n.saturating_mul(per.max(1)).saturating_mul(8) > self.0.len() {
            return Err(CheckpointError::Truncated);
        }
        Ok(n)
    }
    fn vecs<const D: usize>(&mut self) -> Result<Vec<[f64; D]>, CheckpointError> {
        let n = self.len(D)?;
        (0..n)
            .map(|_| {
                let mut v = [0.0; D];
                for x in &mut v {
                    *x = self.f()?;
                }
                Ok(v)
            })
            .collect()
    }
}

/// Encodes a checkpoint of a `D`-dimensional run.
pub fn encode<const D: usize>(c: &Checkpoint<D>) -> Vec<u8> {
    let mut w = W(MAGIC.to_vec());
    w.u(D);
    w.u(c.increment);
    w.report(&c.report);
    w.u(c.broken.len());
    for &(i, k) in &c.broken {
        w.u(i);
        w.u(k);
    }
    match &c.scheme {
        Resume::Relaxation(x) => {
            w.u(0);
            w.f(x.peak_norm);
            w.adr(&x.adr);
            w.fs(x.u.iter().flatten().copied(), x.u.len());
            w.fs(x.v.iter().flatten().copied(), x.v.len());
            w.fs(x.force.iter().flatten().copied(), x.force.len());
            w.fs(x.strain.iter().flatten().flatten().copied(), x.strain.len());
            // 0: at the end of the increment; b + 1: during it, b breakages before
            w.u(x.in_progress.map_or(0, |b| b + 1));
        }
        Resume::Events(e) => {
            // 1: the lattice's crack paths; 3: tracked, their state after
            w.u(if e.tracks.is_some() { 3 } else { 1 });
            w.f(e.displacement);
            w.fs(e.unit.iter().flatten().copied(), e.unit.len());
            w.f(e.residual);
            if let Some(t) = &e.tracks {
                w.tracks(t);
            }
        }
        Resume::Static(x) => {
            w.u(2);
            w.f(x.peak_norm);
            w.fs(x.free.iter().flatten().copied(), x.free.len());
        }
    }
    w.0
}

impl W {
    fn report<const D: usize>(&mut self, r: &LoadingReport<D>) {
        let w = self;
        w.u(r.increments);
        w.u(r.steps);
        w.f(r.peak_reaction);
        w.f(r.dissipated_energy);
        w.u(r.history.len());
        for h in &r.history {
            w.u(h.increment);
            w.u(h.steps);
            w.f(h.displacement);
            w.f(h.reaction);
            w.u(h.broken);
            w.f(h.stored_energy);
            w.f(h.dissipated_energy);
            w.f(h.residual);
            match &h.event {
                None => w.u(0),
                Some(e) => {
                    w.u(1);
                    w.f(e.reaction_before);
                    w.u(e.broken_now);
                    w.u(usize::from(e.avalanche));
                    w.f(e.critical_displacement);
                    w.f(e.critical_reaction);
                    w.u(e.iterations);
                }
            }
        }
        w.u(r.breakages.len());
        for b in &r.breakages {
            w.u(b.increment);
            w.u(b.bond.particle);
            w.u(b.bond.bond);
            w.u(b.bond.partner);
            w.f(b.bond.energy);
            w.f(b.bond.stretch);
        }
        w.u(r.snapshots.len());
        for s in &r.snapshots {
            w.u(s.increment);
            w.fs(
                s.displacement.iter().flatten().copied(),
                s.displacement.len(),
            );
            w.fs(s.damage.iter().copied(), s.damage.len());
        }
    }

    fn adr<const D: usize>(&mut self, a: &AdrState<D>) {
        let w = self;
        w.fs(a.lambda.iter().copied(), a.lambda.len());
        w.fs(a.f_old.iter().flatten().copied(), a.f_old.len());
        w.u(a.step);
        w.f(a.reference);
        w.f(a.damping);
        w.u(a.log_seen);
        w.u(a.affected.len());
        for &p in &a.affected {
            w.u(p);
        }
        w.u(usize::from(a.pending));
    }
}

/// Decodes a checkpoint written by [`encode`] (or in the previous format)
/// for dimension `D`.
///
/// # Errors
/// A wrong signature, format version or dimension, or a truncated file.
pub fn decode<const D: usize>(bytes: &[u8]) -> Result<Checkpoint<D>, CheckpointError> {
    let old = bytes.len() >= 8 && &bytes[..8] == MAGIC_03;
    let tagged = bytes.len() >= 8 && (&bytes[..8] == MAGIC || &bytes[..8] == MAGIC_04);
    if bytes.len() >= 8 && bytes[..6] == MAGIC[..6] && !tagged && !old {
        return Err(CheckpointError::Version {
            found: String::from_utf8_lossy(&bytes[6..8]).to_string(),
            reads: "03, 04 and 05".to_string(),
        });
    }
    if bytes.len() < 8 || !(old || tagged) {
        return Err(CheckpointError::Signature);
    }
    let mut r = Rd(&bytes[8..]);
    let d = r.u()?;
    if d != D {
        return Err(CheckpointError::Dimension {
            found: d,
            wanted: D,
        });
    }
    if old {
        return r.format_03::<D>();
    }
    // in the order `encode` wrote them
    let increment = r.u()?;
    let report = r.report::<D>()?;
    let broken = r.broken()?;
    let scheme = match r.u()? {
        0 => Resume::Relaxation(RelaxationCheckpoint {
            peak_norm: r.f()?,
            adr: r.adr::<D>()?,
            u: r.vecs::<D>()?,
            v: r.vecs::<D>()?,
            force: r.vecs::<D>()?,
            strain: r.strains::<D>()?,
            in_progress: r.u()?.checked_sub(1),
        }),
        tag @ (1 | 3) => Resume::Events(EventCheckpoint {
            displacement: r.f()?,
            unit: r.vecs::<D>()?,
            residual: r.f()?,
            tracks: if tag == 3 { Some(r.tracks()?) } else { None },
        }),
        2 => Resume::Static(StaticCheckpoint {
            peak_norm: r.f()?,
            free: r.vecs::<D>()?,
        }),
        t => return Err(CheckpointError::Scheme(t)),
    };
    Ok(Checkpoint {
        increment,
        report,
        broken,
        scheme,
    })
}

impl Rd<'_> {
    /// The bond log.
    fn broken(&mut self) -> Result<Vec<(usize, usize)>, CheckpointError> {
        let nk = self.len(2)?;
        let mut broken = Vec::with_capacity(nk);
        for _ in 0..nk {
            broken.push((self.u()?, self.u()?));
        }
        Ok(broken)
    }

    /// The rest of a checkpoint of format 03, which held the fields of
    /// both schemes.
    fn format_03<const D: usize>(&mut self) -> Result<Checkpoint<D>, CheckpointError> {
        let increment = self.u()?;
        let peak_norm = self.f()?;
        let report = self.report::<D>()?;
        let adr = self.adr::<D>()?;
        let u = self.vecs::<D>()?;
        let v = self.vecs::<D>()?;
        let force = self.vecs::<D>()?;
        let strain = self.strains::<D>()?;
        let broken = self.broken()?;
        let in_progress = self.u()?.checked_sub(1);
        let scheme = match self.u()? {
            0 => Resume::Relaxation(RelaxationCheckpoint {
                peak_norm,
                adr,
                u,
                v,
                strain,
                force,
                in_progress,
            }),
            _ => Resume::Events(EventCheckpoint {
                displacement: self.f()?,
                unit: self.vecs::<D>()?,
                residual: self.f()?,
                tracks: None,
            }),
        };
        Ok(Checkpoint {
            increment,
            report,
            broken,
            scheme,
        })
    }

    /// The loading report so far: counts, history, breakages, snapshots.
    fn report<const D: usize>(&mut self) -> Result<LoadingReport<D>, CheckpointError> {
        let increments = self.u()?;
        let steps = self.u()?;
        let peak_reaction = self.f()?;
        let dissipated_energy = self.f()?;
        let nh = self.len(9)?;
        let mut history = Vec::with_capacity(nh);
        for _ in 0..nh {
            history.push(HistoryRow {
                increment: self.u()?,
                steps: self.u()?,
                displacement: self.f()?,
                reaction: self.f()?,
                broken: self.u()?,
                stored_energy: self.f()?,
                dissipated_energy: self.f()?,
                residual: self.f()?,
                event: match self.u()? {
                    0 => None,
                    _ => Some(EventRow {
                        reaction_before: self.f()?,
                        broken_now: self.u()?,
                        avalanche: self.u()? != 0,
                        critical_displacement: self.f()?,
                        critical_reaction: self.f()?,
                        iterations: self.u()?,
                    }),
                },
            });
        }
        let nb = self.len(6)?;
        let mut breakages = Vec::with_capacity(nb);
        for _ in 0..nb {
            breakages.push(Breakage {
                increment: self.u()?,
                bond: BrokenBond {
                    particle: self.u()?,
                    bond: self.u()?,
                    partner: self.u()?,
                    energy: self.f()?,
                    stretch: self.f()?,
                },
            });
        }
        let nsn = self.len(1)?;
        let mut snapshots = Vec::with_capacity(nsn);
        for _ in 0..nsn {
            let increment = self.u()?;
            let displacement = self.vecs::<D>()?;
            let nd = self.len(1)?;
            let damage = (0..nd).map(|_| self.f()).collect::<Result<Vec<_>, _>>()?;
            snapshots.push(Snapshot {
                increment,
                displacement,
                damage,
            });
        }
        Ok(LoadingReport {
            stop: Stop::Completed,
            increments,
            steps,
            peak_reaction,
            dissipated_energy,
            history,
            snapshots,
            breakages,
            timing: Default::default(),
            // read from the bonds at the end of the run
            fragments: Default::default(),
            // set by the event scheme at the end of the run
            tracks: None,
        })
    }

    /// The relaxation stepper's state.
    fn adr<const D: usize>(&mut self) -> Result<AdrState<D>, CheckpointError> {
        let nl = self.len(1)?;
        let lambda = (0..nl).map(|_| self.f()).collect::<Result<Vec<_>, _>>()?;
        let f_old = self.vecs::<D>()?;
        let step = self.u()?;
        let reference = self.f()?;
        let damping = self.f()?;
        let log_seen = self.u()?;
        let na = self.len(1)?;
        let affected = (0..na).map(|_| self.u()).collect::<Result<Vec<_>, _>>()?;
        let pending = self.u()? != 0;
        Ok(AdrState {
            lambda,
            f_old,
            step,
            reference,
            damping,
            log_seen,
            affected,
            pending,
        })
    }

    /// A list of `D x D` tensors.
    fn strains<const D: usize>(&mut self) -> Result<Vec<[[f64; D]; D]>, CheckpointError> {
        let ns = self.len(D * D)?;
        let mut strain = Vec::with_capacity(ns);
        for _ in 0..ns {
            let mut t = [[0.0; D]; D];
            for row in &mut t {
                for x in row.iter_mut() {
                    *x = self.f()?;
                }
            }
            strain.push(t);
        }
        Ok(strain)
    }
}
