"""What ``dampath plan`` writes into its folder: the two job files (``install.yaml``,
``remove.yaml``) with their provenance in a header comment, the payload file of each
segment's grip, ``plan.json`` (every candidate tried and why it failed, the choice, the
phases' times, the verification's figures) and ``report.md``. An infeasible plan writes
only ``plan.json`` and ``report.md``, saying what blocked.

The job files name their plant, IK and robot files by paths relative to the folder, and
hold no date: the same inputs and seed give the same bytes.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import yaml

from dampath.plan import move_record, move_words, payload_file
from dampath.planning import Outcome, Planning
from dampath.report import finite

#: The plant as the plan placed its mount, written beside the jobs when it moved it.
PLANT = "plant.yaml"


def digest(path: Path) -> str:
    """A file's SHA-256, its first 16 hex digits."""
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16]


def inputs(planning: Planning) -> dict[str, str]:
    """The plan's input files (PLAN.yaml, the plant, the IK file, given payloads) with
    their digests."""
    here = planning.source.parent
    files = [planning.source, here / planning.config.scene, here / planning.config.ik]
    given = planning.config.dam.segments or {}
    files += [here / f for s in given.values() for f in s.payloads]
    return {str(f): digest(f) for f in files}


def header(planning: Planning, kind: str, out: Path) -> str:
    """A job file's provenance comment, its inputs named relative to ``out`` (as the job
    names its files: the same bytes from any working folder)."""
    import dampath

    lines = [
        f"# The nozzle-dam {kind}, planned by dampath {dampath.__version__} (`dampath plan`) and",
        "# verified at the job's rate with both methods (plan.json, report.md). Do not edit by",
        "# hand: regenerate it from its plan. Inputs (SHA-256, first 16 hex digits):",
    ]
    here = out.resolve()
    lines += [
        f"#   {Path(os.path.relpath(Path(f).resolve(), here)).as_posix()}: {d}"
        for f, d in inputs(planning).items()
    ]
    return "\n".join(lines) + "\n"


def relative(planning: Planning, out: Path, name: str) -> str:
    """A file the plan names (relative to PLAN.yaml) as the job file names it: relative to
    ``out``."""
    target = (planning.source.parent / name).resolve()
    return Path(os.path.relpath(target, out.resolve())).as_posix()


def job_text(planning: Planning, content: dict, out: Path, kind: str) -> str:
    """A job file's text: header, then the job, its files named relative to ``out`` (the
    plant: ``plant.yaml`` in ``out`` when the plan moved its mount)."""
    job = dict(content)
    moved = any(planning.move)
    job["scene"] = PLANT if moved else relative(planning, out, planning.config.scene)
    job["ik"] = relative(planning, out, planning.config.ik)
    if isinstance(job["robot"], dict) and "urdf" in job["robot"]:
        job["robot"] = {**job["robot"], "urdf": relative(planning, out, job["robot"]["urdf"])}
    body = yaml.safe_dump(job, sort_keys=False, default_flow_style=None, width=120)
    return header(planning, kind, out) + body


def plant_text(planning: Planning, out: Path) -> str:
    """``plant.yaml``'s text: the plan's plant with the mount where the plan placed it,
    its files named relative to ``out``."""
    data = dict(planning.plant_data)
    if isinstance(data.get("payload"), str):
        payload = Path(planning.config.scene).parent / data["payload"]
        data["payload"] = relative(planning, out, str(payload))
    source = relative(planning, out, planning.config.scene)
    lines = [
        f"# The plant {source}, its mount placed by `dampath plan` (PLAN.yaml `mount`):",
        f"# {move_words(planning.move)} (in the world, the turn about its z at the base).",
        "# The jobs beside it run in this plant. Do not edit by hand.",
    ]
    body = yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)
    return "\n".join(lines) + "\n" + body


def plan_files(planning: Planning) -> tuple[str, ...]:
    """Every file a plan may write into its folder: the job files, the plant with its mount
    moved (``plant.yaml``), a payload file per segment (``plan.payload_file``), plan.json
    and report.md."""
    payloads = (payload_file(name) for name in planning.order)
    return ("install.yaml", "remove.yaml", PLANT, *payloads, "plan.json", "report.md")


def write_plan(folder: Path, out: Path, planning: Planning, outcome: Outcome) -> list[str]:
    """Write the plan's files into ``folder`` (the staging folder of ``out``); their names."""
    written = []
    if outcome.ok:
        assert outcome.install is not None and outcome.remove is not None
        for name, content, kind in (
            ("install.yaml", outcome.install, "install"),
            ("remove.yaml", outcome.remove, "removal"),
        ):
            (folder / name).write_text(job_text(planning, content, out, kind), "utf-8")
            written.append(name)
        if any(planning.move):
            (folder / PLANT).write_text(plant_text(planning, out), "utf-8")
            written.append(PLANT)
        origin = (
            "as the plan's dam gives it (the grip the plan chose)"
            if planning.config.dam.cut is None
            else "cut by dampath plan (docs/plants.md, The dam)"
        )
        for name, payload in outcome.payloads.items():
            text = f"# A dam segment's plate and grip, {origin}\n"
            text += yaml.safe_dump(
                payload.model_dump(mode="json", exclude_none=True),
                sort_keys=False,
                default_flow_style=None,
            )
            (folder / name).write_text(text, "utf-8")
            written.append(name)
    record = plan_record(planning, outcome)
    (folder / "plan.json").write_text(json.dumps(finite(record), indent=1) + "\n", "utf-8")
    (folder / "report.md").write_text(report(planning, outcome), "utf-8")
    return [*written, "plan.json", "report.md"]


def plan_record(planning: Planning, outcome: Outcome) -> dict:
    """plan.json's content."""
    import dampath

    return {
        "dampath": dampath.__version__,
        "plan": str(planning.source),
        "inputs": inputs(planning),
        "ok": outcome.ok,
        "choice": outcome.choice,
        "blocked": outcome.blocked,
        "budget_spent": outcome.budget_spent,
        "mount_move": move_record(planning.move),
        "mounts": outcome.mounts,
        "phases_s": outcome.phases,
        "verification": {kind: figures(s) for kind, s in outcome.verified.items()},
        "candidates": outcome.candidates,
    }


def figures(summary: dict) -> dict:
    """A verification summary's headline figures (whole job)."""
    keys = (
        "ok",
        "stages_run",
        "stages_in_job",
        "duration_s",
        "min_clearance_m",
        "max_position_error_m",
        "max_orientation_error_rad",
        "joint_limit_violations",
        "collisions",
        "unsolved_ticks",
        "loads_over_limits",
        "ticks_below_safety_distance",
        "ticks_inside_joint_margin",
        "fraction_same_sets",
        "max_anchor_moment_N_m",
        "max_torque_share",
        "overruns",
    )
    ticks = max((m["ticks"] for m in summary["methods"].values()), default=0)
    return {"ticks": ticks, **{k: summary.get(k) for k in keys}}


def report(planning: Planning, outcome: Outcome) -> str:
    """report.md: what was planned or what blocked, the choice, the figures, the phases."""
    lines = [f"# dampath plan: {planning.source}", ""]
    phases = ", ".join(f"{k} {v:.0f} s" for k, v in outcome.phases.items())
    if len(outcome.mounts) > 1:
        phases = f"{phases} (over the {len(outcome.mounts)} mounts searched)"
    tried = len(outcome.candidates)
    tried = f"{tried} at this mount" if len(outcome.mounts) > 1 else f"{tried}"
    if outcome.ok:
        roll = outcome.choice["seat_roll_deg"]
        seats = (
            "The segments' seats as given"
            if roll is None
            else f"Seat roll of the dam: {roll:g} deg"
        )
        lines += [
            "**Planned and verified.** `install.yaml` and `remove.yaml` run with `dampath job`.",
            "",
            f"{seats}. {tried} candidates tried; time: {phases}.",
            "",
            "| segment | grip | manway roll (deg) | approach (m) |",
            "|---|---|---|---|",
        ]
        for name, c in outcome.choice["segments"].items():
            lines.append(
                f"| {name} | {c['grip']} | {c['manway_roll_deg']:g} | {c['approach_m']:g} |"
            )
        lines += [
            "",
            "| job | ticks | smallest clearance (mm) | limits / collisions / unsolved / loads "
            "| ticks under d_s | inside the joints' margin | same active set |",
            "|---|---|---|---|---|---|---|",
        ]
        for kind, s in outcome.verified.items():
            f = figures(s)
            same = f["fraction_same_sets"]
            lines.append(
                f"| {kind} | {f['ticks']} | {1e3 * f['min_clearance_m']:.2f} | "
                f"{f['joint_limit_violations']} / {f['collisions']} / {f['unsolved_ticks']} / "
                f"{f['loads_over_limits']} | {f['ticks_below_safety_distance']} | "
                f"{f['ticks_inside_joint_margin']} | "
                f"{'-' if same is None else f'{100 * same:.2f} %'} |"
            )
    else:
        b = outcome.blocked or {}
        budget = planning.config.search.candidates
        lines += [
            f"**No plan within the search's budget of {budget} candidates "
            "(`search.candidates`): no job was written.** The search stopped there; a "
            "larger budget may find one."
            if outcome.budget_spent
            else "**Infeasible: no job was written.**",
            "",
            f"What blocked (the candidate that got furthest): phase {b.get('phase')}, segment "
            f"{b.get('segment')}, stage {b.get('stage')!r}: {b.get('reason')}.",
        ]
        if "nearest" in b:
            lines.append(
                f"Nearest pair there: {b['nearest']} at {1e3 * b['nearest_clearance_m']:.1f} mm; "
                f"the run's smallest clearance {1e3 * b['clearance_m']:.1f} mm; joints at their "
                f"limits: {', '.join(b['limiting_joints']) or 'none'}."
            )
        lines += ["", f"{tried} candidates tried (plan.json lists each); time: {phases}."]
    return "\n".join(lines + mount_lines(planning, outcome)) + "\n"


def mount_lines(planning: Planning, outcome: Outcome) -> list[str]:
    """report.md's lines on the mount: where the plan placed it, and every mount searched."""
    lines = []
    if any(planning.move):
        placed = "placed" if outcome.ok else "the furthest search's"
        lines += [
            "",
            f"The mount ({placed}): {move_words(planning.move)} from the plant's"
            + (f"; the jobs run in `{PLANT}`." if outcome.ok else "."),
        ]
    if outcome.mounts:
        lines += [
            "",
            "| mount: dx (mm) | dy (mm) | dyaw (deg) | answer | candidates | time (s) "
            "| what blocked |",
            "|---|---|---|---|---|---|---|",
        ]
        for m in outcome.mounts:
            b = m["blocked"] or {}
            what = f"{b.get('segment')}, {b.get('stage')!r}" if b else "-"
            lines.append(
                f"| {1e3 * m['dx_m']:+.0f} | {1e3 * m['dy_m']:+.0f} | {m['dyaw_deg']:+.1f} | "
                f"{m['answer']} | {m['candidates']} | {m['time_s']:.0f} | {what} |"
            )
    return lines
