"""The removal's search, a part of :class:`dampath.planning.Planning`: the install run
backwards, segment by segment in the reverse order (docs/plants.md, "The whole job").

From the park, each segment is reached (the install's transfer into its take, reversed),
approached and taken at its seat, withdrawn, carried out to its pulled-out configuration
(planned by OMPL), and pushed into the manway through the install's pull-out backwards;
the last one out, the gripper backs out empty. Every stage runs at the screening rate in a
candidate job (``Planning.chain``), and every failure is recorded.
"""

from __future__ import annotations

import numpy as np

from dampath.errors import ScenarioError
from dampath.job import job_start
from dampath.plan import Pick, along_axis, deg


class RemovalSearch:
    """The removal's methods of :class:`~dampath.planning.Planning` (which holds the
    configuration, the plant's frames and the candidate jobs they use)."""

    def reverse(self, stage: dict, name: str, goal: np.ndarray) -> dict:
        """A transfer stage of the install run backwards, renamed ``name`` (its segment
        the name's first word): to ``goal``
        (where the install's started), through its via in the reverse order, empty, in
        the same scene (the removal is then where the install was)."""
        fields = {k: v for k, v in stage.items() if k not in ("name", "transfer", "via")}
        segment = name.split(" ")[0]
        via = [*reversed(stage["via"])]
        return {
            "name": name,
            **fields,
            "segment": segment,
            "transfer": self.values(goal),
            "via": via,
        }

    def removal(self, picks: list[Pick], roll: float | None) -> list[dict] | None:
        """The removal's stages, in the reverse order, passing at the screening rate."""
        seats, config = self.seats(roll), self.config
        s, ds = config.seat, (self.carry_ds, config.safety.insert)
        where = {"phase": "removal", "seat_roll_deg": None if roll is None else deg(roll)}
        remaining = [p.segment for p in picks]
        stages: list[dict] = []
        grips = {p.segment: p.grip for p in picks}
        first = picks[-1]
        reach = self.reverse(self.park_stage, f"{first.segment} reach", first.q_withdrawn)
        try:  # START, as the removal's run will make it, at the park pose
            q = job_start(self.job([reach], seats, grips, self.park, config.search.rate_hz)).q
        except ScenarioError as exc:
            self.record({**where, "stage": "START"}, False, str(exc))
            return None
        for i in reversed(range(len(picks))):
            pick = picks[i]
            name, grip = pick.segment, pick.grip
            seat_tool = self.seat_tool(seats[name], grip)
            pre = along_axis(self.nozzle, seat_tool, -s.pre_seat)
            rest = [n for n in remaining if n != name]
            at = {**where, "segment": name, "grip": grip.name}
            if i < len(picks) - 1:  # the install's transfer into the next take, reversed
                arrival = picks[i + 1].arrival
                assert arrival is not None
                reach = self.reverse(arrival, f"{name} reach", pick.q_withdrawn)
            if (
                self.chain(
                    self.job([reach], seats, grips, q, config.search.rate_hz), q, at, "removal"
                )
                is None
            ):
                return None
            stages.append(reach)
            local = [
                self.path_stage(
                    f"{name} approach and take",
                    name,
                    [(s.frame, pre, 0.0), (s.frame, seat_tool, config.times.insert)],
                    seated=remaining,
                    safety_distance=ds[1],
                ),
                self.path_stage(
                    f"{name} withdraw",
                    name,
                    [(s.frame, seat_tool, 0.0), (s.frame, pre, config.times.release)],
                    holds=name,
                    seated=rest,
                    safety_distance=ds[1],
                ),
            ]
            job = self.job(local, seats, grips, pick.q_withdrawn, config.search.rate_hz)
            q = self.chain(job, pick.q_withdrawn, at, "removal")
            if q is None:
                return None
            stages += local
            out = self.transfer(f"{name} carry out", name, q, pick.q_pulled, seats, rest, name, at)
            if out is None:
                return None
            stages.append(out)
            done = self.into_manway(pick, seats, grips, rest, i == 0, at)
            if done is None:
                return None
            local, q = done
            stages += local
            remaining = rest
        return stages

    def into_manway(
        self, pick: Pick, seats: dict, grips: dict, rest: list[str], last: bool, at: dict
    ) -> tuple[list[dict], np.ndarray] | None:
        """The removal's hand-over of ``pick``'s segment from its pulled-out
        configuration: the install's pull-out backwards (a transfer through its
        configurations) to the take, or to the last of them with every joint 0.01 (rad or
        m) inside its limits (a take on a limit cannot be reached at speed: the limit's
        rows hold the last ticks back), or the tool's path into the manway; then, for the
        ``last`` one out, the gripper backs out empty (through the pull-out's configurations
        after a transfer, else along the axis). The stages and where they end."""
        h, config = self.config.handover, self.config
        lower, upper = self.robot.limits.lower, self.robot.limits.upper
        inside = [
            q for q in pick.pull_path if np.all(q - lower > 0.01) and np.all(upper - q > 0.01)
        ]
        fields = {"holds": pick.segment, "seated": rest, "safety_distance": self.carry_ds}
        name = f"{pick.segment} into the manway"
        options = []
        for goal, via in ((pick.q_take, pick.pull_path), (inside[0] if inside else None, None)):
            if goal is None:
                continue
            if via is None:
                k = next(j for j, q in enumerate(pick.pull_path) if q is goal)
                via = pick.pull_path[k + 1 :]
            stage = self.transfer_stage(name, pick.segment, goal, **fields)
            options.append((stage | {"via": [self.values(v) for v in reversed(via)]}, goal))
        path = self.path_stage(
            name,
            pick.segment,
            [(h.frame, pick.pulled, 0.0), (h.frame, pick.take, config.times.into_manway)],
            **fields,
        )
        options.append((path, None))
        for stage, goal in options:
            local = [stage]
            take = pick.take if goal is None else self.fk(goal)
            if last and goal is not None:  # back out empty through the pull-out's configurations
                k = next((j for j, q in enumerate(pick.pull_path) if q is goal), -1)
                back = self.transfer_stage(
                    f"{pick.segment} hand over",
                    pick.segment,
                    pick.q_pulled,
                    seated=rest,
                    safety_distance=self.carry_ds,
                )
                local.append(back | {"via": [self.values(v) for v in pick.pull_path[k + 1 :]]})
            elif last:
                pulled = along_axis(self.manway, take, -h.pull_out)
                local.append(
                    self.path_stage(
                        f"{pick.segment} hand over",
                        pick.segment,
                        [(h.frame, take, 0.0), (h.frame, pulled, config.times.hand_over)],
                        seated=rest,
                        safety_distance=self.carry_ds,
                    )
                )
            job = self.job(local, seats, grips, pick.q_pulled, config.search.rate_hz)
            q = self.chain(job, pick.q_pulled, at, "removal")
            if q is not None:
                return local, q
        return None
