"""Type stubs of the extension module nlbm._nlbm (re-exported by nlbm)."""

from os import PathLike
from typing import Any, Callable, Literal

import numpy as np
import numpy.typing as npt

_Path = str | PathLike[str]
Fidelity = Literal["quick", "standard", "paper"]

class Error(Exception):
    """Base class of nlbm's errors: a run that cannot start or cannot
    write, a verification that cannot run."""

class SceneError(Error):
    """A scene that cannot be read or built: the message names the file,
    the line, the key, the value and the allowed range."""

class SolveError(Error):
    """The solver failed; `result` holds the last finite state."""

    result: Result

class Scene:
    """A scene read and checked: lattice, material, cracks, supports,
    loads, solver and output (every key in docs/scenes.md)."""

    @staticmethod
    def from_file(path: _Path) -> Scene:
        """Reads a scene file (TOML, SI units). Raises SceneError."""
    @staticmethod
    def from_toml(text: str, name: str = "<string>") -> Scene:
        """Reads a scene from TOML text; `name` stands for the file in
        messages. Raises SceneError."""
    def to_toml(self) -> str:
        """The scene as TOML text."""
    @property
    def name(self) -> str:
        """The file name, as messages give it."""
    @property
    def dimension(self) -> int:
        """2 or 3."""
    @property
    def spacing(self) -> float:
        """Lattice spacing 2R [m]."""
    @property
    def cells(self) -> int:
        """Cells of the lattice's box [-] (an upper bound of the particles)."""
    @property
    def memory_estimate(self) -> int:
        """Estimated peak memory of a run [bytes]."""
    @property
    def fracture(self) -> bool:
        """Whether bonds can break."""
    def particles(self) -> int:
        """Particles of the built lattice [-] (builds it, without the solve).
        Raises SceneError."""
    def run(
        self,
        threads: int | None = None,
        progress: Callable[[dict[str, Any]], bool | None] | None = None,
        checkpoint: _Path | None = None,
        out: _Path | None = None,
    ) -> Result:
        """Runs the scene with the GIL released and returns its Result.

        threads: worker threads (None: all cores); results do not depend on it.
        progress: called with one dict per report ('stage': 'start', 'status',
            'increment', 'event' or 'solved', with the numbers of the command
            line's progress line); returning False stops the run cleanly.
        checkpoint: a checkpoint.bin of an earlier run of this loading scene
            to continue from.
        out: a folder for the files of `nlbm run --out` (None: nothing written).

        Raises SceneError, SolveError (with `.result`), Error; KeyboardInterrupt
        on Ctrl-C after the state so far is written to `out`.
        """

class Result:
    """The result of a run: the final state, the history and the summary."""

    @property
    def dimension(self) -> int:
        """2 or 3."""
    @property
    def particles(self) -> int:
        """Particles [-]."""
    @property
    def status(self) -> str:
        """'converged', 'not converged', 'loaded', 'fractured',
        'interrupted' or 'failed'."""
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """Reference positions, shape (N, D) [m]."""
    @property
    def displacements(self) -> npt.NDArray[np.float64] | None:
        """Displacements, shape (N, D) [m]; None for a non-finite state."""
    @property
    def damage(self) -> npt.NDArray[np.float64] | None:
        """Broken fraction of each particle's bonds, shape (N,) [-]."""
    @property
    def strain(self) -> npt.NDArray[np.float64] | None:
        """Least-squares strain, shape (N, 3) or (N, 6) [-] (tensor_columns)."""
    @property
    def stress(self) -> npt.NDArray[np.float64] | None:
        """Hooke's-law stress of the strain, shape (N, 3) or (N, 6) [Pa]."""
    @property
    def tensor_columns(self) -> list[str]:
        """'xx', 'yy', 'xy' in 2D; 'xx', 'yy', 'zz', 'yz', 'xz', 'xy' in 3D."""
    @property
    def history(self) -> dict[str, npt.NDArray[Any]]:
        """history.csv by column: counts int64, the rest float64 (an empty
        cell is NaN); units in summary['units']."""
    @property
    def crack_paths(self) -> list[dict[str, Any]] | None:
        """Tracked crack paths (crack_paths.csv), None when not tracked: per
        path 'kind' ('pre_crack' or 'tip'), 'active' (bool, None for a
        pre-crack) and 'points', shape (k, 2) [m]."""
    @property
    def summary(self) -> dict[str, Any]:
        """summary.json as a dict."""
    def write(self, out: _Path) -> None:
        """Writes the files of `nlbm run --out` into `out` (no checkpoint).
        Raises Error."""

def case(name: str, fidelity: Fidelity = "quick") -> Scene:
    """A built-in case as a Scene ('poisson-block', 'block-hole',
    'sen-plate', 'jenq-shah-beam', 'aa-plate-beta-BETA'). Raises SceneError."""

def _verify(
    fidelity: str = "quick", cases: list[str] | None = None, out: str | None = None
) -> dict[str, Any]: ...
