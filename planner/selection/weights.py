"""Weight profiles of the branch selection: named sets of cost-term weights.

A profile is data; the cost terms that read it are in :mod:`planner.selection.costs`. Motion is in
(weighted) radians, time in seconds; every penalty is in the same unit as the profile's main
term, so ``wrist = 2.0`` means "a waypoint at the wrist singularity costs as much as 2 rad of
weighted motion" (in the ``time`` and ``cycle-time`` profiles: seconds). A job file adds its own
profiles under ``[weights.NAME]``, optionally starting from a named one (``base = "paper"``) and
overriding any field. The ``cycle_time`` term needs the plan's control period and the linear
moves' paths: the pipeline adds it (:mod:`planner.selection.cycle_time`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

from ..errors import JobError


@dataclass(frozen=True)
class Profile:
    name: str
    description: str = ""
    #: weight of sum_j w_j |dq_j| (rad); 0 disables the motion term
    motion: float = 1.0
    #: per-joint weights w_j of the motion term (the paper: large joints cost more)
    joint_weights: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    #: weight of the move-time estimate max_j |dq_j| / (v_j * fj / 100) (s)
    time: float = 0.0
    #: weight of each move's real duration (s): the rest-to-rest ruckig time of a MOVJ at its FJ
    #: (whole control periods), the linear time law's of a MOVL, plus the return home
    #: (planner/selection/cycle_time.py; the sum is the cycle with an exact stop at every waypoint)
    cycle_time: float = 0.0
    #: wrist singularity: penalty * (1 - |sin theta5| / threshold)^2 below the threshold
    wrist: float = 0.0
    wrist_threshold_deg: float = 10.0
    #: extra penalty for a move whose theta5 passes through 0 or 180 deg (a wrist flip en route)
    wrist_cross: float = 0.0
    #: shoulder singularity (wrist centre near the J1 axis), below threshold_mm
    shoulder: float = 0.0
    shoulder_threshold_mm: float = 50.0
    #: elbow singularity (arm stretched or folded): |sin(theta3 + phi)| below the threshold
    elbow: float = 0.0
    elbow_threshold: float = 0.1
    #: joint-limit margin: penalty * (1 - margin / threshold)^2 below the threshold
    limit: float = 0.0
    limit_threshold_deg: float = 10.0
    #: per configuration label (shoulder, elbow, wrist) that changes between waypoints
    config_change: float = 0.0
    #: clearance (a job with a cell, planner/cell): penalty * (1 - (d - clearance) / threshold)^2
    #: where a waypoint's configuration comes within the job's clearance_mm plus threshold_mm of an
    #: obstacle or of itself (d: its least distance to anything checked); 0 farther
    clearance: float = 0.0
    clearance_threshold_mm: float = 100.0
    #: hard constraint: no joint may move more than this in one move (deg); None = no limit
    max_step_deg: tuple[float, ...] | None = None

    def validate(self, where: str) -> "Profile":
        errs = []
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and (not math.isfinite(v) or v < 0):
                errs.append((f"{where}.{f.name}", f"expected a finite number >= 0, got {v!r}"))
        if len(self.joint_weights) != 6 or any(not math.isfinite(w) or w < 0 for w in self.joint_weights):
            errs.append((f"{where}.joint_weights", f"expected 6 numbers >= 0, got {list(self.joint_weights)}"))
        if self.max_step_deg is not None and (len(self.max_step_deg) != 6 or any(not s > 0 for s in self.max_step_deg)):
            errs.append((f"{where}.max_step_deg", f"expected 6 numbers > 0, got {list(self.max_step_deg)}"))
        for name in ("wrist_threshold_deg", "shoulder_threshold_mm", "elbow_threshold", "limit_threshold_deg",
                     "clearance_threshold_mm"):
            if not getattr(self, name) > 0:
                errs.append((f"{where}.{name}", f"expected > 0, got {getattr(self, name)!r}"))
        if self.motion == 0 and self.time == 0 and self.cycle_time == 0:
            errs.append((where, "needs motion > 0 or time > 0 or cycle_time > 0 (otherwise every path costs the same)"))
        if errs:
            raise JobError(errs)
        return self


PROFILES: dict[str, Profile] = {p.name: p for p in (
    Profile("paper", "The paper's 'minimum rotary angle', favouring the small (wrist) joints over the large ones",
            joint_weights=(4.0, 4.0, 3.0, 1.0, 1.0, 1.0)),
    Profile("uniform", "Plain total joint motion sum_j |dq_j|, every joint alike"),
    Profile("wrist-averse", "Paper weights, plus keeping away from theta5 = 0 and never flipping the wrist en route",
            joint_weights=(4.0, 4.0, 3.0, 1.0, 1.0, 1.0), wrist=3.0, wrist_threshold_deg=15.0, wrist_cross=5.0),
    Profile("singularity-averse", "Paper weights, plus margins to every singularity and to the joint limits",
            joint_weights=(4.0, 4.0, 3.0, 1.0, 1.0, 1.0), wrist=3.0, wrist_threshold_deg=15.0, wrist_cross=5.0,
            shoulder=3.0, elbow=3.0, limit=2.0, config_change=1.0),
    Profile("time", "Move time: each MOVJ lasts about max_j |dq_j| / (v_j fj/100) (joint velocity limits)",
            motion=0.0, time=1.0),
    Profile("cycle-time", "Cycle time: each move's real duration (ruckig rest to rest at its FJ, the linear time "
                          "law for MOVL, the return home), summed exactly",
            motion=0.0, cycle_time=1.0),
)}

_FIELDS = {f.name for f in fields(Profile)}


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _value(where: str, key: str, v):
    """A ``[weights.NAME]`` value as the Profile field ``key`` holds it; a JobError naming the
    field otherwise (a weight given as text, a flag, a list where a number belongs)."""
    if key == "description":
        if not isinstance(v, str):
            raise JobError([(f"{where}.{key}", f"expected text, got {v!r}")])
        return v
    if key == "joint_weights":
        if not isinstance(v, list) or not all(_number(x) for x in v):
            raise JobError([(f"{where}.{key}", f"expected a list of numbers, got {v!r}")])
        return tuple(float(x) for x in v)
    if key == "max_step_deg" and v is None:
        return None
    if not _number(v):
        raise JobError([(f"{where}.{key}", f"expected a number, got {v!r}")])
    return float(v)


def get_profile(name: str, user: dict[str, dict] | None = None) -> Profile:
    """A named profile: the job's own ``[weights.NAME]`` first, then the built-in ones."""
    user = user or {}
    if name in user:
        spec = dict(user[name])
        base_name = spec.pop("base", None)
        where = f"weights.{name}"
        if base_name is not None and base_name not in PROFILES:
            raise JobError([(f"{where}.base", f"unknown profile {base_name!r} (known: {', '.join(sorted(PROFILES))})")])
        base = PROFILES[base_name] if base_name else Profile(name)
        unknown = sorted(set(spec) - _FIELDS)
        if unknown:
            raise JobError([(where, f"unknown key(s) {', '.join(unknown)} (allowed: base, {', '.join(sorted(_FIELDS - {'name'}))})")])
        kw: dict[str, Any] = {k: _value(where, k, v) for k, v in spec.items()}
        return replace(base, name=name, **kw).validate(where)
    if name in PROFILES:
        return PROFILES[name]
    known = sorted(set(PROFILES) | set(user))
    raise JobError([("profile", f"unknown weight profile {name!r} (known: {', '.join(known)})")])


__all__ = ["Profile", "PROFILES", "get_profile"]
