"""`nlbm.verify` gates as `nlbm verify` does, and the example script runs."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import nlbm
from conftest import ROOT


def test_verify_returns_the_verdicts_a_notebook_gates_on(tmp_path: Path):
    v = nlbm.verify(fidelity="quick", cases=["poisson-block"], out=tmp_path / "report")
    assert v["fidelity"] == "quick"
    assert [c["name"] for c in v["cases"]] == ["poisson-block"]
    checks = v.checks
    assert len(checks) >= 3
    # every verdict judged again here from its numbers: a "near" gate is met
    # when |m - r| <= abs_floor or |m - r| / max(|m|, |r|) <= rel, a "below"
    # gate when m < r; a gate without a measurement (its run failed) is
    # missed and says why
    def met(c) -> bool:
        m, r = c["measured"], c["reference"]
        if m is None or r is None:
            assert c["failure"], c
            return False
        if c["judgement"] == "below":
            return m < r
        d, tol = abs(m - r), c["tolerance"]
        return d <= tol["abs_floor"] or (max(abs(m), abs(r)) > 0 and d / max(abs(m), abs(r)) <= tol["rel"])

    for c in checks:
        gap = c["known_gap"] is not None
        want = {(True, False): "pass", (False, False): "fail",
                (False, True): "known_gap", (True, True): "unexpected_pass"}[(met(c), gap)]
        assert c["verdict"] == want, c
    assert {c["judgement"] for c in checks} == {"near", "below"}
    assert v.passed == (not v.failures())
    # the quick Poisson block meets its gates (they are cargo test's too)
    assert v.passed, [c["quantity"] for c in v.failures()]
    assert (tmp_path / "report" / "results.json").is_file()
    assert (tmp_path / "report" / "report.md").is_file()


def test_verify_refuses_an_unknown_case():
    with pytest.raises(nlbm.Error, match="unknown case"):
        nlbm.verify(cases=["no-such-case"])


def test_the_example_script_draws_the_crack(tmp_path: Path):
    png = tmp_path / "sen.png"
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "python" / "sen_crack.py"), "--out", str(png)],
        capture_output=True, text=True, env=env, check=False, cwd=tmp_path,
    )
    assert p.returncode == 0, p.stderr
    assert "status fractured" in p.stdout, p.stdout
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
