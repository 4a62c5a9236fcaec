"""Runs the single-edge-notched plate rate-free and draws its crack.

    python examples/python/sen_crack.py [--fidelity quick|standard|paper] [--out sen_crack.png]

The built-in case `sen-plate` (the paper's SEN plate in tension, one linear
solve per bond-breaking event) runs through the Python package; the plot
shows each particle coloured by its damage (the broken fraction of its
bonds), and the load-displacement curve of the run.
"""

from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")  # files only: runs without a display
import matplotlib.pyplot as plt  # noqa: E402

import nlbm  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fidelity", default="quick", choices=["quick", "standard", "paper"])
    ap.add_argument("--out", default="sen_crack.png", help="the figure (PNG)")
    args = ap.parse_args()

    scene = nlbm.case("sen-plate", fidelity=args.fidelity)
    print(f"{scene.name}: {scene.particles()} particles")

    def progress(report):
        if report["stage"] == "event" and report["increment"] % 10 == 0:
            print(f"  event {report['increment']}: reaction {report['reaction'] / 1e3:.3f} kN")

    r = scene.run(progress=progress)
    print(f"status {r.status}: {r.summary['broken_in_run']} bonds broke, "
          f"peak reaction {r.summary['peak_reaction'] / 1e3:.3f} kN")

    x, damage = r.positions, r.damage
    fig, (ax, curve) = plt.subplots(1, 2, figsize=(10, 5))
    # the reference configuration: the crack is where the damage is
    dots = ax.scatter(
        x[:, 0] * 1e3, x[:, 1] * 1e3, c=damage, s=4, cmap="inferno_r", vmin=0.0, vmax=0.5
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title("damage at the end of the run")
    fig.colorbar(dots, ax=ax, label="damage [-]")
    h = r.history
    curve.plot(h["displacement"] * 1e3, h["reaction"] / 1e3, ".-")
    curve.set_xlabel("applied displacement [mm]")
    curve.set_ylabel("reaction [kN]")
    curve.set_title("rate-free events")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
