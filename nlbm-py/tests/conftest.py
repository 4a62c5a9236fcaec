"""Shared fixtures of the Python package's tests: the repository, the
`nlbm` command they compare with, and README's example plate."""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def nlbm_bin() -> Path:
    """The `nlbm` binary of this checkout (`cargo test --release
    --workspace` builds it; NLBM_BIN overrides)."""
    p = Path(os.environ.get("NLBM_BIN", ROOT / "target" / "release" / "nlbm"))
    if not p.is_file():
        pytest.fail(f"{p} not found: build it with `cargo build --release -p nlbm-verify`")
    return p


@pytest.fixture(scope="session")
def readme_plate() -> str:
    """The scene of README's example, taken from README.md itself."""
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```toml\n(.*?)```", text, re.S)
    assert blocks, "README.md has no TOML example"
    return blocks[0]


def run_cli(nlbm_bin: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(nlbm_bin), *args, "--quiet"], capture_output=True, text=True, check=False
    )


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """A CSV file of the runner as float columns (an empty cell is NaN)."""
    lines = path.read_text().splitlines()
    names = lines[0].split(",")
    rows = [[float(c) if c else np.nan for c in ln.split(",")] for ln in lines[1:]]
    data = np.array(rows, dtype=float).reshape(len(rows), len(names))
    return {n: data[:, i] for i, n in enumerate(names)}
