"""The report of a simulated run or a job: the summary, and the result files
trajectory.csv, trajectory.npz and summary.json (the checks after every tick are
:mod:`dampath.checks`', the figures :mod:`dampath.plots`')."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from dampath.checks import Verdict
from dampath.robots.robot import Robot
from dampath.scenario import Scenario
from dampath.simulate import Run
from dampath.start import StartReport

if TYPE_CHECKING:
    from dampath.job import Job, StageRun


def transitions(sets: list[tuple]) -> list[list]:
    """The sequence of distinct active sets, like the paper's (0,0) -> (8,0) -> (8,16)."""
    sequence: list[list] = []
    for items in sets:
        if not sequence or sequence[-1] != list(items):
            sequence.append(list(items))
    return sequence


def figures(run: Run, verdict: Verdict, rate_hz: float) -> dict:
    """One run's figures in ``summary.json``: errors, clearance, violations, the working
    set's transitions and the tick times (us) against the period."""
    tick_us = 1e6 * run.tick_time
    period = 1e6 / rate_hz
    overruns = int(np.sum(tick_us > period))
    return {
        "ticks": len(run.times),
        "max_position_error_m": float(run.position_error.max()),
        "max_orientation_error_rad": float(run.orientation_error.max()),
        "min_clearance_m": float(run.clearance.min()),
        "joint_limit_violations": len(verdict.limits),
        "collisions": len(verdict.collisions),
        "unsolved_ticks": len(verdict.unsolved),
        "loads_over_limits": len(verdict.loads),
        "ticks_below_safety_distance": len(verdict.below_safety),
        "ticks_inside_joint_margin": len(verdict.inside_margin),
        "max_torque_share": verdict.torque_share,
        "max_anchor_moment_N_m": verdict.anchor_moment,
        "working_set_transitions": transitions(run.active),
        "working_set_transitions_by_name": transitions(run.active_names),
        "tick_time_us": {
            "median": float(np.median(tick_us)),
            "p95": float(np.percentile(tick_us, 95)),
            "p99": float(np.percentile(tick_us, 99)),
            "max": float(np.max(tick_us)),
            "period": period,
            "overruns": overruns,
        },
        "overruns": overruns,
        "ok": verdict.ok,
        "first_problem": None if verdict.ok else verdict.first_problem(),
    }


def summarize(
    runs: list[Run], verdicts: list[Verdict], start: StartReport, scenario: Scenario
) -> dict:
    """The summary.json content: the worst figures over the runs, then per method."""
    rate = scenario.config.rate_hz
    methods = {run.method: figures(run, v, rate) for run, v in zip(runs, verdicts, strict=True)}
    worst = list(methods.values())
    summary = {
        "scenario": str(scenario.source.resolve()),
        "robot": scenario.robot.name,
        "scene_digest": scenario.scene.digest(),
        "ticks": scenario.ticks,
        "duration_s": scenario.path.duration,
        "rate_hz": scenario.config.rate_hz,
        **worst_of(worst),
        "working_set_transitions": worst[0]["working_set_transitions"],
        "start": start_figures(start),
        "methods": methods,
    }
    shadowed = [run.agreement for run in runs if run.agreement is not None]
    if shadowed:
        summary["agreement"] = shadowed[0].summary()
    return summary


def worst_of(figures: list[dict]) -> dict:
    """The worst of several runs' figures: the largest errors, the smallest clearance, the
    sums of violations, collisions, unsolved ticks and loads over their limits, the largest
    torque shares (by joint) and anchor moment; ok when all are."""
    shares: dict[str, float] = {}
    for m in figures:
        for name, share in m["max_torque_share"].items():
            shares[name] = max(shares.get(name, 0.0), share)
    return {
        "max_position_error_m": max(m["max_position_error_m"] for m in figures),
        "max_orientation_error_rad": max(m["max_orientation_error_rad"] for m in figures),
        "min_clearance_m": min(m["min_clearance_m"] for m in figures),
        "joint_limit_violations": sum(m["joint_limit_violations"] for m in figures),
        "collisions": sum(m["collisions"] for m in figures),
        "unsolved_ticks": sum(m["unsolved_ticks"] for m in figures),
        "loads_over_limits": sum(m["loads_over_limits"] for m in figures),
        "ticks_below_safety_distance": sum(m["ticks_below_safety_distance"] for m in figures),
        "ticks_inside_joint_margin": sum(m["ticks_inside_joint_margin"] for m in figures),
        "max_torque_share": shares,
        "max_anchor_moment_N_m": max(m["max_anchor_moment_N_m"] for m in figures),
        "overruns": sum(m["overruns"] for m in figures),
        "ok": all(m["ok"] for m in figures),
    }


def summarize_job(job: Job, start: StartReport, stages: list[StageRun]) -> dict:
    """A job's summary.json: per stage (per method, and the two methods' agreement), per
    segment and for the whole job, each method's worst figures and their worst."""
    rate = job.config.rate_hz
    rows = []
    for stage in stages:
        methods = {
            run.method: figures(run, verdict, rate)
            for run, verdict in zip(stage.runs, stage.verdicts, strict=True)
        }
        row = {
            "name": stage.config.name,
            "segment": stage.config.segment,
            "holds": stage.config.holds,
            "seated": list(stage.config.seated),
            "kind": "path" if stage.config.path is not None else "transfer",
            "duration_s": stage.scenario.path.duration,
            "methods": methods,
        }
        shadowed = [run.agreement for run in stage.runs if run.agreement is not None]
        if shadowed:
            row["agreement"] = shadowed[0].summary()
        rows.append(row)

    def group(selected: list[dict]) -> dict:
        names = sorted({m for row in selected for m in row["methods"]})
        per = {}
        for m in names:
            ran = [row["methods"][m] for row in selected if m in row["methods"]]
            per[m] = {**worst_of(ran), "ticks": sum(f["ticks"] for f in ran)}
        return {**worst_of(list(per.values())), "methods": per, **_agreement(selected)}

    segments = list(dict.fromkeys(row["segment"] for row in rows))
    return {
        "job": str(job.source.resolve()),
        "job_digest": job.digest(),
        "robot": job.robot.name,
        "rate_hz": rate,
        "duration_s": sum(row["duration_s"] for row in rows),
        "stages_run": len(rows),
        "stages_in_job": len(job.config.stages),
        **group(rows),
        "segments": {
            name: group([row for row in rows if row["segment"] == name]) for name in segments
        },
        "stages": rows,
        "start": start_figures(start),
    }


def _agreement(rows: list[dict]) -> dict:
    """The share of ticks on which both methods had the same active set, over stages."""
    shared = [row["agreement"] for row in rows if "agreement" in row]
    if not shared:
        return {}
    compared = sum(a["compared_ticks"] for a in shared)
    same = sum(a["fraction_same_sets"] * a["compared_ticks"] for a in shared if a["compared_ticks"])
    return {
        "fraction_same_sets": same / compared if compared else math.nan,
        "max_velocity_difference": max(a["max_velocity_difference"] for a in shared),
        "max_divergence": max(a["max_divergence"] for a in shared),
    }


def write_job(out: Path, stages: list[StageRun], summary: dict) -> None:
    """summary.json, and trajectory.npz: per method (``qp_``, ``working_set_``) the job's
    time (s), q, qdot, tool errors, clearance, the stage of every tick and its active rows'
    names (``active``, joined by spaces)."""
    arrays = {}
    for method in {run.method for stage in stages for run in stage.runs}:
        runs = [r for stage in stages for r in stage.runs if r.method == method]
        offsets = np.concatenate([[0.0], np.cumsum([r.times[-1] for r in runs])])
        key = method.replace("-", "_")
        times = [r.times + t for r, t in zip(runs, offsets[:-1], strict=True)]
        arrays |= {
            f"{key}_time": np.concatenate(times),
            f"{key}_q": np.vstack([runs[0].q[:1], *(r.q[1:] for r in runs)]),
            f"{key}_qdot": np.vstack([r.qdot for r in runs]),
            f"{key}_position_error": np.concatenate([r.position_error for r in runs]),
            f"{key}_orientation_error": np.concatenate([r.orientation_error for r in runs]),
            f"{key}_clearance": np.concatenate([r.clearance for r in runs]),
            f"{key}_stage": np.concatenate([np.full(len(r.times), k) for k, r in enumerate(runs)]),
            f"{key}_active": np.array([" ".join(a) for r in runs for a in r.active_names]),
        }
    np.savez_compressed(out / "trajectory.npz", **arrays)
    write_summary(out, summary)


def start_figures(start: StartReport) -> dict:
    """START's theta(0), W(0) and conditions, as summary.json gives them."""
    return {
        "q": start.q.tolist(),
        "working_set": list(start.working_set),
        "working_set_names": list(start.working_names),
        "position_error_m": start.position_error,
        "orientation_error_rad": start.orientation_error,
        "boundary_residual": start.boundary_residual,
        "projected_gradient": start.projected_gradient,
        "multipliers": list(start.multipliers),
        "second_order_min_eigenvalue": start.second_order,
        "clearance_m": start.clearance,
        "conditions_hold": start.conditions_hold(),
    }


def write(out: Path, runs: list[Run], summary: dict, robot: Robot) -> None:
    """trajectory.csv (one row per tick and method), trajectory.npz, summary.json."""
    names = robot.joint_names
    with open(out / "trajectory.csv", "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(
            ["method", "time_s"]
            + [f"q_{n}" for n in names]
            + [f"qdot_{n}" for n in names]
            + ["position_error_m", "orientation_error_rad", "min_clearance_m", "status"]
            + ["active_ids", "active_names", "multipliers"]
        )
        for run in runs:
            for k, t in enumerate(run.times):
                writer.writerow(
                    [run.method, f"{t:.6f}"]
                    + [repr(float(v)) for v in run.q[k + 1]]
                    + [repr(float(v)) for v in run.qdot[k]]
                    + [repr(float(run.position_error[k])), repr(float(run.orientation_error[k]))]
                    + [repr(float(run.clearance[k])), run.status[k]]
                    + [" ".join(map(str, run.active[k])), " ".join(run.active_names[k])]
                    + [" ".join(map(repr, run.multipliers[k]))]
                )
    arrays = {}
    for run in runs:
        key = run.method.replace("-", "_")
        arrays |= {
            f"{key}_time": run.times,
            f"{key}_q": run.q,
            f"{key}_qdot": run.qdot,
            f"{key}_position_error": run.position_error,
            f"{key}_orientation_error": run.orientation_error,
            f"{key}_clearance": run.clearance,
        } | {f"{key}_clearance_{p}": v for p, v in run.clearance_by_part.items()}
    np.savez(out / "trajectory.npz", **arrays)
    write_summary(out, summary)


def write_summary(out: Path, summary: dict) -> None:
    """``out``/summary.json, every float finite or None (:func:`finite`)."""
    text = json.dumps(finite(summary), indent=2, allow_nan=False, default=_plain)
    (out / "summary.json").write_text(text + "\n")


def finite(value: object) -> object:
    """``value`` with every float that is not finite replaced by None; in a mapping, the
    key ``<name>_note`` beside it says which (``+inf``, ``-inf`` or ``nan``)."""
    if isinstance(value, dict):
        out = {}
        for key, item in value.items():
            out[key] = finite(item)
            if isinstance(item, float | np.floating) and not math.isfinite(item):
                out[f"{key}_note"] = "nan" if math.isnan(item) else f"{item:+}"
        return out
    if isinstance(value, list | tuple):
        return [finite(item) for item in value]
    if isinstance(value, float | np.floating) and not math.isfinite(value):
        return None
    return value


def _plain(value: object) -> object:
    """numpy scalars as Python numbers (json.dumps calls this for unknown types)."""
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot write {type(value).__name__} to JSON")
