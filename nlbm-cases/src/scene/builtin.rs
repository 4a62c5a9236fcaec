//! The built-in cases by name: the scene each case builder yields
//! ([`crate::block`], [`crate::sen`], [`crate::jenq_shah`],
//! [`crate::aa_plate`], the AA plate once per crack angle of
//! [`crate::aa_plate::BETAS_DEG`]), as the harness gates it: the fracture
//! cases rate-free (the event scheme), the AA plate turned 45 deg on the
//! lattice. `nlbm case NAME --fidelity F` runs and
//! writes it, and `nlbm-cases/scenes/*.toml` are the quick-fidelity scenes
//! written by [`Scene::to_toml`] (a test keeps the files and the builders
//! equal).

use super::Scene;
use crate::aa_plate::{self, AaScene, Orientation};
use crate::block::{self, BlockScene, Hole, Support};
use crate::jenq_shah::{self, BeamScene};
use crate::sen::{self, SenScene};
use crate::{Error, Fidelity};
use nlbm_core::material::BondModel;

/// Names of the built-in cases with a scene: the AA plate once per crack
/// angle `beta` [deg] of [`aa_plate::BETAS_DEG`], `aa-plate-beta-{beta}`
/// (a test keeps the two lists equal).
pub const NAMES: [&str; 9] = [
    "poisson-block",
    "block-hole",
    "sen-plate",
    "jenq-shah-beam",
    "aa-plate-beta-0",
    "aa-plate-beta-15",
    "aa-plate-beta-30",
    "aa-plate-beta-45",
    "aa-plate-beta-62.5",
];

/// Prefix of the AA plate's names; the crack angle [deg] follows.
pub const AA_PREFIX: &str = "aa-plate-beta-";

/// The block of a built-in block case: the Poisson block at the FEM
/// comparison's nu (clamped, the paper's "fixed") at the harness's
/// resolution ([`block::poisson_cells`]), or the block with the square
/// hole at the finest lattice of the harness's convergence study
/// ([`block::hole_cells`], chosen from the measured speed-accuracy front).
pub fn block_scene(name: &str, f: Fidelity) -> Option<BlockScene> {
    let (cells_x, nu, hole) = match name {
        "poisson-block" => (block::poisson_cells(f), block::NU_FEM, None),
        "block-hole" => (
            // a non-empty constant list at every fidelity (a test reads them all)
            block::hole_cells(f).last().copied().unwrap_or(0),
            block::NU_HOLE,
            Some(Hole::Square),
        ),
        _ => return None,
    };
    Some(BlockScene {
        cells_x,
        nu,
        support: Support::Clamped,
        hole,
        bonds: BondModel::Nlbm,
    })
}

/// The crack angle [deg] of an AA plate name, if it is one of
/// [`aa_plate::BETAS_DEG`].
pub fn aa_beta(name: &str) -> Option<f64> {
    let b = name.strip_prefix(AA_PREFIX)?;
    aa_plate::BETAS_DEG
        .into_iter()
        .find(|beta| format!("{beta}") == b)
}

/// The scene of a built-in case at a fidelity, named
/// `<case NAME (FIDELITY)>` in messages, with a head comment that says what
/// it is and how it was written.
///
/// # Errors
/// [`Error::UnknownCase`] for an unknown name, with the known ones.
pub fn scene(name: &str, f: Fidelity) -> Result<Scene, Error> {
    let (mut s, title, source) = if let Some(b) = block_scene(name, f) {
        let title = if b.hole.is_some() {
            block::HOLE_TITLE
        } else {
            block::POISSON_TITLE
        };
        (b.scene()?, title.to_string(), "block::BlockScene")
    } else if name == "sen-plate" {
        (
            SenScene::at(f).rate_free()?,
            sen::TITLE.to_string(),
            "sen::SenScene::rate_free",
        )
    } else if name == "jenq-shah-beam" {
        (
            BeamScene::at(f).rate_free()?,
            jenq_shah::TITLE.to_string(),
            "jenq_shah::BeamScene::rate_free",
        )
    } else if let Some(beta) = aa_beta(name) {
        let others: Vec<&str> = NAMES
            .iter()
            .filter(|n| n.starts_with(AA_PREFIX) && **n != name)
            .copied()
            .collect();
        let title = format!("{}, beta = {beta} deg", aa_plate::TITLE);
        let mut s = AaScene {
            orientation: Orientation::LoadOnAxis,
            ..AaScene::at(f, beta)
        }
        .rate_free()?;
        s.comment(
            "lattice",
            format!(
                "The plate turned 45 deg on the lattice: loading axis e_L = +y (the pins on the\n\
                 lattice's y axis), the crack at beta from +x; the box is the plate's diagonal\n\
                 and the [[remove]] half-planes cut the plate from it.\n\
                 The other crack angles: {}.",
                others.join(", ")
            ),
        );
        (s, title, "aa_plate::AaScene::rate_free")
    } else {
        return Err(Error::UnknownCase {
            name: name.to_string(),
            known: NAMES.join(", "),
        });
    };
    s.file = format!("<case {name} ({})>", f.name());
    s.comment(
        "",
        format!(
            "{title}, {fid} fidelity.\n\
             Written by `nlbm case {name} --fidelity {fid}` from nlbm_cases::{source}; SI units.",
            fid = f.name()
        ),
    );
    Ok(s)
}

/// Scene text of a built-in case: [`scene`] written by
/// [`Scene::to_toml`].
///
/// # Errors
/// As [`scene`].
pub fn scene_text(name: &str, f: Fidelity) -> Result<String, Error> {
    Ok(scene(name, f)?.to_toml())
}
