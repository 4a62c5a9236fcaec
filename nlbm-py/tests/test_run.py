"""The Python package against the command line: the same scenes give the
same numbers to the last digit, stops and errors behave as documented."""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest

import nlbm
from conftest import read_csv, run_cli

# columns of particles.csv by field, for a 2D scene
TENSOR_2D = ["xx", "yy", "xy"]


def assert_same_bits(a: np.ndarray, b: np.ndarray, what: str) -> None:
    """Equal to the last digit: the files print every float in its
    shortest round-trip form, so parsing them gives back the exact bits;
    NaN (an empty cell) matches NaN."""
    assert a.shape == b.shape, f"{what}: shape {a.shape} vs {b.shape}"
    same = (a == b) | (np.isnan(a) & np.isnan(b))
    assert same.all(), f"{what}: {np.count_nonzero(~same)} values differ"


def test_readme_plate_matches_nlbm_run(tmp_path: Path, nlbm_bin: Path, readme_plate: str):
    scene_file = tmp_path / "plate.toml"
    scene_file.write_text(readme_plate)
    scene = nlbm.Scene.from_file(scene_file)
    assert scene.dimension == 2
    # 80 x 40 cells at 1 mm; the hole of radius 5 mm removes 80 of them
    assert scene.cells == 3200
    assert scene.particles() == 3120
    assert 0 < scene.memory_estimate < 1 << 30

    r = scene.run()
    assert r.status == "converged"
    assert r.particles == 3120
    assert r.positions.shape == (3120, 2)
    assert r.displacements.shape == (3120, 2)
    assert r.damage.shape == (3120,)
    assert r.strain.shape == (3120, 3) and r.stress.shape == (3120, 3)
    assert r.tensor_columns == TENSOR_2D
    # 100 MPa on the 40 mm x 1 mm right edge: the support carries 4.00 kN.
    # The solve stops at a relative residual of 1e-8; the unbalanced free
    # force it leaves is below sqrt(n) times that of the load norm
    # (n = 6240 components, sqrt(n) = 79), so 1e-5 of the load bounds it.
    rx, ry = r.summary["support_reaction"]
    assert abs(rx + 4000.0) <= 1e-5 * 4000.0, rx
    assert abs(ry) <= 1e-5 * 4000.0, ry
    assert r.summary["units"]["support_reaction"] == "N"

    out = tmp_path / "cli"
    p = run_cli(nlbm_bin, "run", str(scene_file), "--out", str(out))
    assert p.returncode == 0, p.stderr
    csv = read_csv(out / "particles.csv")
    assert_same_bits(r.positions, np.column_stack([csv["x"], csv["y"]]), "positions")
    assert_same_bits(r.displacements, np.column_stack([csv["ux"], csv["uy"]]), "displacements")
    assert_same_bits(r.damage, csv["damage"], "damage")
    assert_same_bits(r.strain, np.column_stack([csv["e" + c] for c in TENSOR_2D]), "strain")
    assert_same_bits(r.stress, np.column_stack([csv["s" + c] for c in TENSOR_2D]), "stress")
    # the summary is the file's, but for what depends on the run itself
    cli = json.loads((out / "summary.json").read_text())
    ours = dict(r.summary)
    for s in (cli, ours):
        for k in ("wall_seconds", "threads", "scene"):
            s.pop(k)
    assert ours == cli


@pytest.fixture(scope="module")
def sen_cli(tmp_path_factory, nlbm_bin: Path) -> Path:
    """`nlbm case sen-plate` (quick, rate-free events) into a folder."""
    out = tmp_path_factory.mktemp("sen") / "cli"
    p = run_cli(nlbm_bin, "case", "sen-plate", "--out", str(out))
    assert p.returncode == 0, p.stderr
    return out


def test_sen_case_has_the_command_lines_history_bit_for_bit(tmp_path: Path, sen_cli: Path):
    scene = nlbm.case("sen-plate", fidelity="quick")
    reports = []
    r = scene.run(progress=reports.append)
    assert r.status == "fractured", r.summary["loading"]["stop"]
    want = read_csv(sen_cli / "history.csv")
    assert list(r.history) == list(want)
    for name, column in r.history.items():
        assert_same_bits(column.astype(float), want[name], f"history {name}")
    # progress: the start, one report per event (event 0, the unit solve,
    # is a history row only), the end
    events = [d for d in reports if d["stage"] == "event"]
    assert len(events) == len(want["increment"]) - 1
    assert [d["increment"] for d in events] == list(range(1, len(events) + 1))
    assert reports[0]["stage"] == "start" and reports[-1]["stage"] == "solved"
    assert reports[0]["particles"] == r.particles
    # the last event's numbers are the history's last row
    assert events[-1]["reaction"] == want["reaction"][-1]
    assert events[-1]["broken_in_run"] == r.summary["broken_in_run"]
    # written out, the same files as the command line's
    r.write(tmp_path / "py")
    for f in ("history.csv", "particles.csv"):
        assert (tmp_path / "py" / f).read_bytes() == (sen_cli / f).read_bytes(), f


def test_a_tracked_run_gives_the_command_lines_crack_paths(
    tmp_path: Path, sen_cli: Path, nlbm_bin: Path
):
    # the quick SEN plate with tracked crack paths
    text = (sen_cli / "scene.toml").read_text()
    at = text.index("fracture_energy")
    eol = text.index("\n", at) + 1
    scene_file = tmp_path / "tracked.toml"
    scene_file.write_text(text[:eol] + 'crack_path = "tracked"\n' + text[eol:])
    r = nlbm.Scene.from_file(scene_file).run()
    assert r.summary["physics"]["crack_path"]["kind"] == "tracked"
    out = tmp_path / "cli"
    p = run_cli(nlbm_bin, "run", str(scene_file), "--out", str(out))
    assert p.returncode == 0, p.stderr
    rows = (out / "crack_paths.csv").read_text().splitlines()
    assert rows[0] == "path,kind,active,point,x,y"
    cells = [row.split(",") for row in rows[1:]]
    paths = r.crack_paths
    assert [p["kind"] for p in paths] == ["pre_crack", "tip", "tip"]
    for k, path in enumerate(paths):
        mine = [c for c in cells if c[0] == str(k)]
        assert path["kind"] == mine[0][1]
        assert path["active"] == {"1": True, "0": False, "": None}[mine[0][2]]
        want = np.array([[float(c[4]), float(c[5])] for c in mine])
        assert_same_bits(path["points"], want, f"path {k}")
    # the notch's tip grew to the far edge (x = 0.1 m) and stopped there
    grown = max(paths[1:], key=lambda p: len(p["points"]))
    assert tuple(grown["points"][0]) == (0.05, 0.15) and grown["active"] is False
    assert grown["points"][-1][0] >= 0.1 - 0.5 * 0.1 / 24
    # a run that does not track has none
    assert nlbm.case("sen-plate").run().crack_paths is None


def test_a_callback_answering_false_after_ten_events_leaves_a_consistent_result(sen_cli: Path):
    def stop_after_ten(d):
        if d["stage"] == "event":
            return d["increment"] < 10

    r = nlbm.case("sen-plate").run(progress=stop_after_ten)
    assert r.status == "interrupted"
    assert r.summary["interrupted"] is True
    h = r.history
    # events 0..10: the uninterrupted run's first eleven rows, bit for bit
    assert list(h["increment"]) == list(range(11))
    full = read_csv(sen_cli / "history.csv")
    for name, column in h.items():
        assert_same_bits(column.astype(float), full[name][:11], f"history {name}")
    # the state is that of event 10: finite, its broken bonds those counted
    assert np.isfinite(r.displacements).all() and np.isfinite(r.stress).all()
    # history's broken_bonds counts the pre-crack's cut bonds too
    assert r.summary["broken_bonds"] == h["broken_bonds"][-1]
    assert r.summary["broken_bonds"] == r.summary["pre_crack_bonds"] + r.summary["broken_in_run"]
    assert r.summary["broken_in_run"] > 0
    assert (r.damage > 0).any()


def test_one_and_two_threads_give_the_same_bits():
    scene = nlbm.case("sen-plate")
    a, b = scene.run(threads=1), scene.run(threads=2)
    assert a.summary["threads"] == 1 and b.summary["threads"] == 2
    for f in ("displacements", "damage", "strain", "stress"):
        assert_same_bits(getattr(a, f), getattr(b, f), f)
    for name in a.history:
        assert_same_bits(a.history[name].astype(float), b.history[name].astype(float), name)


def cli_message(nlbm_bin: Path, scene_file: Path, out: Path) -> str:
    p = run_cli(nlbm_bin, "run", str(scene_file), "--out", str(out))
    assert p.returncode == 2, p.stderr
    prefix = "nlbm run: "
    assert p.stderr.startswith(prefix), p.stderr
    return p.stderr[len(prefix):].strip()


@pytest.mark.parametrize(
    "old,new,says",
    [
        ("poisson_ratio = 0.3", "poison_ratio = 0.3", "did you mean `poisson_ratio`?"),
        ("poisson_ratio = 0.3", "poisson_ratio = -0.9", "unstable below nu = -0.8777"),
    ],
)
def test_bad_scenes_raise_scene_error_with_the_command_lines_message(
    tmp_path: Path, nlbm_bin: Path, readme_plate: str, old: str, new: str, says: str
):
    assert old in readme_plate
    bad = tmp_path / "bad.toml"
    bad.write_text(readme_plate.replace(old, new, 1))
    with pytest.raises(nlbm.SceneError) as e:
        nlbm.Scene.from_file(bad).run()
    message = str(e.value)
    assert says in message
    assert message.startswith(f"{bad}:"), message  # file and line first
    assert message == cli_message(nlbm_bin, bad, tmp_path / "out")
    assert not (tmp_path / "out").exists()
    assert isinstance(e.value, nlbm.Error)


def test_unknown_case_and_fidelity_name_the_valid_ones():
    with pytest.raises(nlbm.SceneError, match="poisson-block"):
        nlbm.case("no-such-case")
    with pytest.raises(nlbm.SceneError, match="quick, standard or paper"):
        nlbm.case("sen-plate", fidelity="fast")


def test_an_exception_in_the_callback_reaches_the_caller():
    class Boom(Exception):
        pass

    def explode(d):
        if d["stage"] == "event" and d["increment"] == 3:
            raise Boom("from the callback")

    with pytest.raises(Boom, match="from the callback"):
        nlbm.case("sen-plate").run(progress=explode)


def test_ctrl_c_stops_the_run_writes_its_state_and_raises(tmp_path: Path):
    # SIGINT sent from the callback, as a terminal would. Python's handler
    # runs on the main thread, which the run leaves free and which looks
    # for signals every 50 ms: the callback waits for it (sleep releases the
    # GIL), so the run stops at this event and not a few later
    def interrupt(d):
        if d["stage"] == "event" and d["increment"] == 5:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.5)

    out = tmp_path / "stopped"
    # a process started in the background by a non-interactive shell (as
    # CI scripts are) inherits SIGINT ignored, and Python then installs no
    # handler: give it the one an interactive Python has
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            nlbm.case("sen-plate").run(progress=interrupt, out=out)
    finally:
        signal.signal(signal.SIGINT, previous)
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted"
    # stopped at the event of the signal, with a checkpoint there
    assert s["loading"]["increments"] == 5
    assert s["checkpoints"]["last_increment"] == 5
    assert (out / "checkpoint.bin").is_file()
    # and resumed from it, the run ends as an uninterrupted one
    whole = nlbm.case("sen-plate").run()
    resumed = nlbm.case("sen-plate").run(checkpoint=out / "checkpoint.bin")
    for name in whole.history:
        assert_same_bits(
            resumed.history[name].astype(float), whole.history[name].astype(float), name
        )
    assert_same_bits(resumed.displacements, whole.displacements, "displacements")


def test_zero_threads_is_an_error_and_writes_nothing(tmp_path: Path):
    with pytest.raises(nlbm.Error, match="at least 1 thread"):
        nlbm.case("sen-plate").run(threads=0, out=tmp_path / "x")
    assert not (tmp_path / "x").exists()


def test_a_scene_round_trips_through_toml(readme_plate: str):
    s = nlbm.Scene.from_toml(readme_plate, name="plate.toml")
    assert s.name == "plate.toml"
    assert s.to_toml() == readme_plate
    again = nlbm.Scene.from_toml(nlbm.case("sen-plate").to_toml())
    assert again.cells == nlbm.case("sen-plate").cells


def test_a_solver_failure_raises_solve_error_with_the_last_state(
    tmp_path: Path, nlbm_bin: Path, readme_plate: str
):
    # README's plate relaxed by ADR with 50 steps at most: far from its
    # tolerance, a failure (the command line exits 1) with results written
    short = readme_plate + "\n[solver]\nmax_steps = 50\n"
    scene = nlbm.Scene.from_toml(short, name="short.toml")
    with pytest.raises(nlbm.SolveError, match="no convergence after 50 steps") as e:
        scene.run(out=tmp_path / "py")
    r = e.value.result
    assert isinstance(r, nlbm.Result)
    assert r.status == "failed"
    assert r.summary["converged"] is False
    assert np.isfinite(r.displacements).all()
    assert (tmp_path / "py" / "particles.csv").is_file()
    f = tmp_path / "short.toml"
    f.write_text(short)
    p = run_cli(nlbm_bin, "run", str(f), "--out", str(tmp_path / "cli"))
    assert p.returncode == 1, p.stderr
    assert (tmp_path / "py" / "particles.csv").read_bytes() == (
        tmp_path / "cli" / "particles.csv"
    ).read_bytes()
