from pathlib import Path
from typing import Any, Iterable

from ._nlbm import Error as Error
from ._nlbm import Result as Result
from ._nlbm import Scene as Scene
from ._nlbm import SceneError as SceneError
from ._nlbm import SolveError as SolveError
from ._nlbm import case as case

class Verification(dict[str, Any]):
    """results.json as a dict; `checks` flattened, `passed` the verdict."""

    @property
    def checks(self) -> list[dict[str, Any]]: ...
    @property
    def passed(self) -> bool: ...
    def failures(self) -> list[dict[str, Any]]: ...

def verify(
    fidelity: str = "quick",
    cases: Iterable[str] | None = None,
    out: str | Path | None = None,
) -> Verification:
    """Runs the paper's benchmarks against their references (as `nlbm
    verify`) and returns the verdicts. Raises Error."""
