//! Checkpoints of loading runs on disk: `checkpoint.bin`, a little-endian
//! binary image of [`Checkpoint`] (every `f64` by its bits, so a resumed
//! run continues bit-identically), the fields kept for the `.vtu` series
//! (the report's snapshots) included.

use nlbm_core::failure::BrokenBond;
use nlbm_core::solver::adr::AdrState;
use nlbm_core::solver::events::EventRow;
use nlbm_core::solver::loading::{
    Breakage, Checkpoint, EventCheckpoint, HistoryRow, LoadingReport, Snapshot, Stop,
};

/// File signature and format version (02: with the snapshots; 03: with
/// the event-driven scheme's rows and state).
const MAGIC: &[u8; 8] = b"NLBMCK03";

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
}

struct Rd<'a>(&'a [u8]);

impl Rd<'_> {
    fn u(&mut self) -> Result<usize, String> {
        if self.0.len() < 8 {
            return Err("the checkpoint file is truncated".into());
        }
        let (a, b) = self.0.split_at(8);
        self.0 = b;
        let mut x = [0u8; 8];
        x.copy_from_slice(a);
        usize::try_from(u64::from_le_bytes(x)).map_err(|e| e.to_string())
    }
    fn f(&mut self) -> Result<f64, String> {
        Ok(f64::from_bits(self.u()? as u64))
    }
    fn len(&mut self, per: usize) -> Result<usize, String> {
        let n = self.u()?;
        if n.saturating_mul(per.max(1)).saturating_mul(8) > self.0.len() {
            return Err("the checkpoint file is truncated".into());
        }
        Ok(n)
    }
    fn vecs<const D: usize>(&mut self) -> Result<Vec<[f64; D]>, String> {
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
    w.f(c.peak_norm);
    let r = &c.report;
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
    let a = &c.adr;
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
    w.fs(c.u.iter().flatten().copied(), c.u.len());
    w.fs(c.v.iter().flatten().copied(), c.v.len());
    w.fs(c.force.iter().flatten().copied(), c.force.len());
    w.fs(c.strain.iter().flatten().flatten().copied(), c.strain.len());
    w.u(c.broken.len());
    for &(i, k) in &c.broken {
        w.u(i);
        w.u(k);
    }
    // 0: at the end of the increment; b + 1: during it, b breakages before
    w.u(c.in_progress.map_or(0, |b| b + 1));
    match &c.events {
        None => w.u(0),
        Some(e) => {
            w.u(1);
            w.f(e.displacement);
            w.fs(e.unit.iter().flatten().copied(), e.unit.len());
            w.f(e.residual);
        }
    }
    w.0
}

/// Decodes a checkpoint written by [`encode`] for dimension `D`.
///
/// # Errors
/// A wrong signature, dimension or a truncated file.
pub fn decode<const D: usize>(bytes: &[u8]) -> Result<Checkpoint<D>, String> {
    if bytes.len() >= 8 && bytes[..6] == MAGIC[..6] && &bytes[..8] != MAGIC {
        return Err(format!(
            "a checkpoint of format {} written by another nlbm version (this one reads {}): \
             start the run again",
            String::from_utf8_lossy(&bytes[6..8]),
            String::from_utf8_lossy(&MAGIC[6..8])
        ));
    }
    if bytes.len() < 8 || &bytes[..8] != MAGIC {
        return Err(format!(
            "not an nlbm checkpoint (signature {})",
            String::from_utf8_lossy(MAGIC)
        ));
    }
    let mut r = Rd(&bytes[8..]);
    let d = r.u()?;
    if d != D {
        return Err(format!("a {d}D checkpoint for a {D}D scene"));
    }
    let increment = r.u()?;
    let peak_norm = r.f()?;
    let increments = r.u()?;
    let steps = r.u()?;
    let peak_reaction = r.f()?;
    let dissipated_energy = r.f()?;
    let nh = r.len(9)?;
    let mut history = Vec::with_capacity(nh);
    for _ in 0..nh {
        history.push(HistoryRow {
            increment: r.u()?,
            steps: r.u()?,
            displacement: r.f()?,
            reaction: r.f()?,
            broken: r.u()?,
            stored_energy: r.f()?,
            dissipated_energy: r.f()?,
            residual: r.f()?,
            event: match r.u()? {
                0 => None,
                _ => Some(EventRow {
                    reaction_before: r.f()?,
                    broken_now: r.u()?,
                    avalanche: r.u()? != 0,
                    critical_displacement: r.f()?,
                    critical_reaction: r.f()?,
                    iterations: r.u()?,
                }),
            },
        });
    }
    let nb = r.len(6)?;
    let mut breakages = Vec::with_capacity(nb);
    for _ in 0..nb {
        breakages.push(Breakage {
            increment: r.u()?,
            bond: BrokenBond {
                particle: r.u()?,
                bond: r.u()?,
                partner: r.u()?,
                energy: r.f()?,
                stretch: r.f()?,
            },
        });
    }
    let nsn = r.len(1)?;
    let mut snapshots = Vec::with_capacity(nsn);
    for _ in 0..nsn {
        let increment = r.u()?;
        let displacement = r.vecs::<D>()?;
        let nd = r.len(1)?;
        let damage = (0..nd).map(|_| r.f()).collect::<Result<Vec<_>, _>>()?;
        snapshots.push(Snapshot {
            increment,
            displacement,
            damage,
        });
    }
    let nl = r.len(1)?;
    let lambda = (0..nl).map(|_| r.f()).collect::<Result<Vec<_>, _>>()?;
    let f_old = r.vecs::<D>()?;
    let step = r.u()?;
    let reference = r.f()?;
    let damping = r.f()?;
    let log_seen = r.u()?;
    let na = r.len(1)?;
    let affected = (0..na).map(|_| r.u()).collect::<Result<Vec<_>, _>>()?;
    let pending = r.u()? != 0;
    let u = r.vecs::<D>()?;
    let v = r.vecs::<D>()?;
    let force = r.vecs::<D>()?;
    let ns = r.len(D * D)?;
    let mut strain = Vec::with_capacity(ns);
    for _ in 0..ns {
        let mut t = [[0.0; D]; D];
        for row in &mut t {
            for x in row.iter_mut() {
                *x = r.f()?;
            }
        }
        strain.push(t);
    }
    let nk = r.len(2)?;
    let mut broken = Vec::with_capacity(nk);
    for _ in 0..nk {
        broken.push((r.u()?, r.u()?));
    }
    let in_progress = r.u()?.checked_sub(1);
    let events = match r.u()? {
        0 => None,
        _ => Some(EventCheckpoint {
            displacement: r.f()?,
            unit: r.vecs::<D>()?,
            residual: r.f()?,
        }),
    };
    Ok(Checkpoint {
        increment,
        peak_norm,
        report: LoadingReport {
            stop: Stop::Completed,
            increments,
            steps,
            peak_reaction,
            dissipated_energy,
            history,
            snapshots,
            breakages,
            timing: Default::default(),
        },
        adr: AdrState {
            lambda,
            f_old,
            step,
            reference,
            damping,
            log_seen,
            affected,
            pending,
        },
        u,
        v,
        strain,
        force,
        broken,
        in_progress,
        events,
    })
}
