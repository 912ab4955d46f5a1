"""FANUC TP program as an ASCII ``.ls`` file (R-30iB / R-30iB Plus, "Operator's manual (basic
operation)": program structure, motion instructions J/L with speed and termination type
FINE/CNT, position data; the ``.ls`` layout the controller's ASCII upload option reads and
writes: ``/PROG``, ``/ATTR``, ``/MN``, ``/POS``, ``/END``).

* frames: /MN starts with ``UFRAME_NUM=<n> ;`` and ``UTOOL_NUM=<m> ;`` (``Frames.frame_number``
  and ``tool_number``, default 1), and every position in /POS says ``UF : <n>, UT : <m>``. When
  the program has its frames (every plan does), remark lines after the two selections state
  their values: ``!UTOOL[<m>]: TCP in flange`` and ``!UFRAME[<n>]: work in robot base``, each
  followed by six lines ``!X = <v> mm`` ... ``!R = <v> deg`` (X, Y, Z mm; W, P, R deg as for
  the positions). Number 0 is a fixed frame (user frame 0 is World; tool 0 is taken as the
  bare faceplate): a plan may use it only with the identity (a refusal, never a wrong frame).
* joint move: ``   i:J P[k] <fj>% CNT<pl> ;`` (``FINE`` for pl 0) with P[k] in joint
  representation, ``J1= .. deg`` ... ``J6= .. deg``. The TP joint speed is an integer percent
  1..100: a joint feed that is not an integer in 1..100 (35.5 %, or the Syntec program's FJ200
  return home) is a :class:`PostError` naming the move, not a rounded speed.
* linear move: ``   i:L P[k] <fl>mm/sec CNT<pl> ;`` with P[k] Cartesian: ``X, Y, Z`` mm and
  ``W, P, R`` deg, Fanuc's fixed-axis angles about X, Y, Z, i.e. roll, pitch, yaw of the plan
  (R = Rz(R) Ry(P) Rx(W), :func:`kinematics.transforms.rpy_to_matrix`). The TP mm/sec speed is
  an integer: a non-integer fl is a PostError. Every Cartesian position carries the
  configuration of the planned joints, ``CONFIG : '<F|N> <U|D> <T|B>, t1, t4, t6'``
  (:meth:`Fanuc.configuration`, section Configuration below), and /MN says so in the remark
  :data:`CONFIG_REMARK`. A program without a plan (no ``Program.robot``) cannot know it: its
  Cartesian positions carry the placeholder ``'N U T, 0, 0, 0'``, the remark is absent and the
  reader returns ``config=None`` (nothing for :func:`~planner.post.emit_checked` to check).
* blending: pl 0 is ``FINE``, pl 1..100 is ``CNT<pl>`` (the CNT value is 0..100).
* timed moves (``--timing plan``, :attr:`Fanuc.states_durations`): a move whose ``duration_s``
  is set states it with the ``sec`` speed unit instead of its feed, ``   i:J P[k] 2.5sec CNT50    ;``
  and ``   i:L P[k] 1.2sec FINE    ;``, right after the remark ``!planned feed <fj>%`` or
  ``!planned feed <fl>mm/sec`` (section Timed moves below). A move without ``duration_s`` is
  written as before: a program of ``--timing feeds`` is byte-identical to one without this option.
* comments are ``!`` remark lines of at most 32 characters (long ones are wrapped).

What an LS file can and cannot hold for frames
----------------------------------------------
It can *select* a tool and a user frame by number (``UFRAME_NUM=0 ;`` ``UTOOL_NUM=2 ;`` as the
first /MN lines of a controller's own backup, JuniorNatalin/VASC
``KJLTVX/Backups/15.07.2024/LTVL/kjltvl411550r01/english/up222.ls``; ``UTOOL_NUM=0 ;``
``UFRAME_NUM=0 ;`` in GilbertPan97/SnapMaster ``datas/LeiChi-12.22/cam0/calib_0.ls``), record
with every position the numbers it was taught in (``UF : n, UT : m``), and carry free remarks.
It cannot hold frame *values* as data: the tool and user frames live in the controller's frame
setup, and position registers ``PR[i]`` are controller-wide data, not part of any program's
/POS ("global position register, readable/writable from any program":
xpert-robotics.com/en/blog/fanuc-position-registers; the DATA > Position Reg screen:
mh142.com/wiki/Data). A program can only overwrite them when it runs: ``PR[j,k]=<value> ;``
then ``UFRAME[i]=PR[j] ;`` / ``UTOOL[i]=PR[j] ;`` (ros-industrial-attic/robodk_postprocessors
``scripts/postprocessors/Fanuc_R30iA.py``, ``setFrame``/``setTool``: PR[9] and frame 9 when the
frame has no number), or ``PR[j]=P[k] ;`` from a position of the program's own /POS (the
xpert-robotics page: ``PR[10]=P[3:PICK_BASE]``).

Chosen: the selection by number plus the values in the remark lines, not the run-time
assignment, because (1) UFRAME[n], UTOOL[m] and the scratch PR[j] are shared by every program
of the cell: a motion program that rewrites them silently moves the frames other programs run
in, and the job names no register it may use; (2) that is what RoboDK writes for a frame that
has a number (``Fanuc_R30iA.py`` ``setFrame``/``setTool``, else branch: ``UFRAME_NUM=<id>`` and a
remark with the values), and visose/Robots ``src/Robots/PostProcessors/FanucPostProcessor.cs``
(``ToolCode``: ``UTOOL_NUM=1 ;`` and remark lines with X, Y, Z, W, P, R); (3) ``PR[j,k]=``
writes element k of whatever representation PR[j] holds (a PR copied from a UFRAME holds the
matrix form, where element 2 is not Y: industrialmonitordirect.com/blogs/knowledgebase/
fanuc-user-frame-pr992-resets-to-zero-when-modifying-y-value, ``$PR_CARTREP``), which a
generated program cannot vouch for. A companion setup program (a second .ls that sets the
frames once, run by the operator) would fit the language but needs the plan to write two
files; the interface writes one.

What the cell must still match: UTOOL[m] and UFRAME[n] in the frame setup (direct entry of X,
Y, Z, W, P, R) must be the remark's values. The J moves do not depend on them (joint
positions); every L target does. The remark's user frame is the pose of the work frame in the
*planner's* robot base; the controller's UFRAME is relative to its World frame, so the two are
the same only where the robot file's base is FANUC's World. For fanuc_r2000ib they are not:
robots/data/fanuc_r2000ib.toml ([base] source) puts World 670 mm above the base, at the J2
height, so its UFRAME Z must be entered 670 mm lower than the remark says (this module has no
World frame to apply: the robot file states it in prose only).

Timed moves (the ``sec`` speed unit)
------------------------------------
What the language holds (R-30iB / R-30iB Plus TP help, section 5.7 Speed, and 5.2 Motion Type,
transcribed in machinepilot/FANUC_dev ``TeachPendant/fanuc_dataset/normalized/reference/
FANUC_REF_MOTION_INSTRUCTIONS.md``): a joint motion's speed "is specified as a percentage of the
total default speed, or in seconds", a linear one's "in millimeters per second, centimeters per
second, inches per minute, degrees per second, or seconds"; "Seconds (sec), the length of time
the motion lasts. Seconds can have a value of .1 to 3200. This is used for motion that requires
an exact time span", with the example ``J P[1] 2 sec FINE`` / ``L P[2] 2 sec FINE`` (Figure 13);
a paused and resumed sec move is held until the executed part of the time elapses again, then
runs the rest in the remaining time. The resolution: Table 6 (register speeds) gives ``sec 0.1
to 3200.0 Float type``, "*1 : Valid one decimal point", and the editor's own text writes one
decimal (``1: L P[1] 20.0sec FINE``, same section, the Motion modify screen). Controller files
write it without a space: ``L P[25] 4.0sec CNT R[12:CNTSPD] Offset,PR[1:Trolley Offset]`` in
a controller backup (program TTN4_OUT_S; the search index did not name its repository), and a
syntax highlighter's TP sample program (one sample per language, repository not named either)
has ``J P[1] 100.0sec CNT100`` next to ``J P[1] 100msec CNT R[1]``. The Chinese operator's manual (transcribed at
blog.csdn.net/weixin_39625864/article/details/110156874) gives the same ranges for J and L
(sec 0.1..3200, and ``msec`` 1..32000), and warns that in some cases the robot does not move
in the stated time (it does not say how; the plan's times keep the arm's limits).

Chosen: ``sec`` with one decimal, for J and L alike. ``msec`` would state the plan's 4 ms
multiples exactly, but the R-30iB English help lists no msec unit (its speed-unit menu is %,
mm/sec, cm/min, inch/min, deg/sec, sec) and caps it at 32 s; sec is in every source. The
writer **rounds every duration up** to the next 0.1 s (:func:`sec_text`, a move shorter than
0.1 s becomes 0.1 s): a slower move never breaks a joint, speed or acceleration limit the plan
kept. So :attr:`Fanuc.DURATION_TOL_S` is 0.1 s: a stated time reads back 0..0.1 s above the
plan's, and the controller's cycle is at most 0.1 s per timed move longer than the trajectory's
(never shorter). A duration above 3200 s, negative or not finite is a PostError naming the move.

The TP line has one speed: written in sec it has no feed. The plan's feed (which
:func:`~planner.post.emit_checked` compares with ``fj`` / ``fl_mm_s`` as for every move) is kept
in a remark line right before the motion, in the motion's own unit: ``!planned feed 40%`` before
a J, ``!planned feed 250mm/sec`` before an L (integers, as the feeds of an untimed program).
The reader returns it as the move's ``fj`` / ``fl_mm_s`` and the sec value as ``duration_s``;
a sec motion without that remark (a hand-written program) reads back with feed 0 (stated by
none; a planned move always has a feed >= 1, so a removed remark fails the check), and a feed
remark not directly followed by a sec motion of its kind is a PostError. A comment that would
read as a feed remark is written with a space after the ``!``, as for the frame remarks.
How the controller shares a CNT blend's time between the two moves, these sources do not say.

Named positions (:attr:`Fanuc.name_positions`, on by default)
----------------------------------------------------------------
What the language holds: "Positions can also have comments of one to 16 characters. You
specify these when you add or modify positional information" (R-30iB / R-30iB Plus TP help,
section 5.3 Positional Information, transcribed in machinepilot/FANUC_dev
``TeachPendant/fanuc_dataset/normalized/reference/FANUC_REF_MOTION_INSTRUCTIONS.md``). The
controller's own files write the comment **unquoted** in the motion line and **quoted** in /POS:
``198:J P[1:HOME POS.] 50% FINE    ;`` with ``P[1:"HOME POS."]{`` and ``P[19:"PICK UP
POSITION"]{`` (16 characters) in one backup; ``J P[1:Transition to Rack] 50% CNT50    ;`` with
``P[1:"Transition to Rack"]{`` in machinepilot/FANUC_dev ``TeachPendant/customer_programs/
ldj_blm/backups/041626/CHANGE_TOOLS.LS`` (18 characters there, and ``P[6:Tool 2 Transition to
Rack]``: that controller's software takes more than the manual's 16); unnamed and named
positions mix in one program (``P[2]{`` after ``P[1:"HOME POS."]{``). A TP-language editor
extension (the search index did not name its repository) calls ``P[1:"Home"]`` and
``P[1:Home]`` the same position name, and its tests read ``P[1:"a]b"]{`` (a ``]`` inside quotes).

Chosen: with :attr:`Fanuc.name_positions` every P[k] is named, ``J P[3:WP3] 50% FINE    ;``
and ``P[3:"WP3"]{``, as the controller writes it. The name is the move's own ``name`` when it
has one (:func:`position_name`: letters, digits and ``_``, anything else ``_``, at most
:data:`POSITION_COMMENT_CHARS` = 16, the manual's limit, not the longer one some controllers
take), else ``WP<k>``; names are made unique with a ``_<n>`` suffix inside the 16. The planner's
moves carry their waypoint's name (``program_from_selection``); a move without one, and the
return home, is ``WP<k>``. With ``Fanuc(name_positions=False)`` the program is written unnamed.
The reader takes a name in the motion line quoted or not, at most 16 characters without ``"``
or ``]``, and requires the same name in /MN and /POS for each P[k] (or none in both); the moves
it returns are the same either way (a name is a comment, not data).

Header (/ATTR), in the order and form of the controller's own files (ros-industrial/fanuc
``fanuc_common/TPE/movl_to_pr.ls``): OWNER, COMMENT, PROG_SIZE, CREATE, MODIFIED, FILE_NAME,
VERSION, LINE_COUNT, MEMORY_SIZE, PROTECT, TCD (STACK_SIZE, TASK_PRIORITY, TIME_SLICE,
BUSY_LAMP_OFF, ABORT_REQUEST, PAUSE_REQUEST), DEFAULT_GROUP, CONTROL_CODE. PROG_SIZE and
MEMORY_SIZE are the sizes of the binary program the controller builds (150 and 518 bytes for
the one-line movl_to_pr.ls), which a text writer cannot know: 0, as ``Fanuc_R30iA.py``
(``ProgFinish``) writes; visose/Robots writes no size at all. No FANUC document I found says
that the loader recomputes them: the evidence is that these writers' files load. CREATE and
MODIFIED are the fixed :data:`LS_DATE` (the controller's ``DATE yy-mm-dd  TIME hh:mm:ss``), never
the wall clock: the same job gives a byte-identical program (RoboDK also writes a fixed date).
FILE_NAME empty, VERSION 0, PROTECT READ_WRITE, the TCD defaults and CONTROL_CODE as in the
controller's files; DEFAULT_GROUP ``1,*,*,*,*`` (motion group 1; the five-group form of the
backups above; RoboDK notes seven fields for newer controllers). Not written: the optional
``LOCAL_REGISTERS`` (newer software, SnapMaster's calib_0.ls) and ``/APPL``.

Numbers: 6 decimals in /POS (the controller stores a 32-bit REAL, ~7 significant digits:
~3e-5 deg at 360 deg, inside the 1e-4 deg parse-back tolerance). The frame remarks have
:data:`FRAME_DECIMALS` = 9 decimals, mm and deg: rounding moves a frame by at most
sqrt(3) x 5e-10 mm and 3 x 5e-10 deg (2.6e-11 rad), inside the 1e-6 mm / 1e-9 rad frame
tolerance, so the remark states the plan's frames exactly. The controller keeps less of what is
entered: a 32-bit REAL frame holds ~1e-4 mm at 1000 mm and ~1e-5 deg at 180 deg. One band does
not read back: a frame whose P is within ~5e-8..3e-6 deg of +-90 (not at it) comes back up to
2.5e-9 rad off, because :func:`kinematics.transforms.matrix_to_rpy` takes the pitch from an
arcsin (sqrt(eps) there); :func:`~planner.post.emit_checked` then refuses the program.

Configuration (CONFIG)
----------------------
What it is: the position's "configuration component describes the condition of the axes when
the robot arrives at the destination position" (R-30iB / R-30iB Plus TP help, section 5.3
Positional Information, transcribed in machinepilot/FANUC_dev
``TeachPendant/fanuc_dataset/normalized/reference/FANUC_REF_MOTION_INSTRUCTIONS.md``); KAREL
holds it as ``CONFIG`` with the fields CFG_TURN_NO1..3, CFG_FLIP, CFG_LEFT, CFG_UP, CFG_FRONT
(KAREL reference, data types, same repository ``FANUC_REF_FANUC_KAREL_REFERENCE.md``). The
LS text is ``'<flip> <up> <front>, <turn J1>, <turn J4>, <turn J6>'``: ``F``/``N`` flip or
no-flip of the wrist, ``U``/``D`` elbow up or down, ``T``/``B`` top (front) or bottom (back)
of the arm relative to J1 (the letters and their order: RoboDK's Fanuc post,
ros-industrial-attic/robodk_postprocessors ``scripts/postprocessors/Fanuc_R30iA.py``,
``add_target_cartesian``; visose/Robots ``src/Robots/PostProcessors/FanucPostProcessor.cs``,
which writes ``'{F|N} {D|U} {B|T}, 0, 0, 0'``). I could not read FANUC's own operator's manual
section on configuration; the definitions below rest on these sources and on one controller
example of this very arm, checked against its kinematics (tests).
The flip and the letters rest on the wrist centre and a J5 axis across the arm plane (below),
the spherical wrist's geometry; on a UR-like arm (solver class ``parallel3``) J5 lies in the arm
plane at J4 = 0 and the flip is undefined. So the dialect programs the spherical solver class
only (``Fanuc.supported_classes``) and refuses another before any work, naming the dialects that
can program it (:meth:`planner.post.Dialect.refusal`).

The geometry, from the robot's kinematics (:func:`kinematics.fk_frames`), never from raw joint
values: fanuc_r2000ib's J3 is the forearm angle from the horizontal (theta3 = -J3 - J2 in its
robot file), so no sign of J3 alone says where the elbow is. With ``p0`` a point of the J1 axis
(D-H frame 0), ``z0`` the J1 axis (up), ``x1`` the arm's front (D-H frame 1's x: from the J1
axis towards the J2 axis; where the shoulder offset a1 is 0, the side the arm faces at theta1),
``n = x1 x z0`` (normal of the arm plane), ``S``, ``E`` points of the J2 and J3 axes (frames 1,
2), ``W`` the wrist centre (frame 4), ``d`` the J4 axis towards the wrist and ``z6`` the J6 axis:

* ``T`` when ``(W - p0) . x1 >= 0`` (the wrist centre on the front side of J1), else ``B``;
* ``U`` when ``((W - S) x (E - S)) . n > 0``: the elbow lies above the line from the shoulder
  to the wrist centre as seen in the arm's own plane (front to the right, up), which for a
  front posture is "elbow above the line"; the letter stays with the elbow branch when the arm
  reaches back over J1 (the arm plane turns with J1). visose/Robots derives Fanuc's U/D so:
  its elbow flag (opw_kinematics', mirrored for the back solutions) inverted for the back
  solutions (``if (shoulder) elbow = !elbow``), i.e. U/D follows the sign of the relative
  elbow angle, not up/down in the world;
* ``F`` when ``(d x z6) . a5 > 0``: the wrist bends by a positive angle about the J5 axis ``a5``
  oriented as FANUC's J5, i.e. ``a5 = +n`` with J4 at its zero (J5 > 0 tilts the flange up from
  the zero pose), else ``N``. On a FANUC arm this is "F when J5 > 0": onerobotics.com, "The
  Perils of Six-Axis Robots" (2013, Configuration Strings, Flip vs. No-Flip): an R-2000iB/165F
  at X 1500, Y 0, Z 360, W 135, P -45, R 0 has J5 = -51.975 deg in ``NUT 000`` and
  J5 = +51.975 deg in ``FUT 000`` (J4, J6 180 deg apart); this module's robot file reproduces
  that pose to 0.02 mm / 1e-3 deg (the example has 3 decimals) with a 55 mm tool and World
  670 mm above its base (a test). Another robot's own J5 sign need not be FANUC's, which is
  why the letter is defined by the bend direction and not by the robot file's J5 sign.

Turn numbers: t = 0 for a joint value in (-180, 180) deg, +1 in [180, 540), -1 in (-540, -180]
(and so on), the RoboDK post's ``angle_2_turn`` (``floor((a + 180) / 360)`` for a >= 0,
``-floor((-a + 180) / 360)`` below), of the controller's J1, J4 and J6. The boundaries at
exactly +-180 deg are RoboDK's; FANUC's own table of them I could not read. They select the
2*pi variant of J1, J4, J6 (a joint x and x +- 360 differ by one turn); the letters select the
IK branch.

Planner labels (:mod:`kinematics.labels`) -> CONFIG, tested on every library robot against
the geometry above (``tests/post/test_post_fanuc_config.py``):

=================  ========================  ==========================================
planner label      CONFIG                    condition
=================  ========================  ==========================================
shoulder left      T                         all robots
shoulder right     B                         all robots
elbow up           U with left, D with right  all robots
elbow down         D with left, U with right  all robots
wrist noflip       N (F where kappa = +1)     kappa = -sgn(b4) sgn(sin a1) sgn(sin a4)
                                             sgn(sin a5) of the D-H rows: -1 for every
                                             library robot but puma560 (alpha1 = +90 deg)
wrist flip         F (N where kappa = +1)     the same kappa
J1, J4, J6 value   t1, t4, t6                turn numbers above, of the controller joints
=================  ========================  ==========================================

The planner's elbow label is up/down of the elbow as seen from the front of the J1 axis for
both shoulders (:mod:`kinematics.labels`), so reaching back over J1 turns it into the other
relative elbow angle; FANUC's U/D keeps the relative elbow angle (as visose/Robots' inversion
for back solutions does). The planner's wrist label is the sign of the D-H theta5, whose
direction is the D-H z4 of the robot file; FANUC's flip is a bend direction. The two agree when
kappa = -1 and are opposite when kappa = +1 (puma560's D-H z1 and z4 point the other way).

What the controller does with it: an L move runs the TCP on a straight line from where the
arm is, in the configuration it is in; the destination's CONFIG does not choose a branch for
it (only Wjnt changes how the wrist is interpolated: same TP help, section 6.20 Wrist Joint,
``FANUC_REF_MOTION_OPTIONS.md``). CONFIG is what a joint move to that Cartesian position uses
(J P[k] re-solves it in the written configuration and turns), what a restart or a step onto
that line from the teach pendant uses, and what the position claims the arm has there. The
controller model in :func:`~planner.post.emit_checked` therefore checks the claim: from the
text alone it re-solves the target with every IK branch and 2*pi variant inside the limits
and requires exactly one whose CONFIG is the written one, the planned joints. That also
refuses arms CONFIG cannot describe: CONFIG has no turn number for J2, J3, J5, so a target
where one of them has two in-limit values 360 deg apart (lai6r's J5 spans +-200 deg: |J5| >
160 deg) reads as two solutions and is a PostError naming the move.

:meth:`Fanuc.parse` reads exactly what :meth:`Fanuc.emit` writes (line numbers, LINE_COUNT,
a ``sec`` speed (``2.5sec``, ``20.0sec``, ``2sec``, ``.5sec``: at most one decimal, 0.1..3200)
with or without its feed remark, a position name the same in /MN and /POS,
both frame selections once before the first motion, every P[k] used once, defined and in the
selected UF/UT, a frame remark complete and with the selected numbers, a CONFIG of the form
above) and raises :class:`PostError` with the line number on anything else; every linear move
comes back with ``config`` the written CONFIG (None for the placeholder of a program without
:data:`CONFIG_REMARK`), which :func:`~planner.post.emit_checked` then checks;
:meth:`Fanuc.parse_frames` returns the stated :class:`Frames`.
"""

from __future__ import annotations

from .. import Dialect, Frames, Program
from . import config, reader, writer
from .config import turn_number
from .syntax import (CONFIG_REMARK, FEED_REMARK, PLACEHOLDER_CONFIG, POSITION_COMMENT_CHARS, SEC_MAX_S, SEC_MIN_S,
                     SEC_STEP_S)
from .writer import FRAME_DECIMALS, LS_DATE, REMARK_CHARS, config_text, position_name, position_names, sec_text, tp_name

__all__ = ["CONFIG_REMARK", "DIALECT", "FEED_REMARK", "FRAME_DECIMALS", "LS_DATE", "PLACEHOLDER_CONFIG",
           "POSITION_COMMENT_CHARS", "REMARK_CHARS", "SEC_MAX_S", "SEC_MIN_S", "SEC_STEP_S", "Fanuc", "config_text",
           "position_name", "position_names", "sec_text", "tp_name", "turn_number"]


class Fanuc(Dialect):
    """The TP ``.ls`` program (module docstring): :mod:`.writer` writes it, :mod:`.reader` reads it
    back, :mod:`.config` gives the CONFIG, :mod:`.syntax` holds the remarks and limits both use."""

    name = "fanuc"
    #: the vendor defines this configuration data on its own arms' geometry, the spherical
    #: wrist (module docstring, "Configuration (CONFIG)"): no definition for another class (UR-like arms, offset
    #: wrists) is known, so those are refused before any work (:meth:`Dialect.refusal`)
    supported_classes = frozenset({"spherical"})
    configuration_data = "CONFIG (flip, up, front, turns of J1, J4, J6)"
    extension = "ls"
    max_fj_percent = 100.0     # the J move's speed is a percent 1..100
    #: the tool and user frame: selected by number, their values in remark lines (module docstring)
    states_frames = True
    #: a move's planned duration as ``<t>sec`` (module docstring, Timed moves)
    states_durations = True
    #: the sec step: every stated time is the plan's rounded up to 0.1 s
    DURATION_TOL_S = SEC_STEP_S
    DURATION_ROUNDS_UP = True     # never shorter than the plan: a hand edit one step down is refused
    #: every position named, ``P[k:WPk]`` in /MN and ``P[k:"WPk"]{`` in /POS (module docstring,
    #: Named positions); False: unnamed, as before
    name_positions = True

    def __init__(self, name_positions: bool = True):
        self.name_positions = bool(name_positions)

    def configuration(self, robot, q) -> tuple:
        """FANUC CONFIG of controller joints ``q`` (rad, (6,)) of ``robot``,
        ``(flip, up, front, t1, t4, t6)``: :func:`.config.configuration`."""
        return config.configuration(robot, q)

    def configurations(self, robot, Q) -> list:
        """The CONFIG of every row of ``Q``: :func:`.config.configurations`."""
        return config.configurations(robot, Q)

    def file_stem(self, program_name: str) -> str:
        """LS: the file is named as its /PROG (the controller names the loaded program after the file)."""
        return tp_name(program_name)

    def emit(self, program: Program) -> str:
        """The ``.ls`` text: :func:`.writer.emit`, positions named as :attr:`name_positions` says."""
        return writer.emit(program, name_positions=self.name_positions)

    def parse(self, text: str, data: str | None = None) -> list:
        """The program's moves: :func:`.reader.parse`."""
        self.refuse_data(data)
        return reader.parse(text)

    def parse_frames(self, text: str) -> Frames | None:
        """The tool and user frame the remark lines state: :func:`.reader.parse_frames`."""
        return reader.parse_frames(text)


DIALECT = Fanuc()
