"""nlbm: the non-local lattice bond model of brittle fracture, from Python.

Read a scene (``Scene.from_file``, ``Scene.from_toml``) or take a built-in
case (``case``), run it (``Scene.run``), and read the result as NumPy
arrays (``Result.positions``, ``.displacements``, ``.damage``, ``.strain``,
``.stress``), its history (``Result.history``) and its summary
(``Result.summary``). ``verify`` runs the paper's benchmarks against their
references and returns the verdicts. SI units throughout; every scene key is
in docs/scenes.md, the API in docs/python.md.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable

from ._nlbm import Error, Result, Scene, SceneError, SolveError, case
from ._nlbm import _verify

__all__ = [
    "Error",
    "Result",
    "Scene",
    "SceneError",
    "SolveError",
    "Verification",
    "case",
    "verify",
]


class Verification(dict):
    """The results of ``verify``: results.json as a dict, with the checks
    flattened into ``checks`` and the run's verdict in ``passed``.

    Each entry of ``checks`` has ``case``, ``quantity``, ``unit``,
    ``measured``, ``reference``, ``tolerance`` (``{"abs_floor", "rel"}`` or
    None), ``judgement``, ``source``, ``reason``, ``failure`` (why the run
    behind it failed, or None), ``known_gap`` (the documented reason, or
    None) and ``verdict``: ``"pass"``, ``"fail"``, ``"known_gap"`` (missed
    as documented) or ``"unexpected_pass"`` (a known gap met: a failure, so
    that the list of known gaps stays true).
    """

    @property
    def checks(self) -> list[dict[str, Any]]:
        out = []
        for c in self["cases"]:
            for k in c["checks"]:
                # results.json leaves out an absent known gap
                out.append({"case": c["name"], "known_gap": None, **k})
        return out

    @property
    def passed(self) -> bool:
        """Whether no check fails the run: every check passed or is a known
        gap missed as expected."""
        return bool(self["passed"])

    def failures(self) -> list[dict[str, Any]]:
        """The checks that fail the run (``fail``, ``unexpected_pass``)."""
        return [c for c in self.checks if c["verdict"] in ("fail", "unexpected_pass")]


def verify(
    fidelity: str = "quick",
    cases: Iterable[str] | None = None,
    out: str | Path | None = None,
) -> Verification:
    """Runs the verification of ``nlbm verify``: each case of the paper at
    ``fidelity`` (``"quick"``, ``"standard"`` or ``"paper"``) against its
    analytic, FEM or LEFM reference.

    cases: the case names to run (``poisson-block``, ``block-hole``,
        ``sen-plate``, ``jenq-shah-beam``, ``aa-plate``,
        ``lattice-orientation``, ``stability``; all when None). The quick
        fidelity of every case takes minutes.
    out: a folder for the report (results.json, CSV tables, figures,
        report.md); None: nothing is kept.

    Returns a ``Verification``; gate on ``.passed`` or inspect
    ``.checks``. Raises ``Error`` for an unknown case or fidelity, or a
    report that cannot be written.
    """
    names = None if cases is None else [str(c) for c in cases]
    return Verification(_verify(fidelity, names, None if out is None else str(out)))
