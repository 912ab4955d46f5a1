"""The planner's plain data, below every stage and face: what a selection produced
(:class:`SelectionReport`), a planned job (:class:`Plan`) and its one summary
(:class:`PlanSummary`, built by :func:`plan_summary`), which the CLI, the service, batch and the
outputs all read instead of each assembling their own.

Nothing here computes or does I/O, and nothing here imports a stage at run time (the types
below are for annotations only), so every module may import it without a cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from robots import RobotSpec

    from .selection.candidates import Candidates
    from .job import Job
    from .selection.select import Selection
    from .selection.weights import Profile
    from .timing.trajectory import Trajectory


@dataclass
class SelectionReport:
    """Targets, candidates and the chosen configuration sequence of a job
    (:func:`planner.pipeline.run_selection`). ``job`` is the job the stages ran on: the user's
    with its approach and retract moves as waypoints (``source_job`` is the user's then)."""

    job: Job
    robot: RobotSpec              # with the job's tool
    profile: Profile
    T_base_tcp: np.ndarray        # (W, 4, 4) the waypoints' targets in the base frame, m
    q_start: np.ndarray           # (6,) the start configuration, rad
    #: every waypoint's candidates; None in a :class:`Plan`'s report (:func:`planner.pipeline.plan`
    #: drops them once the path is chosen: the selection keeps what the outputs read of them,
    #: ``branch``, ``sin_theta5`` and ``candidate_counts``)
    candidates: Candidates | None
    selection: Selection
    segments: dict                # waypoint index -> planner.selection.movl.Segment
    cell: Any = None              # planner.cell.Cell of a job with a cell, else None
    cell_report: Any = None       # planner.selection.collision.CellReport (what the cell dropped and refused)
    #: the job as the user gave it, when ``job`` is its expansion (planner/approach.py: approach
    #: and retract moves as plain waypoints); None: ``job`` is the user's
    source_job: Job | None = None
    #: per waypoint of ``job``: (the user's waypoint index, role "approach" | "target" | "retract")
    #: (planner.approach.Origin); None: each is the user's own (role "target")
    origin: tuple | None = None

    @property
    def user_job(self) -> Job:
        """The job as the user gave it (plan.json's, the log's)."""
        return self.source_job if self.source_job is not None else self.job


@dataclass
class Plan:
    """A planned job: the selection, its time law and the robot program (no I/O was done)."""

    selection: SelectionReport
    trajectory: Trajectory
    dialect: str
    #: the program's files, ``{file name: text}``, the program first (KRL: ``NAME.src`` then its
    #: ``NAME.dat``), each named as the controller wants it (:meth:`planner.post.Dialect.file_stem`)
    program_files: dict
    stage_seconds: dict
    created_ns: int = 0          # wall-clock time the plan was made (ns since the epoch): the log's start

    @property
    def program_file(self) -> str:
        """The program's file name (the one a controller runs)."""
        return next(iter(self.program_files))

    @property
    def program_text(self) -> str:
        """The program's text (its data file, if any, is in ``program_files``)."""
        return self.program_files[self.program_file]


@dataclass(frozen=True)
class PlanSummary:
    """What every face reports about a plan, in plain values (degrees, seconds)."""

    job: str
    robot: str
    robot_title: str
    profile: str
    mode: str
    dialect: str
    waypoints: int
    cycle_time_s: float
    samples: int
    dt_s: float
    cost: float | None            # None when not finite
    joints_deg: list              # (W, 6) the chosen controller joints
    labels: list                  # the configuration label of each waypoint (``LUN``...)
    motion_deg: float             # the joint motion of the whole sequence, summed over joints
    configuration_changes: int
    selection_warnings: list
    timing_notes: list
    program_files: list           # the program first

    @property
    def warnings(self) -> list:
        """The selection's warnings, then the time law's notes."""
        return self.selection_warnings + self.timing_notes

    @property
    def program_file(self) -> str:
        return self.program_files[0]

    def service_dict(self) -> dict:
        """The summary of the HTTP API (``/v1/plan``, ``/v1/jobs/{id}``; planner/service/openapi.json)."""
        return {"job": self.job, "robot": self.robot, "profile": self.profile, "mode": self.mode,
                "cycle_time_s": self.cycle_time_s, "waypoints": self.waypoints, "joints_deg": self.joints_deg,
                "labels": self.labels, "warnings": self.warnings, "program_file": self.program_file,
                "program_files": list(self.program_files), "dialect": self.dialect}


def plan_summary(p: Plan) -> PlanSummary:
    """The one summary of a plan (:class:`PlanSummary`)."""
    rep, traj = p.selection, p.trajectory
    sel = rep.selection
    return PlanSummary(
        job=rep.job.name, robot=rep.robot.name, robot_title=rep.robot.title, profile=rep.profile.name,
        mode=traj.mode, dialect=p.dialect, waypoints=len(rep.job.waypoints), cycle_time_s=float(traj.duration),
        samples=int(len(traj.t)), dt_s=float(traj.dt), cost=float(sel.cost) if math.isfinite(sel.cost) else None,
        joints_deg=[[float(x) for x in row] for row in np.degrees(sel.q)], labels=[lab.short for lab in sel.labels],
        motion_deg=float(sel.motion_per_joint_deg.sum()), configuration_changes=len(sel.label_changes),
        selection_warnings=list(sel.warnings), timing_notes=list(traj.notes), program_files=list(p.program_files))
