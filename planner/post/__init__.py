"""Postprocessors: a planned job -> the robot controller's program text, one package per dialect.

The interface is small (:class:`Dialect`): program start and end, a joint move, a linear move,
speed and blending on each move, comments; and :meth:`Dialect.parse` reads the emitted text
back into the same instructions, so every program is checked against the plan before it is
written (:func:`emit_checked`).

Each dialect is a package ``planner/post/<name>/``: its ``__init__.py`` holds the vendor's facts
with their sources (the docstring), the :class:`Dialect` subclass and ``DIALECT``, the instance
:func:`get_dialect` returns; the subclass delegates to ``writer.py`` (the text) and ``reader.py``
(the text read back, strictly), ``config.py`` where the vendor has configuration data (the
bits from the joints), and a module both sides use where they share more than the interface
(``syntax.py``; KUKA's ``motion.py``). What the dialects print alike (numbers, orientations,
identifiers) is :mod:`planner.post._numbers`, the 3-vector arithmetic of the configuration data
:mod:`planner.post._vec`. Adding a dialect is adding its package and its
name to :data:`DIALECTS`; the dialect tests (``tests/post/test_post_dialects.py``) then run it.
"""

from __future__ import annotations

import importlib
import operator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .. import registry as _registry
from ..errors import PlanningError
from ._numbers import matrix_of_rpy_deg, transform_of_mm_deg

if TYPE_CHECKING:
    from robots import RobotSpec

#: parse-back tolerance on joint values and angles, degrees (the issue's acceptance figure)
PARSE_TOL_DEG = 1e-4
#: parse-back tolerance on Cartesian positions, mm
PARSE_TOL_MM = 1e-4
#: parse-back tolerance of the frames a program states: position (m) and rotation (rad)
FRAME_TOL_M, FRAME_TOL_RAD = 1e-9, 1e-9


@dataclass(frozen=True)
class JointMove:
    joints_deg: tuple[float, ...]        # controller joints, every axis
    fj: float                            # joint feed, percent
    pl: int                              # blending level
    only_axes: tuple[int, ...] | None = None   # write only these axes (a move that changes few axes)
    duration_s: float | None = None      # the planned duration of the move, for --timing plan (None: feeds only)
    name: str | None = None              # the target's name (the waypoint's), for dialects that name positions


@dataclass(frozen=True)
class LinearMove:
    xyz_mm: tuple[float, float, float]
    rpy_deg: tuple[float, float, float]  # Z-Y-X (roll, pitch, yaw) of the TCP in the work frame
    fl_mm_s: float
    pl: int
    joints_deg: tuple[float, ...] | None = None   # the planned joints at the target (for configuration data)
    config: tuple | None = None          # the vendor's configuration data as read back (None: not written)
    duration_s: float | None = None      # the planned duration of the move, for --timing plan (None: feed only)
    name: str | None = None              # the target's name (the waypoint's), for dialects that name positions


@dataclass(frozen=True, eq=False)
class Frames:
    """What every program states so that the controller runs it as planned: the tool the
    joint values and the Cartesian targets assume (``T_flange_tcp``, flange -> TCP) and the work
    frame the Cartesian targets are given in (``T_base_work``, robot base -> work), both (4, 4)
    in metres, with the controller's tool and frame numbers for the dialects that index them, and
    the tool's load when the job gives one (else the dialect's stated default)."""

    T_flange_tcp: np.ndarray
    T_base_work: np.ndarray
    tool_number: int = 1
    frame_number: int = 1
    tool_mass_kg: float | None = None
    tool_cog_mm: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class Program:
    name: str
    moves: list = field(default_factory=list)
    comments: list = field(default_factory=list)
    frames: Frames | None = None
    robot: RobotSpec | None = None       # with the tool: for configuration data and the check


class Dialect:
    """One controller language."""

    name = ""
    extension = ""
    #: what PL means at a corner between two linear moves: "distance" (the blend zone's radius in
    #: mm, which the trajectory keeps: :mod:`planner.timing.blend`), or None (the trajectory stops
    #: there and the program says PL 0)
    linear_blend: str | None = None
    #: the largest joint feed (FJ, percent) a joint move of this language can state (Syntec's FJ
    #: goes to 200; KRL's $VEL_AXIS and a TP's J speed stop at 100): the pipeline refuses a
    #: return home above it with the option that fixes it (:func:`planner.pipeline.plan`)
    max_fj_percent: float = 200.0

    def file_stem(self, program_name: str) -> str:
        """The program file's name without its extension, as the controller wants it (KRL: the DEF
        name; default ``program``)."""
        return "program"

    #: the extension of the program's data file (KRL: ``dat``, the ``DEFDAT`` list of the targets
    #: the ``.src`` names), written beside the program with the same stem; None: one file
    data_extension: str | None = None

    def emit(self, program: Program) -> str:   # pragma: no cover - interface
        """The program file's text."""
        raise NotImplementedError

    def emit_data(self, program: Program) -> str:   # pragma: no cover - interface
        """The data file's text (only for a dialect with a ``data_extension``)."""
        raise NotImplementedError

    def parse(self, text: str, data: str | None = None) -> list:   # pragma: no cover - interface
        """The moves of the program ``text`` (and its data file's ``data``, for a dialect with one)."""
        raise NotImplementedError

    def refuse_data(self, data: str | None) -> None:
        """For a dialect whose program is one file (no ``data_extension``): a data file given to
        :meth:`parse` is a PostError, not silently ignored."""
        if data is not None:
            raise PostError(f"{self.name}: a {self.extension} program is one file, it has no separate data file")

    #: the program states the tool and the work frame (:class:`Frames`) and :meth:`parse_frames`
    #: reads them back; False: the cell must set them as the module docstring says
    states_frames = False
    #: the language can state a move's duration (RAPID ``\\T``, Fanuc ``sec``, URScript ``t=``):
    #: with ``--timing plan`` the moves carry ``duration_s`` and the program states them; False:
    #: the feeds stay and the plan says so
    states_durations = False
    #: the program's last move is an exact stop whatever its PL (the trajectory ends at rest, and a
    #: controller asked to blend a last point warns or stops anyway: KUKA "approximation not
    #: possible"); False: the dialect writes the PL as planned (Syntec: the paper's Fig. 17)
    final_exact_stop = True
    #: the time a stated duration reads back to, s (the dialect's number format)
    DURATION_TOL_S = 1e-6
    #: the dialect rounds a duration up to its resolution (a slower move never breaks a limit): the
    #: read-back may then be longer than the plan's by up to DURATION_TOL_S, never shorter
    DURATION_ROUNDS_UP = False
    #: the language states the tool's load (KRL $LOAD, RAPID tload, URScript set_payload): a load the
    #: job gives must read back; False: the cell's own load data applies (the module docstring says so)
    states_load = False
    #: the language numbers its tools and frames (Fanuc UTOOL/UFRAME, ...): the numbers read back
    #: must be the plan's; False (URScript, Syntec): the program has none, only the values count
    numbers_frames = True

    def parse_frames(self, text: str) -> Frames | None:   # pragma: no cover - interface
        """The tool and work frame the program text states (None: it states none)."""
        return None

    #: the IK solver classes (``kinematics.ik.solver_class``: names of
    #: ``kinematics.solvers.REGISTRY``) on whose geometry the vendor's configuration data
    #: (:meth:`configuration`) is defined: the only classes this dialect programs. None: the
    #: program carries no configuration data (joint values, or Cartesian targets the controller
    #: solves itself), so it programs every class. A class not listed, a new one too, is refused
    #: before any work (:meth:`refusal`) until someone defines the data on its geometry from the
    #: vendor's manual and tests it against that definition.
    supported_classes: frozenset[str] | None = None
    #: the vendor's name for its configuration data, for :meth:`refusal`'s message
    configuration_data = "configuration data"

    def refusal(self, robot) -> str | None:
        """None when this dialect can program ``robot`` (a ``robots.RobotSpec`` or
        ``kinematics.Chain``: its IK solver class is among :attr:`supported_classes`, or the
        dialect writes no configuration data); otherwise why not, naming the robot, its solver
        class, the dialect, and the dialects that can program it. A robot no solver handles is
        not refused here (``kinematics.ik.no_solver_reason`` says why it cannot be planned)."""
        if self.supported_classes is None:
            return None
        from kinematics.fk import chain_of
        from kinematics.ik import solver_class
        cls = solver_class(robot)
        if cls is None or self.programs(cls):
            return None
        others = [get_dialect(n) for n in DIALECTS if n != self.name]
        fit = [d for d in others if d.programs(cls)]
        if fit:
            instead = "plan it with " + " or ".join(f"--dialect {d.name}" for d in fit) + " (the request's \"dialect\")"
            if all(d.supported_classes is None for d in fit):
                instead += ", whose programs carry no configuration data"
        else:
            instead = "no dialect programs this class yet"
        return (f"dialect: {self.name} cannot program robot {chain_of(robot).name!r} (IK solver class {cls}): "
                f"its {self.configuration_data} is defined on the geometry of the supported classes "
                f"({', '.join(sorted(self.supported_classes))}) only, and a Cartesian target with data made for "
                f"another geometry sends the controller to another configuration than the plan's; {instead}")

    def programs(self, solver_class: str) -> bool:
        """This dialect programs the arms of IK solver class ``solver_class`` (a name of
        ``kinematics.solvers.REGISTRY``): it writes no configuration data, or defines it there."""
        return self.supported_classes is None or solver_class in self.supported_classes

    def check_robot(self, robot) -> None:
        """A :class:`PostError` with :meth:`refusal`'s message when this dialect cannot program ``robot``."""
        why = self.refusal(robot)
        if why is not None:
            raise PostError(why)

    def configuration(self, robot, q) -> tuple | None:
        """The vendor's configuration data of controller joints ``q`` (rad, (6,)), as the dialect
        writes it with a Cartesian target (None: the dialect writes none). Two joint vectors with
        the same configuration data must be the same solution of the target's IK, 2*pi turns
        included: the controller model in :func:`emit_checked` checks that."""
        return None

    def configurations(self, robot, Q) -> list:
        """:meth:`configuration` of every row of ``Q`` (rad, (n, 6)); a dialect may compute them
        together (the same values)."""
        return [self.configuration(robot, q) for q in Q]


class PostError(PlanningError):
    """A program that does not read back as planned (a postprocessor bug), or a bad dialect."""


DIALECTS = _registry.DIALECTS        # the one list of dialect names (planner.registry: the faces read it too)


def get_dialect(name: str) -> Dialect:
    if name not in DIALECTS:
        raise PostError(f"dialect: unknown {name!r} (known: {', '.join(DIALECTS)})")
    return importlib.import_module(f"{__name__}.{name}").DIALECT


def emit_files(dialect: Dialect, program: Program) -> dict[str, str]:
    """The program's files, ``{extension: text}``, the program first, then its data file when the
    dialect has one; unchecked (:func:`emit_checked_files` reads them back)."""
    files = {dialect.extension: dialect.emit(program)}
    if dialect.data_extension is not None:
        files[dialect.data_extension] = dialect.emit_data(program)
    return files


def parse_files(dialect: Dialect, files: dict[str, str]) -> list:
    """The moves of a program's files (:func:`emit_files`), read together."""
    if dialect.data_extension is None:
        return dialect.parse(files[dialect.extension])
    return dialect.parse(files[dialect.extension], files.get(dialect.data_extension))


def emit_checked(dialect: Dialect, program: Program) -> str:
    """The program text, after reading it back and comparing every move with the plan (with its
    data file, for a dialect with one: :func:`emit_checked_files`)."""
    return emit_checked_files(dialect, program)[dialect.extension]


def emit_checked_files(dialect: Dialect, program: Program) -> dict[str, str]:
    """The program's files, ``{extension: text}`` (the program first, then its data file when the
    dialect has one), after reading them back together and comparing every move with the plan."""
    files = emit_files(dialect, program)
    text = files[dialect.extension]
    back = parse_files(dialect, files)
    frames = None
    if program.frames is not None and dialect.states_frames:
        frames = dialect.parse_frames(text)
        _check_frames(dialect, program.frames, frames)
    if len(back) != len(program.moves):
        raise PostError(f"{dialect.name}: the program reads back {len(back)} moves, the plan has {len(program.moves)}")
    tols = (PARSE_TOL_DEG,) * 6
    turns = _turns_deg(program.moves, back)
    for i, (want, got) in enumerate(zip(program.moves, back)):
        if type(want) is not type(got):
            raise PostError(f"{dialect.name}: move {i} reads back as {type(got).__name__}, planned {type(want).__name__}")
        if isinstance(want, JointMove):
            wj, gj = want.joints_deg, got.joints_deg      # (plain floats: 6 values are not worth an array)
            if want.only_axes is None and len(wj) == len(gj) == 6:     # every axis: the same test as below, in C
                off = any(map(operator.gt, map(abs, map(operator.sub, wj, gj)), tols))
            else:
                axes = want.only_axes if want.only_axes is not None else range(6)
                off = any(abs(wj[a] - gj[a]) > PARSE_TOL_DEG for a in axes)
            if off or abs(want.fj - got.fj) > 1e-9 or want.pl != got.pl:
                raise PostError(f"{dialect.name}: move {i} reads back as {got}, planned {want}")
            if want.duration_s is not None or got.duration_s is not None:
                _check_duration(dialect, i, want, got)
        else:
            wp, gp = want.xyz_mm, got.xyz_mm
            if len(wp) == len(gp) == 3:       # the test below, in C
                off = any(map(operator.gt, map(abs, map(operator.sub, wp, gp)), tols[:3]))
            else:
                off = bool(np.any(np.abs(np.subtract(wp, gp)) > PARSE_TOL_MM))
            if (off or _orientation_off(want.rpy_deg, got.rpy_deg, turns.get(i))
                    or abs(want.fl_mm_s - got.fl_mm_s) > 1e-9 or want.pl != got.pl):
                raise PostError(f"{dialect.name}: move {i} reads back as {got}, planned {want}")
            if got.config is None and program.robot is not None and want.joints_deg is not None and \
                    dialect.configuration(program.robot, np.radians(want.joints_deg)) is not None:
                raise PostError(f"{dialect.name}: move {i} states no configuration data, but the plan has one for it: "
                                f"the controller would choose the configuration")
            if got.config is not None:
                _check_configuration(dialect, program, frames, i, want, got)
            _check_duration(dialect, i, want, got)
    return files


def _check_duration(dialect: Dialect, i: int, want, got) -> None:
    """A duration the plan states must read back (to ``DURATION_TOL_S``); none may appear unplanned."""
    if want.duration_s is None and got.duration_s is None:
        return
    lo = 0.0 if dialect.DURATION_ROUNDS_UP else -dialect.DURATION_TOL_S
    if want.duration_s is None or got.duration_s is None or \
            not lo - 1e-12 <= got.duration_s - want.duration_s <= dialect.DURATION_TOL_S + 1e-12:
        raise PostError(f"{dialect.name}: move {i} duration reads back as {got.duration_s} s, planned {want.duration_s} s")


def _turns_deg(want_moves, got_moves) -> dict:
    """Move index -> :func:`_turn_deg` of every Cartesian move read back as one, in one batch
    (the same functions on (n, 3) arrays: equal to the move-by-move values to rounding, ~1e-16
    deg); empty when some orientation is not three finite numbers (the move-by-move check then
    raises what it raised)."""
    from kinematics.transforms import rotation_angle_between
    idx = [i for i, (w, g) in enumerate(zip(want_moves, got_moves))
           if type(w) is type(g) and isinstance(w, LinearMove)]
    if not idx:
        return {}
    try:
        Rw = matrix_of_rpy_deg(np.array([want_moves[i].rpy_deg for i in idx], dtype=float))
        Rg = matrix_of_rpy_deg(np.array([got_moves[i].rpy_deg for i in idx], dtype=float))
        if Rw.shape != (len(idx), 3, 3) or Rg.shape != Rw.shape:
            return {}
        return dict(zip(idx, np.degrees(rotation_angle_between(Rw, Rg)).tolist()))
    except Exception:       # noqa: BLE001  (the move-by-move check raises it, in its place)
        return {}


def _orientation_off(want_rpy, got_rpy, turn_deg: float | None = None) -> bool:
    """A Cartesian target's orientation does not read back: the turn between the planned and the
    read rotation is above ``PARSE_TOL_DEG`` (rotations, not angles: a reader that re-derives the
    angles from a quaternion or a rotation vector, and +-180, agree) and some written angle is
    more than ``PARSE_TOL_DEG`` (mod 360) from the plan's. The second clause holds a text to the
    acceptance figure number by number, as the joints and the positions are: three angles each
    rounded by up to h (Syntec's 4 decimals: h = 5e-5 deg) turn the Z-Y-X rotation by up to
    h * sqrt(3 + 2 |sin pitch|) (the roll and yaw axes are sin(pitch) apart from parallel), 1.12e-4
    deg near gimbal lock, so a correctly rounded Syntec MOVL could fail the turn alone.
    ``turn_deg``: the turn, already computed (:func:`_turns_deg`)."""
    if not (turn_deg if turn_deg is not None else _turn_deg(want_rpy, got_rpy)) > PARSE_TOL_DEG:
        return False
    return not all(abs((float(w) - float(g) + 180.0) % 360.0 - 180.0) <= PARSE_TOL_DEG
                   for w, g in zip(want_rpy, got_rpy))


def _turn_deg(rpy_a, rpy_b) -> float:
    """The angle (deg) between two orientations given as Z-Y-X roll, pitch, yaw in degrees."""
    from kinematics.transforms import rotation_angle_between
    return float(np.degrees(rotation_angle_between(matrix_of_rpy_deg(rpy_a), matrix_of_rpy_deg(rpy_b))))


def _check_configuration(dialect: Dialect, program: Program, frames: Frames | None, i: int, want: LinearMove,
                         got: LinearMove) -> None:
    """The controller model of a Cartesian target: re-solve it from the text alone (the target in
    the frames the text states) with every IK solution and 2*pi turn inside the limits, keep
    those whose configuration data is the written one, and require exactly one, the plan's joints
    (to ``PARSE_TOL_DEG``). A program that would make the controller pick another configuration,
    or leave it a choice, is a PostError naming the move."""
    import kinematics
    robot = program.robot
    if robot is None or want.joints_deg is None:
        raise PostError(f"{dialect.name}: move {i} carries configuration data but the program has no robot or "
                        f"planned joints to check it against")
    stated = frames if frames is not None else program.frames
    # a program without frames (a hand-made one) gives its targets in the base frame, as its writer does
    T_base_work = stated.T_base_work if stated is not None else np.eye(4)
    T = T_base_work @ transform_of_mm_deg(got.xyz_mm, got.rpy_deg)
    sol = kinematics.ik(robot, T, q_ref=np.radians(want.joints_deg))
    Qv = kinematics.variants(robot, sol).q
    cands = [q for q, c in zip(Qv, dialect.configurations(robot, Qv)) if c == got.config]
    planned = np.radians(want.joints_deg)
    if not cands:
        raise PostError(f"{dialect.name}: move {i}: no solution of its target has the written configuration "
                        f"{got.config}: the controller could not reach it as written")
    if len(cands) > 1:
        raise PostError(f"{dialect.name}: move {i}: {len(cands)} solutions of its target share the written "
                        f"configuration {got.config}: the controller would choose")
    err = np.degrees(np.abs(cands[0] - planned)).max()
    if err > PARSE_TOL_DEG:
        raise PostError(f"{dialect.name}: move {i}: the written configuration {got.config} selects joints "
                        f"{np.round(np.degrees(cands[0]), 4).tolist()}, {err:.3g} deg from the planned "
                        f"{np.round(want.joints_deg, 4).tolist()}")


def checked_frames(dialect: str, fr: Frames) -> Frames:
    """``fr`` with what every dialect writes of it validated: the tool and the work frame rigid
    (4, 4) transforms, the tool and frame numbers integers >= 0; a PostError naming the field."""
    from kinematics.errors import KinematicsError
    from kinematics.transforms import check_transform
    for what, T in (("T_flange_tcp", fr.T_flange_tcp), ("T_base_work", fr.T_base_work)):
        try:
            T = check_transform(T, f"{dialect}: frames.{what}")
        except KinematicsError as exc:
            raise PostError(str(exc)) from None
        if T.shape != (4, 4):
            raise PostError(f"{dialect}: frames.{what} must be one (4, 4) transform, got shape {T.shape}")
    for what, n in (("tool_number", fr.tool_number), ("frame_number", fr.frame_number)):
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise PostError(f"{dialect}: frames.{what} {n!r} is not a frame number (an integer >= 0)")
    return fr


def planned_joints(dialect: str, i: int, m: LinearMove) -> np.ndarray | None:
    """The planned joints (rad, (6,)) a Cartesian move's configuration data comes from, None when
    the move carries none; a PostError when they are not six finite values."""
    if m.joints_deg is None:
        return None
    q = np.radians(np.asarray(m.joints_deg, dtype=float))
    if q.shape != (6,) or not np.all(np.isfinite(q)):
        raise PostError(f"{dialect}: move {i}: needs six finite planned joint values, got {m.joints_deg}")
    return q


def _check_frames(dialect: Dialect, want: Frames, got: Frames | None) -> None:
    """The tool and work frame read back from the text equal the plan's (1e-6 mm, 1e-9 rad)."""
    if got is None:
        raise PostError(f"{dialect.name}: the program states no tool and work frame; the plan has them")
    from kinematics.transforms import rotation_angle_between
    for what, a, b in (("tool (flange -> TCP)", want.T_flange_tcp, got.T_flange_tcp),
                       ("work frame (base -> work)", want.T_base_work, got.T_base_work)):
        dp = float(np.linalg.norm(np.asarray(a)[:3, 3] - np.asarray(b)[:3, 3]))
        dr = float(rotation_angle_between(np.asarray(a)[:3, :3], np.asarray(b)[:3, :3]))
        if dp > FRAME_TOL_M or dr > FRAME_TOL_RAD:
            raise PostError(f"{dialect.name}: the {what} reads back {dp * 1e3:.3g} mm / {dr:.3g} rad off the plan's")
    if want.tool_mass_kg is not None and dialect.states_load:
        if got.tool_mass_kg is None or abs(got.tool_mass_kg - want.tool_mass_kg) > 1e-9 or got.tool_cog_mm is None \
                or np.abs(np.subtract(got.tool_cog_mm, want.tool_cog_mm)).max() > FRAME_TOL_M * 1e3:  # type: ignore[arg-type]  # set with tool_mass_kg (job.Tool)
            raise PostError(f"{dialect.name}: the tool load reads back as {got.tool_mass_kg} kg at {got.tool_cog_mm} mm, "
                            f"planned {want.tool_mass_kg} kg at {want.tool_cog_mm} mm")
    if dialect.numbers_frames and (want.tool_number, want.frame_number) != (got.tool_number, got.frame_number):
        raise PostError(f"{dialect.name}: tool/frame numbers read back as {got.tool_number}/{got.frame_number}, "
                        f"planned {want.tool_number}/{want.frame_number}")
