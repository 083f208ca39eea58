"""Figures of a simulated run, from its :class:`~dampath.simulate.Run` data (PNG files).

- ``joints.png`` (the paper's Fig. 4): every joint's trajectory with its limits;
- ``working_set.png`` (Fig. 5): the active rows over time and their multipliers;
- ``clearance.png``: the smallest distance to each scene part over time, with d_s.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from dampath.robots.robot import Robot  # noqa: E402
from dampath.simulate import Run  # noqa: E402

STYLES = {"qp": "-", "working-set": "--"}


def joints(runs: list[Run], robot: Robot, path: Path) -> None:
    """One panel per joint (paper numbering), rad or m, limits dashed red."""
    order = np.argsort(robot.joint_numbers)
    fig, axes = plt.subplots(4, 2, figsize=(11, 10), sharex=True)
    for ax, k in zip(axes.ravel(), order, strict=True):
        unit = "m" if robot.is_prismatic[k] else "rad"
        for run in runs:
            times = np.concatenate([[0.0], run.times])
            ax.plot(times, run.q[:, k], STYLES[run.method], label=run.method)
        for bound in (robot.limits.lower[k], robot.limits.upper[k]):
            ax.axhline(bound, color="tab:red", linestyle=":", linewidth=1)
        ax.set_title(f"joint {robot.joint_numbers[k]} ({robot.joint_names[k]})", fontsize=9)
        ax.set_ylabel(unit)
    axes[0, 0].legend(fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.suptitle("Joint trajectories and limits")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def working_set(runs: list[Run], path: Path) -> None:
    """Top: the rows active at each tick (id and name); bottom: their multipliers (the QP's
    z, mu_W)."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(11, 7), sharex=True)
    names = {
        i: name
        for run in runs
        for ids, labels in zip(run.active, run.active_names, strict=True)
        for i, name in zip(ids, labels, strict=True)
    }
    ids = sorted(names)
    row = {i: r for r, i in enumerate(ids)}
    for run in runs:
        points = [
            (t, row[i], m)
            for t, a, mu in zip(run.times, run.active, run.multipliers, strict=True)
            for i, m in zip(a, mu, strict=True)
        ]
        if not points:
            continue
        t, r, m = (np.array(v) for v in zip(*points, strict=True))
        top.scatter(t, r, s=4, marker="|" if run.method == "qp" else "_", label=run.method)
        for i in ids:
            pick = r == row[i]
            bottom.plot(t[pick], m[pick], ".", markersize=2, label=f"{run.method}: {i}")
    top.set_yticks(range(len(ids)), [f"{i} {names.get(i, '')}" for i in ids], fontsize=7)
    top.set_title("Working set (active rows; ids 1..16 are the joint limits of eq. 16)")
    top.legend(fontsize=8)
    bottom.set_ylabel("multiplier")
    bottom.set_xlabel("time (s)")
    bottom.set_title("Lagrange multipliers of the active rows (>= 0 holds the row)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def clearance(runs: list[Run], safety: float, detection: float, path: Path) -> None:
    """Smallest distance (m) per scene part over time (one colour per part, one line style
    per method), d_s dotted. Shown up to the detection distance: beyond it the distance
    engine keeps a lower bound only (docs/scene.md), drawn as the detection distance."""
    fig, ax = plt.subplots(figsize=(11, 5))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for run in runs:
        for k, (part, values) in enumerate(run.clearance_by_part.items()):
            label = part if run is runs[0] else None
            color = colors[k % len(colors)]
            shown = np.minimum(values, detection)
            ax.plot(run.times, shown, STYLES[run.method], color=color, label=label)
    ax.axhline(safety, color="black", linestyle=":", label="safety distance d_s")
    ax.axhspan(detection, 1.2 * detection, color="0.92", label="beyond the detection distance")
    ax.set_ylim(0.0, 1.2 * detection)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("clearance (m)")
    methods = ", ".join(f"{r.method} '{STYLES[r.method]}'" for r in runs)
    ax.set_title(f"Smallest distance to each scene part ({methods})")
    ax.legend(fontsize=7, ncol=4, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def all_figures(runs: list[Run], robot: Robot, safety: float, detection: float, out: Path) -> None:
    """joints.png, working_set.png and clearance.png in ``out``; ``safety`` and
    ``detection`` the distances d_s and d_detect (m)."""
    joints(runs, robot, out / "joints.png")
    working_set(runs, out / "working_set.png")
    clearance(runs, safety, detection, out / "clearance.png")
