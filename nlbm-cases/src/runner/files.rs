//! Files written whole or not at all: every result file goes to a
//! temporary file in the same folder and is renamed into place.

use std::io::Write;
use std::path::Path;

/// Why a result file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// A file or folder could not be made or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: String,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// A JSON file that could not be serialised.
    #[error("{path}: {source}")]
    Json {
        /// The file.
        path: String,
        /// What serde_json said.
        #[source]
        source: serde_json::Error,
    },
    /// A `.vtu` file that could not be serialised.
    #[error("{path}: {message}")]
    Vtk {
        /// The file.
        path: String,
        /// What the VTK writer said.
        message: String,
    },
    /// A ParaView series frame that cannot be written.
    #[error("series {stem}: {problem}")]
    Series {
        /// The series.
        stem: String,
        /// What is wrong with the frame.
        problem: String,
    },
}

impl WriteError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.display().to_string(),
            source,
        }
    }
}

/// Writes `bytes` to `path` atomically: to a temporary file in the same
/// folder (made if missing), synced, then renamed into place, so a reader
/// never sees half a file.
///
/// # Errors
/// [`WriteError::Io`], with the path: the folder cannot be made, the
/// temporary file cannot be written or renamed. Check the folder's
/// permissions and free space.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| WriteError::io(dir, e))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.partial"));
    let mut f = std::fs::File::create(&tmp).map_err(|e| WriteError::io(&tmp, e))?;
    f.write_all(bytes)
        .and_then(|_| f.sync_all())
        .map_err(|e| WriteError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| WriteError::io(path, e))
}
