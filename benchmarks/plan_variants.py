"""The perturbed plants of docs/plants.md, each planned from scratch: the Westinghouse plan
with its plant changed by one tolerance, the answer (planned and verified, or infeasible and
why) and the planning time of each.

    .venv/bin/python benchmarks/plan_variants.py [NAME ...] [--out DIR] [--candidates N]

NAME is one of VARIANTS (default: all). ``--candidates N`` sets the search's budget
(``search.candidates``; default: the plan's): a variant that spends it is recorded as no
plan within the budget (``budget_spent``), not as infeasible. Each variant's plant and
plan are written into DIR/NAME/ (default: a temporary folder), planned there by `dampath
plan`, and its row is added to benchmarks/results/plan_variants/plan_variants.json (a
row of the same name replaced), a results folder of kind ``bench`` beside ``make
bench``'s, written atomically.

The mount moves in the world frame (m) or turns about the world's z at its base (rad). The
channel head's bores pass through the bowl's centre (docs/scene.md), so a bore's axis
"moved by 10 mm" is its axis turned about the bowl's centre until its mouth, at the bowl's
inner radius, has moved 10 mm sideways (in azimuth): the seat then moves about 12 mm.
"""

from __future__ import annotations

import json
import math
import sys
import tempfile
import time
from pathlib import Path

import yaml

from dampath.cli import main as dampath
from dampath.results import result_folder

ROOT = Path(__file__).resolve().parents[1]
PLAN = ROOT / "configs" / "plans" / "westinghouse_51.yaml"
PLANT = ROOT / "configs" / "plants" / "westinghouse_51.yaml"
RESULTS = ROOT / "benchmarks" / "results" / "plan_variants"  # a results folder of kind bench
BOWL_RADIUS = 1.65  # m, the preset's bowl.inner_radius

#: name -> (what, the change: ("base_xyz", axis, m) | ("base_yaw", rad) | (bore, m sideways))
VARIANTS: dict[str, tuple[str, tuple]] = {
    "mount_x_minus_20mm": ("mount -20 mm in x", ("base_xyz", 0, -0.020)),
    "mount_x_plus_20mm": ("mount +20 mm in x", ("base_xyz", 0, 0.020)),
    "mount_y_minus_20mm": ("mount -20 mm in y", ("base_xyz", 1, -0.020)),
    "mount_y_plus_20mm": ("mount +20 mm in y", ("base_xyz", 1, 0.020)),
    "mount_z_minus_20mm": ("mount -20 mm in z (away from the tube sheet)", ("base_xyz", 2, -0.020)),
    "mount_z_plus_20mm": ("mount +20 mm in z", ("base_xyz", 2, 0.020)),
    "mount_yaw_minus_2deg": ("mount yawed -2 deg", ("base_yaw", math.radians(-2.0))),
    "mount_yaw_plus_2deg": ("mount yawed +2 deg", ("base_yaw", math.radians(2.0))),
    "nozzle_minus_10mm": ("nozzle's axis -10 mm (azimuth)", ("nozzle", -0.010)),
    "nozzle_plus_10mm": ("nozzle's axis +10 mm (azimuth)", ("nozzle", 0.010)),
    "manway_minus_10mm": ("manway's axis -10 mm (azimuth)", ("manway", -0.010)),
    "manway_plus_10mm": ("manway's axis +10 mm (azimuth)", ("manway", 0.010)),
}


def perturbed(change: tuple) -> dict:
    """The preset's scene data with ``change`` applied."""
    data = yaml.safe_load(PLANT.read_text())
    if change[0] == "base_xyz":
        _, axis, metres = change
        data["robot"]["base_xyz"][axis] += metres
    elif change[0] == "base_yaw":
        data["robot"]["base_rpy"][2] += change[1]
    else:
        bore, metres = change
        data["geometry"][bore]["azimuth"] += metres / BOWL_RADIUS
    return data


def run(name: str, folder: Path, budget: int | None = None) -> dict:
    what, change = VARIANTS[name]
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "plant.yaml").write_text(yaml.safe_dump(perturbed(change), sort_keys=False))
    plan = yaml.safe_load(PLAN.read_text())
    plan["scene"] = "plant.yaml"
    plan["ik"] = str((PLAN.parent / plan["ik"]).resolve())  # the plan's own IK file
    if budget is not None:
        plan.setdefault("search", {})["candidates"] = budget
    (folder / "plan.yaml").write_text(yaml.safe_dump(plan, sort_keys=False))
    began = time.monotonic()
    code = dampath(["plan", str(folder / "plan.yaml"), "--out", str(folder / "job"), "--quiet"])
    seconds = time.monotonic() - began
    record = json.loads((folder / "job" / "plan.json").read_text())
    return {
        "name": name,
        "what": what,
        "exit": code,
        "ok": record["ok"],
        "blocked": record.get("blocked"),
        "budget_spent": record.get("budget_spent", False),
        "budget": budget,
        "choice": record.get("choice"),
        "candidates": len(record["candidates"]),
        "verification": record.get("verification"),
        "planning_s": round(seconds, 1),
    }


def main(argv: list[str]) -> None:
    out, budget = None, None
    if "--out" in argv:
        k = argv.index("--out")
        out = Path(argv[k + 1])
        argv = argv[:k] + argv[k + 2 :]
    if "--candidates" in argv:
        k = argv.index("--candidates")
        budget = int(argv[k + 1])
        argv = argv[:k] + argv[k + 2 :]
    unknown = [a for a in argv if a not in VARIANTS]
    if unknown:
        raise SystemExit(f"unknown variant {unknown[0]!r}: one of {', '.join(VARIANTS)}")
    table = RESULTS / "plan_variants.json"
    rows = json.loads(table.read_text()) if table.exists() else []
    with tempfile.TemporaryDirectory() as scratch:
        for name in argv or list(VARIANTS):
            row = run(name, (out or Path(scratch)) / name, budget)
            rows = [r for r in rows if r["name"] != name] + [row]
            with result_folder(RESULTS, "bench", writes=("plan_variants.json",)) as staging:
                (staging / "plan_variants.json").write_text(json.dumps(rows, indent=1) + "\n")
            answer = "planned" if row["ok"] else f"infeasible ({row['blocked']})"
            if row["budget_spent"]:
                answer = f"no plan within {budget} candidates ({row['blocked']})"
            print(f"{name}: {answer} in {row['planning_s']:.0f} s", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
