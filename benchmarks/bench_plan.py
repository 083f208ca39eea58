"""How long `dampath plan` takes, by phase: screening (IK at the take poses), stages (the
job's own stages at the screening rate), transfers (OMPL and their runs), verification (both
jobs at the job's rate by both methods); and the whole, against the issue's 10 minutes per
preset on this machine.

    .venv/bin/python benchmarks/bench_plan.py [PLAN.yaml ...]

Writes benchmarks/results/plan_times/plan_times.json (a results folder of kind ``bench``,
beside ``make bench``'s, written atomically); prints one line per plan. Default: the shipped
plans of configs/plans/. A plan is timed as the command runs it, its files written into a
temporary folder.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

from dampath.config import load
from dampath.plan import PlanConfig
from dampath.plan_files import write_plan
from dampath.plan_mount import nearest, place
from dampath.results import result_folder

ROOT = Path(__file__).resolve().parents[1]
BUDGET_S = 600.0  # the target per preset, install and removal, verification included


def time_plan(path: Path) -> dict:
    began = time.monotonic()
    config = load(PlanConfig, path)
    planning, outcome = place(nearest(config, path))
    with tempfile.TemporaryDirectory() as folder:
        write_plan(Path(folder), Path(folder), planning, outcome)
    total = time.monotonic() - began
    return {
        "plan": str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path),
        "ok": outcome.ok,
        "candidates": len(outcome.candidates),
        "mounts": len(outcome.mounts) or 1,
        "budget_spent": outcome.budget_spent,
        "phases_s": {k: round(v, 1) for k, v in outcome.phases.items()},
        "total_s": round(total, 1),
        "ratio_to_budget": round(total / BUDGET_S, 2),
    }


def answer(row: dict) -> str:
    if row["ok"]:
        return "planned"
    return "no plan within the search's budget" if row["budget_spent"] else "infeasible"


def main(argv: list[str]) -> None:
    paths = [Path(a).resolve() for a in argv] or sorted((ROOT / "configs" / "plans").glob("*.yaml"))
    rows = []
    for path in paths:
        row = time_plan(path)
        rows.append(row)
        phases = ", ".join(f"{k} {v:.0f} s" for k, v in row["phases_s"].items())
        print(
            f"{row['plan']}: {answer(row)} in {row['total_s']:.0f} s "
            f"({row['ratio_to_budget']:.2f}x the 600 s budget; {phases}; "
            f"{row['candidates']} candidates)",
            flush=True,
        )
    out = ROOT / "benchmarks" / "results" / "plan_times"
    with result_folder(out, "bench", writes=("plan_times.json",)) as staging:
        (staging / "plan_times.json").write_text(json.dumps(rows, indent=1) + "\n", "utf-8")


if __name__ == "__main__":
    main(sys.argv[1:])
