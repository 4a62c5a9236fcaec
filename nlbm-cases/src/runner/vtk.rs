//! ParaView output: the particles of a run as a `.vtu` unstructured grid of
//! vertex cells with point data `displacement` [m], `strain` [-] (the
//! least-squares strain), `stress` [Pa] (Hooke's law of that strain) and
//! `damage` [-]; and a loading run as a time series (`.pvd` collection of one
//! `.vtu` per kept increment, with `displacement` and `damage`). 2D lattices
//! are written in the z = 0 plane.

use super::files::{write_atomic, WriteError};
use nlbm_core::material::{hooke_stress, Elastic, Section};
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::Snapshot;
use std::path::Path;
use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataSet, UnstructuredGridPiece, Version,
    VertexNumbers, Vtk,
};

/// Pads a `D`-vector to three components (2D in the z = 0 plane).
fn pad(v: &[f64]) -> [f64; 3] {
    std::array::from_fn(|d| v.get(d).copied().unwrap_or(0.0))
}

/// Serialises the particles of `model` with the given point data to `path`.
fn write_points<const D: usize>(
    path: &Path,
    model: &Model<D>,
    point: Vec<Attribute>,
) -> Result<(), WriteError>
where
    Dim<D>: Space<D>,
{
    let n = model.len();
    let points: Vec<f64> = (0..n)
        .flat_map(|i| pad(&model.lattice.position(i)))
        .collect();
    let vtk = Vtk {
        version: Version::new_xml(1, 0),
        title: String::from("nlbm particles"),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::inline(UnstructuredGridPiece {
            points: points.into(),
            cells: Cells {
                cell_verts: VertexNumbers::XML {
                    connectivity: (0..n as u64).collect(),
                    offsets: (1..=n as u64).collect(),
                },
                types: vec![CellType::Vertex; n],
            },
            data: Attributes {
                point,
                cell: vec![],
            },
        }),
    };
    let mut buf = Vec::new();
    vtk.write_xml(&mut buf).map_err(|e| WriteError::Vtk {
        path: path.display().to_string(),
        message: format!("{e:?}"),
    })?;
    write_atomic(path, &buf)
}

/// Writes the state of a run to `path` (`.vtu`), atomically.
///
/// # Errors
/// An I/O or serialisation error, with the path.
pub fn write_vtu<const D: usize>(
    path: &Path,
    model: &Model<D>,
    state: &State<D>,
    elastic: &Elastic,
    section: Section,
) -> Result<(), WriteError>
where
    Dim<D>: Space<D>,
{
    let n = model.len();
    let mut disp = Vec::with_capacity(3 * n);
    let mut strain = Vec::with_capacity(9 * n);
    let mut stress = Vec::with_capacity(9 * n);
    let mut damage = Vec::with_capacity(n);
    for i in 0..n {
        disp.extend(pad(&state.u[i]));
        let e = &state.strain[i];
        let s = hooke_stress(elastic, section, e);
        for p in 0..3 {
            for q in 0..3 {
                let get = |t: &Tensor<D>| if p < D && q < D { t[p][q] } else { 0.0 };
                strain.push(get(e));
                stress.push(get(&s));
            }
        }
        damage.push(state.damage(model, i));
    }
    write_points(
        path,
        model,
        vec![
            Attribute::vectors("displacement").with_data(disp),
            Attribute::tensors("strain").with_data(strain),
            Attribute::tensors("stress").with_data(stress),
            Attribute::scalars("damage", 1).with_data(damage),
        ],
    )
}

/// One frame of a series: the applied displacement [m] used as the frame's
/// time, and the fields kept by the loading run.
pub struct Frame<'a, const D: usize> {
    /// Applied displacement at the frame [m] (ParaView's time axis).
    pub applied: f64,
    /// The kept fields.
    pub snapshot: &'a Snapshot<D>,
}

/// Writes a loading run as a ParaView time series: `<dir>/<stem>.pvd` listing
/// `<dir>/<stem>/<stem>_<increment>.vtu` per frame (point data
/// `displacement` [m] and `damage` [-]; the time of a frame is the applied
/// displacement in metres). Returns the `.pvd` path. Every file is written
/// atomically, the collection last, so a `.pvd` never names a missing frame.
///
/// # Errors
/// An I/O or serialisation error with the path; frames whose fields are not
/// the model's size or hold a non-finite value are refused by name.
pub fn write_series<const D: usize>(
    dir: &Path,
    stem: &str,
    model: &Model<D>,
    frames: &[Frame<'_, D>],
) -> Result<std::path::PathBuf, WriteError>
where
    Dim<D>: Space<D>,
{
    let n = model.len();
    let mut entries = String::new();
    for f in frames {
        let s = f.snapshot;
        if s.displacement.len() != n || s.damage.len() != n {
            return Err(WriteError::Series {
                stem: stem.to_string(),
                problem: format!(
                    "frame at increment {} holds {} displacements and {} damage values for {n} particles",
                    s.increment,
                    s.displacement.len(),
                    s.damage.len()
                ),
            });
        }
        let finite = f.applied.is_finite()
            && s.damage.iter().all(|d| d.is_finite())
            && s.displacement.iter().flatten().all(|u| u.is_finite());
        if !finite {
            return Err(WriteError::Series {
                stem: stem.to_string(),
                problem: format!(
                    "frame at increment {} holds a non-finite value; not written",
                    s.increment
                ),
            });
        }
        let rel = format!("{stem}/{stem}_{:07}.vtu", s.increment);
        let disp: Vec<f64> = s.displacement.iter().flat_map(|u| pad(u)).collect();
        write_points(
            &dir.join(&rel),
            model,
            vec![
                Attribute::vectors("displacement").with_data(disp),
                Attribute::scalars("damage", 1).with_data(s.damage.clone()),
            ],
        )?;
        entries.push_str(&format!(
            "    <DataSet timestep=\"{:e}\" part=\"0\" file=\"{rel}\"/>\n",
            f.applied
        ));
    }
    let pvd = format!(
        "<?xml version=\"1.0\"?>\n<!-- nlbm loading run: time = applied displacement [m] -->\n\
         <VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n{entries}  </Collection>\n</VTKFile>\n"
    );
    let path = dir.join(format!("{stem}.pvd"));
    write_atomic(&path, pvd.as_bytes())?;
    Ok(path)
}
