"""The verification of a plan, a part of :class:`dampath.planning.Planning`: each job run
at its rate by both methods, and the install's and the removal's at once on two cores.

A job passes when every stage ran and passed, no tick is under its d_s or inside the
joints' margin, and every tick has the same active set in both methods; otherwise the
first stage that did not pass is recorded with why (``Planning.why``).
"""

from __future__ import annotations

import multiprocessing
import os
import time

import numpy as np

from dampath.errors import ConfigError, InputError, ScenarioError
from dampath.job import run_job
from dampath.plan import deg
from dampath.report import summarize_job


class Verification:
    """The verification's methods of :class:`~dampath.planning.Planning`."""

    def verify(
        self,
        kind: str,
        stages: list[dict],
        seats: dict,
        grips: dict,
        q: np.ndarray,
        roll: float | None,
    ) -> bool:
        """The job run at its rate by both methods; whether every stage passed, with no
        tick under d_s and the same active set in every tick."""
        job = self.job(stages, seats, grips, q, self.config.rate_hz)
        where = {"phase": "verification", "job": kind}
        where["seat_roll_deg"] = None if roll is None else deg(roll)
        self.note(f"verifying the {kind} at {self.config.rate_hz:g} Hz, both methods")
        try:
            with self.phase("verification"):
                start, ran = run_job(job, ["qp", "working-set"], self.progress)
        except (ScenarioError, ConfigError, InputError) as exc:
            self.record(where, False, str(exc))
            return False
        summary = summarize_job(job, start, ran)
        self.outcome.verified[kind] = summary
        problems = []
        if summary["stages_run"] != summary["stages_in_job"] or not summary["ok"]:
            problems = [
                f"{row['name']} ({m}): {f['first_problem']}"
                for row in summary["stages"]
                for m, f in row["methods"].items()
                if not f["ok"]
            ]
        if summary["ticks_below_safety_distance"]:
            problems.append(f"{summary['ticks_below_safety_distance']} ticks under d_s")
        if summary["ticks_inside_joint_margin"]:
            problems.append(
                f"{summary['ticks_inside_joint_margin']} ticks inside the joints' margin"
            )
        if summary.get("fraction_same_sets", 1.0) < 1.0:
            problems.append(f"same active set in {100 * summary['fraction_same_sets']:.3f} %")
        extra: dict = {}
        for stage in ran:
            for run, verdict in zip(stage.runs, stage.verdicts, strict=True):
                if not extra and not (verdict.clean):
                    assert stage.scenario is not None
                    extra = {"stage": stage.config.name, **self.why(stage.scenario, run, verdict)}
        self.record(where, not problems, **{**extra, "reason": "; ".join(problems)})
        return not problems

    def verify_both(self, jobs: dict[str, tuple]) -> bool:
        """``verify`` each of ``jobs`` (kind -> its arguments); whether both passed. With
        two cores or more the second runs in a forked copy of this process at the same
        time, its summary and its record brought back; else one after the other."""
        (first, first_args), (second, second_args) = jobs.items()
        if len(os.sched_getaffinity(0)) < 2:
            good = self.verify(first, *first_args)
            return good and self.verify(second, *second_args)
        global _FORKED
        _FORKED = (self, second, second_args)
        before, began = self.outcome.phases["verification"], time.monotonic()
        try:
            with multiprocessing.get_context("fork").Pool(1) as pool:
                later = pool.apply_async(_verify_forked)
                good = self.verify(first, *first_args)
                passed, summary, row = later.get()
        finally:
            _FORKED = None
        if summary is not None:
            self.outcome.verified[second] = summary
        self.outcome.candidates.append(row)
        self.outcome.phases["verification"] = before + time.monotonic() - began
        return good and passed


#: What the forked verification runs: (the planning, the kind, the arguments).
_FORKED: tuple | None = None


def _verify_forked() -> tuple[bool, dict | None, dict]:
    """In the forked process: ``verify`` the job of ``_FORKED``; whether it passed, its
    summary and its record (plain values, sent to the parent)."""
    assert _FORKED is not None
    planning, kind, args = _FORKED
    planning.progress = None  # one process draws the progress
    planning.note = lambda text: None
    passed = planning.verify(kind, *args)
    return passed, planning.outcome.verified.get(kind), planning.outcome.candidates[-1]
