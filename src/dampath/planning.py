"""``dampath plan``'s search: every taught number of a job found from the plant, the dam and
the mount, then the job verified as it will run (docs/plants.md, "The whole job").

For each roll of the dam at the seat (a cut dam's; a given dam has its own seats), the
install is searched segment by segment, in order, each with the segments before it seated:

1. **screening**: for each grip and roll at the manway, the take pose's IK from
   ``search.ik_seeds`` seeds (``screening.reach_pose``), the clearest ``configurations``
   kept (at least the carry's d_s); the first segment's is moved by START;
2. **tick-level stages** at the screening rate, the plan's job stages themselves (a
   candidate job made in memory, ``job.run_stage``): take and pull out (screened in the
   plant alone: the seated segments are in the nozzle, far from it), carry (for each
   approach height), insert, release and withdraw; each must pass the job's checks with
   no tick under its d_s;
3. **transfers**: the return from the last segment's withdrawal to this take, planned by
   OMPL (``transfer_seeds`` seeds) and followed by the tick.

The first candidate that passes is kept (the order is fixed: seeds make it deterministic).
The dam's rolls are searched twice: first with straight carries only (the tool's path from
the pulled-out pose over the nozzle); then, if no plan came of it, with a carry whose
straight path fails planned in joint space instead (``carry_in_joints``: costlier, its
OMPL runs the most).
The install ends with a transfer to a take configuration (the park: the last segment's,
else the first's), where the removal starts. The removal is the
reverse, its transfers to the install's withdrawal and pulled-out configurations; it runs
at the screening rate as a whole job. Then both jobs, their transfers fixed (``via``), are
verified at the job's rate with both methods: every stage run, ok, no tick under d_s, 100 %
the same active set. The two verifications run at once where the machine has two cores or
more (the removal's in a forked process, ``verify_both``). Every candidate is recorded with
why it failed. The removal's search is in :mod:`dampath.plan_removal`, the verification in
:mod:`dampath.plan_verify`: parts of :class:`Planning` (its bases), each in its own module.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dampath.checks import Verdict
from dampath.config import IKConfig, load, read_yaml, validate
from dampath.dam import DamSegment, seat_depth, section_fit
from dampath.errors import ConfigError, InputError, ScenarioError
from dampath.job import (
    Job,
    JobConfig,
    Progress,
    Resume,
    job_start,
    run_stage,
    stage_solver,
)
from dampath.methods import METHODS
from dampath.plan import (
    Grip,
    Pick,
    PlanConfig,
    along_axis,
    bores,
    cut_segments,
    deg,
    grip_payload,
    in_frame,
    moved_plant,
    payload_file,
    segment_order,
    stage_time,
    take_pose,
    tool_at,
)
from dampath.plan_removal import RemovalSearch
from dampath.plan_verify import Verification
from dampath.robots import load_robot
from dampath.scenario import Scenario
from dampath.scene import PayloadConfig, pose_from_xyz_rpy
from dampath.scenes import load_scene
from dampath.screening import reach_pose
from dampath.simulate import Run

#: Joints nearer their limit than this (rad or m) are named as limiting in a failure.
AT_LIMIT = 1e-3
#: The removal pushes a segment into the manway through the install's pull-out run
#: backwards: its configurations at this many equal steps, and at 1, 2, 4... ticks from
#: the take, which may sit at d_s (straight edges between them; 5 steps cut its corners
#: under d_s, the damper then held the task back).
PULL_VIAS = 16


@dataclass
class Outcome:
    """What a plan found: ``ok``; the job files' contents (``install``, ``remove``) and the
    payload files by name, when ok; every candidate tried (``candidates``), the one that
    got furthest when nothing passed (``blocked``), whether the search stopped at its
    budget of candidates (``budget_spent``), the seconds per phase (``phases``) and the
    verification's summaries."""

    ok: bool = False
    install: dict | None = None
    remove: dict | None = None
    payloads: dict[str, PayloadConfig] = field(default_factory=dict)
    candidates: list[dict] = field(default_factory=list)
    blocked: dict | None = None
    budget_spent: bool = False
    phases: dict[str, float] = field(default_factory=dict)
    verified: dict[str, dict] = field(default_factory=dict)
    choice: dict = field(default_factory=dict)
    mounts: list[dict] = field(default_factory=list)  # each mount searched (plan_mount)


class Planning(RemovalSearch, Verification):
    """One plan: PLAN.yaml's configuration read from ``source``, the plant's mount moved
    by ``move`` (dx, dy m; dyaw rad: :func:`dampath.plan.moved_plant`); :meth:`run`
    searches and verifies. ``note(text)`` is told each step, ``progress`` shows the
    verification runs."""

    def __init__(
        self,
        config: PlanConfig,
        source: Path,
        note: Callable[[str], None] = lambda text: None,
        progress: Progress | None = None,
        move: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        self.config, self.source, self.note, self.progress = config, source, note, progress
        here = source.parent
        self.robot = load_robot(config.robot, here)
        self.move = tuple(float(v) for v in move)
        #: The plant file's content, its mount moved: what the job files' plant is.
        self.plant_data = moved_plant(read_yaml(here / config.scene), self.move, str(source))
        self.plant = load_scene(here / config.scene, self.plant_data)
        self.ik = load(IKConfig, here / config.ik)
        frames = {}
        for key, name in (
            ("handover.frame", config.handover.frame),
            ("seat.frame", config.seat.frame),
        ):
            try:
                frames[key] = self.plant.frame(name)
            except ConfigError as exc:
                raise ConfigError(f"{source}: field '{key}': {exc}") from None
        self.manway, self.nozzle = frames["handover.frame"], frames["seat.frame"]
        manway_bore, nozzle_bore, face = bores(self.plant, config)
        self.manway_bore = manway_bore
        self.carry_ds = (
            self.ik.distances.safety_distance
            if config.safety.carry is None
            else config.safety.carry
        )
        self.dam: list[DamSegment] = []
        self.grips: dict[str, list[Grip]] = {}
        self.given: dict[str, tuple[tuple[float, ...], tuple[float, ...]]] = {}
        if config.dam.cut is not None:
            self.dam = cut_segments(config, nozzle_bore)
            self.depth = seat_depth(face, config.dam.cut.thickness, config.seat.standoff)
            for segment in self.dam:
                self.grips[segment.name] = []
                for g in config.grip.grips:
                    payload_config = grip_payload(segment, g, config.grip)
                    self.grips[segment.name].append(
                        Grip(g, payload_config, payload_config.to_payload())
                    )
        else:
            assert config.dam.segments is not None
            for name, given in config.dam.segments.items():
                self.given[name] = (given.xyz, given.rpy)
                self.grips[name] = []
                for k, file in enumerate(given.payloads):
                    payload_config = load(PayloadConfig, here / file)
                    grip = Grip(Path(file).stem, payload_config, payload_config.to_payload())
                    self.grips[name].append(grip)
                    if k and not np.allclose(grip.payload.size, self.grips[name][0].payload.size):
                        raise ConfigError(
                            f"field 'dam.segments.{name}.payloads': {file} is not the same "
                            "plate as the first (each file is one grip of one plate)"
                        )
        self.order = segment_order(list(self.grips), config.dam.order)
        self.fk = METHODS["qp"](self.robot, self.plant, self.ik).fk
        self.outcome = Outcome(phases={"screening": 0.0, "stages": 0.0, "transfers": 0.0})
        self.outcome.phases["verification"] = 0.0
        self._takes: dict[tuple, list[np.ndarray]] = {}
        self._found: list[np.ndarray] = []  # every take found: seeds for the next
        self._solvers: dict = {}  # the screening runs' solvers, by scene (job.run_stage)
        self._pulls: dict[tuple, tuple[Any, Any] | None] = {}
        self._carries = 0  # carries planned in joint space: each its own random seeds
        self._carried: set[tuple] = set()  # the takes whose carry was tried in joint space
        #: Whether a carry whose straight path fails is tried in joint space: the search's
        #: second pass over the dam's rolls (the first, straight carries only, is cheaper).
        self.joint_carries = False

    # -- the poses --------------------------------------------------------------------

    def seats(self, roll: float | None) -> dict[str, tuple[list[float], list[float]]]:
        """Every segment's seated frame in the seat's frame (xyz m, rpy rad) at the dam's
        ``roll`` (rad; None: the given dam's)."""
        if roll is None:
            return {n: (list(xyz), list(rpy)) for n, (xyz, rpy) in self.given.items()}
        return {
            s.name: tuple(list(map(_r9, v)) for v in s.seat(roll, self.depth)) for s in self.dam
        }

    def seat_tool(self, seat: tuple[list[float], list[float]], grip: Grip) -> np.ndarray:
        """The tool's pose (4x4, world) with ``grip``'s plate on ``seat``."""
        return tool_at(self.nozzle @ pose_from_xyz_rpy(*seat), grip.payload)

    # -- building candidate jobs --------------------------------------------------------

    def values(self, q: np.ndarray) -> list[float]:
        """A configuration as a job file holds it: rounded to 1e-9, inside the limits."""
        limits = self.robot.limits
        return [_r9(v) for v in np.clip(q, limits.lower + 1e-9, limits.upper - 1e-9)]

    def job(
        self,
        stages: list[dict],
        seats: dict,
        grips: dict[str, Grip],
        q: np.ndarray,
        rate: float,
        transfer_seed: int = 0,
    ) -> Job:
        """A job of ``stages`` (job-file dicts) with the segments' ``seats`` and ``grips``
        (by segment), START's seed ``q``, at ``rate`` (Hz), made in memory."""
        config = self.config
        transfer = config.transfer.model_copy(
            update={
                "seed": config.transfer.seed + transfer_seed,
                "checks": config.search.transfer_checks,
            }
        )
        data = {
            "robot": config.robot if isinstance(config.robot, str) else config.robot.model_dump(),
            "scene": config.scene,
            "ik": config.ik,
            "rate_hz": rate,
            "start": {"seed": self.values(q)},
            "segments": {
                name: {
                    "payload": payload_file(name),
                    "frame": config.seat.frame,
                    "xyz": seats[name][0],
                    "rpy": seats[name][1],
                }
                for name in grips
            },
            "transfer": transfer.model_dump(),
            "tolerances": config.tolerances.model_dump(),
            "stages": stages,
        }
        job_config = validate(JobConfig, data, f"{self.source}: the planned job")
        payloads = {name: g.payload for name, g in grips.items()}
        return Job(
            job_config,
            self.source,
            robot=self.robot,
            plant=self.plant,
            ik=self.ik,
            payloads=payloads,
        )

    def path_stage(self, name: str, segment: str, points: list, **fields: Any) -> dict:
        """A path stage: ``points`` (frame name, 4x4 world pose, time from the last)."""
        path, t = [], 0.0
        previous = None
        for frame, pose, given in points:
            if previous is not None:
                t += stage_time([previous, pose], self.config.speeds, given)
            xyz, rpy = in_frame(self.plant.frame(frame), pose)
            path.append({"time": round(t, 6), "frame": frame, "xyz": xyz, "rpy": rpy})
            previous = pose
        return {"name": name, "segment": segment, **_stage_fields(fields), "path": path}

    def transfer_stage(self, name: str, segment: str, goal: np.ndarray, **fields: Any) -> dict:
        return {
            "name": name,
            "segment": segment,
            **_stage_fields(fields),
            "transfer": self.values(goal),
        }

    # -- running and judging ------------------------------------------------------------

    @contextmanager
    def phase(self, name: str) -> Iterator[None]:
        began = time.monotonic()
        try:
            yield
        finally:
            self.outcome.phases[name] += time.monotonic() - began

    def record(self, where: dict, passed: bool, reason: str = "", **more: Any) -> dict:
        """Append a candidate's row; a :class:`BudgetSpent` once the search (not the
        verification) has recorded ``search.candidates`` rows."""
        row = {**where, "ok": passed, "reason": reason, **more}
        self.outcome.candidates.append(row)
        spent = len(self.outcome.candidates) >= self.config.search.candidates
        if spent and where.get("phase") != "verification":
            raise BudgetSpent
        return row

    def attempt(
        self, job: Job, k: int, begin: Any, where: dict, phase: str = "stages"
    ) -> Run | None:
        """Run stage ``k`` of ``job`` from ``begin`` with the QP; its run when it passes
        (ok and no tick under d_s), else None with the failure recorded."""
        stage = job.config.stages[k]
        where = {**where, "stage": stage.name}
        began = time.monotonic()
        try:
            with self.phase(phase):
                scenario, run, verdict = run_stage(
                    job, k, begin, "qp", halt=True, solvers=self._solvers
                )
        except (ScenarioError, ConfigError, InputError) as exc:
            self.record(where, False, str(exc))
            return None
        where["seconds"] = round(time.monotonic() - began, 3)
        if verdict.clean:
            self.record(where, True, clearance_m=float(run.clearance.min()))
            return run
        self.record(where, False, **self.why(scenario, run, verdict))
        return None

    def chain(
        self, job: Job, q: np.ndarray, where: dict, noted: str | None = None
    ) -> np.ndarray | None:
        """Every stage of ``job`` in turn from ``q`` (:meth:`attempt`): where the last one
        ended, or None at the first that fails (told to ``note`` as ``noted``'s)."""
        for k in range(len(job.config.stages)):
            run = self.attempt(job, k, Resume(q, ()), where)
            if run is None:
                if noted is not None:
                    failed = self.outcome.candidates[-1]
                    self.note(f"{noted}: {failed['stage']}: {failed['reason'][:100]}")
                return None
            q = run.q[-1]
        return q

    def why(self, scenario: Scenario, run: Run, verdict: Verdict) -> dict:
        """A failed run's reason: the first problem, the nearest pair there and its
        clearance (m), the joints at their limits (less the tick's margin), and the run's
        smallest clearance."""
        problems = (
            verdict.collisions
            or verdict.limits
            or verdict.unsolved
            or verdict.tracking
            or verdict.loads
            or verdict.below_safety
            or verdict.inside_margin
        )
        tick = problems[0][0]
        reason = verdict.first_problem()
        if reason == "no problem":
            what = "under d_s" if verdict.below_safety else "inside the joints' margin"
            reason = f"{what} at tick {tick} (t = {problems[0][1]:.3f} s): {problems[0][2]}"
        q = run.q[tick + 1]
        probe = stage_solver(self.robot, scenario, "qp", solvers=self._solvers)
        report = probe.distances(q)
        j = int(np.argmin(report.distance))
        tick_limits = scenario.ik_config.joint_limits  # the tick keeps its margin inside them
        margin = self.robot.by_kind(tick_limits.margin_rad, tick_limits.margin_m)
        lower, upper = self.robot.limits.lower + margin, self.robot.limits.upper - margin
        near = np.flatnonzero((q - lower < AT_LIMIT) | (upper - q < AT_LIMIT))
        return {
            "reason": reason,
            "nearest": report.names[j],
            "nearest_clearance_m": float(report.distance[j]),
            "limiting_joints": [self.robot.joint_names[i] for i in near],
            "clearance_m": float(run.clearance.min()),
        }

    # -- the search ---------------------------------------------------------------------

    def takes(self, grip: Grip, roll: float, pose: np.ndarray) -> list[np.ndarray]:
        """The take pose's configurations for ``grip`` at ``roll``, clear of the carry's
        d_s (screened once). The seeds: the plant's home, the takes found before, and
        the clear configurations of IK at the pulled-out pose from ``search.ik_seeds``
        random ones; each converges through the scene (``reach_pose`` with ``avoid``) to
        the pulled-out pose, then into the manway, onto ``pose`` or within
        ``handover.slack`` of it (IK alone puts the arm into the bore's wall)."""
        key = (grip.config.model_dump_json(), round(roll, 9))
        if key not in self._takes:
            search = self.config.search
            rng = np.random.default_rng([search.seed, len(self._takes)])
            lower, upper = self.robot.limits.lower, self.robot.limits.upper
            scene = dataclasses.replace(self.plant, payload=grip.payload)
            h = self.config.handover
            pulled = along_axis(self.manway, pose, -h.pull_out)
            randoms = [rng.uniform(lower, upper) for _ in range(search.ik_seeds)]
            with self.phase("screening"):
                free = reach_pose(self.robot, scene, self.ik, pulled, randoms)
                seeds = [self.plant.home(self.robot.n), *self._found[-search.ik_seeds :]]
                seeds += [r.q for r in free if r.clearance >= self.carry_ds]
                found = reach_pose(
                    self.robot,
                    scene,
                    self.ik,
                    pose,
                    seeds,
                    avoid=True,
                    via=(pulled,),
                    accept=(h.slack, h.slack_angle),
                )
            keep = [r.q for r in found if r.clearance >= self.carry_ds]
            self._takes[key] = keep[: search.configurations]
            self._found += self._takes[key]
        return self._takes[key]

    def pick(
        self, name: str, seats: dict, seated: list[str], last: np.ndarray | None, where: dict
    ) -> Pick | None:
        """The first candidate that installs segment ``name`` with ``seated`` in place,
        from the last withdrawal's configuration ``last`` (None: the job's first, from
        START), or None."""
        config = self.config
        ds = {"carry": self.carry_ds, "insert": config.safety.insert}
        h = config.handover
        for grip in self.grips[name]:
            seat_tool = self.seat_tool(seats[name], grip)
            pre = along_axis(self.nozzle, seat_tool, -config.seat.pre_seat)
            for roll in rolls(h.rolls, h.only):
                at = {**where, "segment": name, "grip": grip.name, "manway_roll_deg": deg(roll)}
                nominal = take_pose(self.manway, grip.payload, roll, h.depth)
                fresh = (grip.config.model_dump_json(), round(roll, 9)) not in self._takes
                configurations = self.takes(grip, roll, nominal)
                if not configurations and fresh:
                    self.record({**at, "stage": "IK"}, False, "no IK solution clear of d_s")
                for c, q0 in enumerate(configurations):
                    here = {**at, "configuration": c}
                    take = self.fk(q0)  # within handover.slack of the nominal pose
                    pulled = along_axis(self.manway, take, -h.pull_out)
                    pull = self.path_stage(
                        f"{name} take and pull out",
                        name,
                        [(h.frame, take, 0.0), (h.frame, pulled, config.times.pull_out)],
                        holds=name,
                        seated=[],
                        safety_distance=ds["carry"],
                    )
                    started = self.pull_out(grip, roll, c, q0, pull, seats, last is None, here)
                    if started is None:
                        continue
                    q0, q_take, q_pulled, pull_path = started
                    for height in config.seat.approach:
                        approach = along_axis(self.nozzle, pre, -height)
                        tried = self.seat_side(
                            name,
                            grip,
                            seats,
                            seated,
                            q_pulled,
                            pulled,
                            approach,
                            pre,
                            seat_tool,
                            {**here, "approach_m": height},
                        )
                        if tried is None:
                            continue
                        stages, q_withdrawn = tried
                        back = None
                        if last is not None:
                            back = self.transfer(
                                f"{seated[-1]} return",
                                seated[-1],
                                last,
                                q_take,
                                seats,
                                seated,
                                None,
                                {**here, "approach_m": height},
                            )
                            if back is None:
                                continue
                            stages = [back, *stages]
                        stages.insert(1 if last is not None else 0, {**pull, "seated": seated})
                        return Pick(
                            name,
                            grip,
                            roll,
                            height,
                            stages,
                            q_take,
                            q_pulled,
                            q_withdrawn,
                            q0,
                            take,
                            pulled,
                            pull_path,
                            back if last is not None else None,
                        )
        return None

    def pull_out(
        self,
        grip: Grip,
        roll: float,
        c: int,
        q0: np.ndarray,
        pull: dict,
        seats: dict,
        first: bool,
        where: dict,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The pull-out from ``q0`` (configuration ``c`` of the take of ``grip`` at
        ``roll``; after START for the ``first``): the take's seed, the take and the
        pulled-out configurations. Screened in the plant alone; cached."""
        key = (grip.config.model_dump_json(), round(roll, 9), c, first)
        if key not in self._pulls:
            self._pulls[key] = None
            name, rate = pull["segment"], self.config.search.rate_hz
            job = self.job([pull], seats, {name: grip}, q0, rate)
            try:
                begin = job_start(job) if first else Resume(q0, ())
            except ScenarioError as exc:
                self.record({**where, "stage": "START"}, False, str(exc))
                return None
            run = self.attempt(job, 0, begin, where)
            if run is not None:
                ticks = len(run.q) - 1
                steps = {ticks * i // PULL_VIAS for i in range(1, PULL_VIAS)}
                steps |= {2**i for i in range(8) if 2**i < ticks // PULL_VIAS}  # near the take
                path = [run.q[i].copy() for i in sorted(steps)]
                self._pulls[key] = (q0, begin.q.copy(), run.q[-1].copy(), path)
        return self._pulls[key]

    def seat_side(
        self, name, grip, seats, seated, q_pulled, pulled, approach, pre, seat_tool, where
    ) -> tuple[list[dict], np.ndarray] | None:
        """Carry, insert, release and withdraw at the screening rate from ``q_pulled``:
        the stages and the configuration after the withdrawal, or None."""
        config, h = self.config, self.config.handover
        ds = {"carry": self.carry_ds, "insert": config.safety.insert}
        times = config.times
        stages = [
            self.path_stage(
                f"{name} carry",
                name,
                [
                    (h.frame, pulled, 0.0),
                    (config.seat.frame, approach, times.carry),
                    (config.seat.frame, pre, times.approach),
                ],
                holds=name,
                seated=seated,
                safety_distance=ds["carry"],
            ),
            self.path_stage(
                f"{name} insert",
                name,
                [(config.seat.frame, pre, 0.0), (config.seat.frame, seat_tool, times.insert)],
                holds=name,
                seated=seated,
                safety_distance=ds["insert"],
            ),
            self.path_stage(
                f"{name} release and withdraw",
                name,
                [(config.seat.frame, seat_tool, 0.0), (config.seat.frame, pre, times.release)],
                seated=[*seated, name],
                safety_distance=ds["insert"],
            ),
        ]
        grips = {n: self.chosen.get(n) for n in seated} | {name: grip}
        job = self.job(stages, seats, grips, q_pulled, config.search.rate_hz)
        q = self.chain(job, q_pulled, where)
        if q is not None:
            return stages, q
        if not self.joint_carries or self.outcome.candidates[-1].get("stage") != f"{name} carry":
            return None  # carried, then failed nearer the seat: no other carry mends that
        keys = ("seat_roll_deg", "grip", "manway_roll_deg", "configuration")
        take = (name, *(where.get(k) for k in keys))
        if take in self._carried:
            return None  # one joint-space carry per take: its OMPL runs cost the most
        self._carried.add(take)
        return self.carry_in_joints(
            name, grip, seats, seated, q_pulled, approach, pre, stages[1:], where
        )

    def carry_in_joints(
        self, name, grip, seats, seated, q_pulled, approach, pre, later, where
    ) -> tuple[list[dict], np.ndarray] | None:
        """The carry as a transfer instead (when the tool's straight path cannot be
        followed): IK at the ``approach`` waypoint with the plate held, from the
        pulled-out configuration, the takes found and ``search.ik_seeds`` random seeds;
        for each clear configuration kept, OMPL's transfer to it holding the plate, then
        the tool's path from there to the pre-seat pose and the ``later`` stages (insert,
        release). When none passes, the same to the pre-seat pose itself, the insert then
        starting where the transfer ends (the straight approach can fail where the arm
        must change its branch on the way in). The stages and the configuration after the
        withdrawal, or None."""
        config, search = self.config, self.config.search
        s = config.seat
        grips = {n: self.chosen.get(n) for n in seated} | {name: grip}
        probe = self.path_stage(
            f"{name} approach",
            name,
            [(s.frame, approach, 0.0), (s.frame, pre, 1.0)],
            holds=name,
            seated=seated,
            safety_distance=self.carry_ds,
        )
        job = self.job([probe], seats, grips, q_pulled, search.rate_hz)
        scene = job.scene(job.config.stages[0])
        lower, upper = self.robot.limits.lower, self.robot.limits.upper
        count = self._carries
        self._carries += 1
        for stream, (goal, to) in enumerate(((approach, "approach"), (pre, "pre-seat")), 1):
            rng = np.random.default_rng([search.seed, stream, count])
            seeds = [q_pulled, *self._found[-search.ik_seeds :]]
            seeds += [rng.uniform(lower, upper) for _ in range(search.ik_seeds)]
            with self.phase("screening"):
                found = reach_pose(self.robot, scene, self.ik, goal, seeds, avoid=True)
            clear = [r.q for r in found if r.clearance >= self.carry_ds]
            clear = clear[: search.configurations]
            label = f"{name} carry" if to == "approach" else f"{name} carry to the pre-seat"
            if not clear:
                self.record(
                    {**where, "stage": f"{label} (IK)"}, False, "no IK solution clear of d_s"
                )
            for c, q_goal in enumerate(clear):
                here = {**where, "carry_to": to, "carry_configuration": c}
                carry = self.transfer(
                    f"{name} carry", name, q_pulled, q_goal, seats, seated, name, here, grip
                )
                if carry is None:
                    continue
                if to == "approach":
                    first = self.path_stage(
                        f"{name} approach",
                        name,
                        [(s.frame, self.fk(q_goal), 0.0), (s.frame, pre, config.times.approach)],
                        holds=name,
                        seated=seated,
                        safety_distance=self.carry_ds,
                    )
                    stages = [first, *later]
                else:  # the insert from where the transfer ends
                    xyz, rpy = in_frame(self.plant.frame(s.frame), self.fk(q_goal))
                    insert = dict(later[0])
                    insert["path"] = [{**later[0]["path"][0], "xyz": xyz, "rpy": rpy}]
                    insert["path"] += later[0]["path"][1:]
                    stages = [insert, *later[1:]]
                job = self.job(stages, seats, grips, q_goal, search.rate_hz)
                q = self.chain(job, q_goal, here)
                if q is not None:
                    return [carry, *stages], q
        return None

    def transfer(
        self, name, segment, start, goal, seats, seated, holds, where, grip=None
    ) -> dict | None:
        """A transfer stage from ``start`` to ``goal`` that plans and passes at the
        screening rate (``transfer_seeds`` seeds tried), with its ``via``; or None.
        The plate ``holds`` is held by its chosen grip, or by ``grip``."""
        grips = {n: self.chosen[n] for n in seated if n in self.chosen}
        if holds is not None:
            grips[holds] = grip or self.chosen[holds]
        fields = {"seated": list(seated), "holds": holds, "safety_distance": self.carry_ds}
        stage = self.transfer_stage(name, segment, goal, **fields)
        for s in range(self.config.search.transfer_seeds):
            job = self.job([stage], seats, grips, start, self.config.search.rate_hz, s)
            run = self.attempt(
                job, 0, Resume(start, ()), {**where, "transfer_seed": s}, "transfers"
            )
            if run is None:
                self.note(f"{name}: {self.outcome.candidates[-1]['reason'][:120]}")
            else:
                planned = job.planned(0)
                assert planned is not None
                return {**stage, "via": [self.values(q) for q in planned[1:-1]]}
        return None

    @property
    def chosen(self) -> dict[str, Grip]:
        return self._chosen

    def install(self, roll: float | None) -> list[Pick] | None:
        """The install at the dam's ``roll``, segment by segment, or None."""
        seats = self.seats(roll)
        where = {"phase": "install", "seat_roll_deg": None if roll is None else deg(roll)}
        self._chosen: dict[str, Grip] = {}
        picks: list[Pick] = []
        at = "given seats" if roll is None else f"seat roll {where['seat_roll_deg']:g} deg"
        for name in self.order:
            self.note(f"{at}: {name}")
            last = picks[-1].q_withdrawn if picks else None
            pick = self.pick(name, seats, [p.segment for p in picks], last, where)
            if pick is None:
                self.note(f"{at}: no way to install {name}")
                return None
            self.note(
                f"{at}: {name} by grip {pick.grip.name} "
                f"from manway roll {deg(pick.roll):g} deg, approach {pick.approach:g} m"
            )
            picks.append(pick)
            self._chosen[name] = pick.grip
        for target in (picks[-1].q_take, picks[0].q_take):  # where the crew last was, or first
            park = self.transfer(
                f"{picks[-1].segment} return",
                picks[-1].segment,
                picks[-1].q_withdrawn,
                target,
                seats,
                self.order,
                None,
                {**where, "segment": "park"},
            )
            if park is not None:
                picks[-1].stages.append(park)
                self.park_stage = park
                self.park = target
                return picks
        return None

    def run(self) -> Outcome:
        """Search, then verify; the outcome (see the module docstring). A search that
        spends its budget of candidates stops there: not ok, ``budget_spent``, and
        ``blocked`` the candidate that got furthest."""
        try:
            return self.search()
        except BudgetSpent:
            self.outcome.budget_spent = True
            self.outcome.blocked = furthest(self.outcome.candidates, self.order)
            self.note(f"the search's budget of {self.config.search.candidates} candidates spent")
            return self.outcome

    def search(self) -> Outcome:
        """The search over the dam's rolls, each plan found verified (:meth:`run`)."""
        outcome = self.outcome
        for name in self.order:
            size = sorted(self.grips[name][0].payload.size)  # its section: the two least
            reason = section_fit(name, (size[1], size[0]), self.manway_bore, self.carry_ds)
            if reason is not None:
                where = {"phase": "screening", "segment": name, "stage": "manway"}
                outcome.blocked = self.record(where, False, reason)
                return outcome
        seat_rolls: list[float | None] = [None]
        if self.dam:
            seat_rolls = list(rolls(self.config.seat.rolls, self.config.seat.only))
        verifications = 0
        passes = [(False, roll) for roll in seat_rolls] + [(True, roll) for roll in seat_rolls]
        for joint_carries, roll in passes:
            if verifications >= self.config.search.verifications:
                break
            if joint_carries and not self.joint_carries:
                self.joint_carries = True
                self.note("no plan with straight carries: carries in joint space too")
            seats = self.seats(roll)
            home = self.plant.home(self.robot.n)
            check = self.transfer_stage("seats", self.order[0], home, seated=self.order)
            try:
                self.job([check], seats, {n: g[0] for n, g in self.grips.items()}, home, 1.0)
            except ConfigError as exc:
                self.record(
                    {"phase": "install", "seat_roll_deg": deg(roll), "stage": "seat"},
                    False,
                    str(exc),
                )
                continue
            picks = self.install(roll)
            if picks is None:
                continue
            removal = self.removal(picks, roll)
            if removal is None:
                continue
            grips = {p.segment: p.grip for p in picks}
            install = [stage for p in picks for stage in p.stages]
            verifications += 1
            good = self.verify_both(
                {
                    "install": (install, seats, grips, picks[0].seed, roll),
                    "remove": (removal, seats, grips, self.park, roll),
                }
            )
            if good:
                outcome.ok = True
                outcome.install = self.job_file(install, seats, grips, picks[0].seed)
                outcome.remove = self.job_file(removal, seats, grips, self.park)
                outcome.payloads = {
                    payload_file(n): g.config.model_copy(update={"name": f"{n}_{g.name}"})
                    for n, g in grips.items()
                }
                outcome.choice = {
                    "seat_roll_deg": None if roll is None else deg(roll),
                    "segments": {
                        p.segment: {
                            "grip": p.grip.name,
                            "manway_roll_deg": deg(p.roll),
                            "approach_m": p.approach,
                        }
                        for p in picks
                    },
                }
                return outcome
        outcome.blocked = furthest(outcome.candidates, self.order)
        return outcome

    def job_file(self, stages: list[dict], seats: dict, grips: dict, q: np.ndarray) -> dict:
        """A job file's content: its stages at the job's rate, validated."""
        job = self.job(stages, seats, grips, q, self.config.rate_hz)
        return job.config.model_dump(mode="json", exclude_defaults=False)


class BudgetSpent(Exception):  # noqa: N818 - a signal that ends the search, not an error
    """The search has recorded its budget of candidates (``search.candidates``)."""


def furthest(candidates: list[dict], order: list[str]) -> dict | None:
    """The failed candidate that got furthest: of the latest phase, then of the latest
    segment in the install ``order`` (the removal's: the earliest), the one with the
    largest clearance."""
    phases = {"screening": 0, "install": 1, "removal": 2, "verification": 3}
    failed = [c for c in candidates if not c["ok"]]
    if not failed:
        return None

    def reached(c: dict) -> int:
        k = order.index(c["segment"]) if c.get("segment") in order else len(order)
        return -k if c.get("phase") == "removal" else k

    return max(
        failed,
        key=lambda c: (phases.get(c.get("phase"), 0), reached(c), c.get("clearance_m", -math.inf)),
    )


def rolls(count: int, only: tuple[float, ...] | None) -> list[float]:
    """The rolls tried (rad): ``only``, else ``count`` equal steps from 0."""
    return list(only) if only is not None else [2 * math.pi * k / count for k in range(count)]


def _stage_fields(fields: dict) -> dict:
    return {k: v for k, v in fields.items() if v is not None and v != []} | (
        {"seated": list(fields.get("seated") or [])}
    )


def _r9(value: float) -> float:
    return round(float(value), 9)
