"""KUKA KRL (KR C4, KUKA System Software 8.x, "Programming manual for system integrators":
chapter "Programming of motions" (PTP, LIN, approximate positioning) and the system variables
reference for ``$VEL_AXIS``, ``$VEL.CP``, ``$APO``, ``$ORI_TYPE``, ``$VEL.ORI1/2``, ``$ACC``,
``$ACC_AXIS``: "Motion parameters" below for what we could read of them).

Files. A program is two files with one stem, as the controller's editor
and WorkVisual keep a module: ``NAME.src`` (``DEF NAME()`` ... ``END``: the init and the
motions) and ``NAME.dat`` (``DEFDAT NAME`` ... ``ENDDAT``: the data list of the targets); the
stem, the DEF name and the DEFDAT name are one KRL identifier (:func:`krl_name`: letters, digits,
``_``, not a digit first, at most 24 characters; the controller refuses a module whose names
differ). Comments are ``; ...`` lines in both. Every motion names its target::

      PTP XP1_START C_PTP                    ; .src
      LIN XP2_CORNER C_DIS
      DECL E6AXIS XP1_START={A1 .., A2 .., A3 .., A4 .., A5 .., A6 ..}              ; .dat
      DECL E6POS XP2_CORNER={X .., Y .., Z .., A .., B .., C .., S 2, T 35}

one declaration per move (:func:`target_names`: ``XP<k>``, k the move's place from 1, as the
inline forms name points, then ``_`` and the waypoint's name when it has one; unique, KRL names
being case-insensitive, because the ``XP<k>`` prefix is). The declarations carry no
``GLOBAL``/``PUBLIC``: data in a module's ``.dat`` is visible to its ``.src`` and to nothing else,
so no other program's point of the same name can take its place (KRL's scope rules: data of a
``.dat`` without ``PUBLIC`` and ``GLOBAL`` is module data; industrialmonitordirect.com,
"KUKA KRL variable scope", and the ``DEFDAT .. PUBLIC`` / ``GLOBAL DECL E6POS xp1 = {..}`` example
of "KUKA ArcTech ILF parameters read-only fix"). The aggregates leave E1..E6 out (below), as
those examples' ``DECL E6POS xp2 = {X .., S 6, T 27}`` do. No ``&ACCESS``/``&REL`` editor
attributes are written: they are the smartPAD editor's metadata, not KRL, and the files load
without them (the controller adds them when it saves). :meth:`Kuka.parse` reads the ``.src``
with its ``.dat`` (:meth:`Kuka.parse_data`) and resolves every name; it also takes inline
targets (``PTP {E6AXIS: ..}``, ``LIN {E6POS: ..}``), which need no ``.dat``, so a hand-written
module reads too.

* frames, in the program's init (after ``DEF`` and the comments, before the first motion)::

      ; job tool_number 1, frame_number 1: $TOOL/$BASE are assigned below, TOOL_DATA/BASE_DATA are not used
      $TOOL = {X .., Y .., Z .., A .., B .., C ..}
      $BASE = {X .., Y .., Z .., A .., B .., C ..}

  ``$TOOL`` is the job's tool ``T_flange_tcp`` (flange -> TCP) and ``$BASE`` its work frame
  ``T_base_work``, in mm and degrees. A, B, C are KUKA's Z-Y'-X'' angles, ``R = Rz(A) Ry(B)
  Rx(C)`` (A about Z, then B about the new Y, then C about the new X: the yaw, pitch, roll of the
  planner's Z-Y-X angles), the matrix RoboDK's ``KUKA_2_Pose`` builds for KUKA KRC controllers
  (RoboDK/RoboDK-API, ``Python/robodk/robomath.py``). Matrix -> A, B, C is
  :func:`matrix_to_kuka_abc` (kinematics' ``matrix_to_rpy``, exact next to B = +-90 deg);
  A, B, C -> matrix is kinematics' ``rpy_to_matrix``.
  A ``Program`` without frames (a hand-made one) gets none; every planned program has them.
* what the frames are relative to. ``$TOOL`` is the TCP in KUKA's FLANGE coordinate system. The
  planner's flange (D-H frame 6) of ``kuka_kr6_r700_sixx`` is the ROS-Industrial URDF's ``tool0``,
  which that URDF says "corresponds to the $TOOL coordinate system in KUKA KRC controllers" with
  a null tool, i.e. FLANGE (ros-industrial/kuka_experimental,
  ``kuka_kr6_support/urdf/kr6r700sixx_macro.xacro``); another robot file used with this dialect
  must put its frame 6 on the controller's FLANGE frame the same way. ``$BASE`` is relative to
  ``$WORLD``: KUKA's machine data documentation ("Maschinendaten", KR C2, 12.04.00 en, section
  2.1.8 ``$ROBROOT`` and its Fig. 2, the frame chain; manualshive.com/ru/manual/kuka/kr-c2/2009633,
  page 13) says the BASE coordinate system "has the WORLD coordinate system as its reference"
  and ``$ROBROOT`` is the "offset and orientation of the robot relative to the world coordinate
  system"; the BAS package's ``BASE(0)`` writes
  ``$BASE=$WORLD`` (below). The planner's base frame is ``$ROBROOT`` (the same URDF: ``base_link``
  -> ``base``, "ROS base_link to KUKA $ROBROOT", is the identity), so the controller's base is
  ``T_world_robroot @ T_base_work``: the planner assumes ``$ROBROOT = $NULLFRAME`` (WORLD at the
  robot root, the floor-mounted default) and writes ``T_base_work`` as it is.
* why ``$TOOL``/``$BASE`` and not ``TOOL_DATA[n]``/``BASE_DATA[n]``: a program that assigns the
  frames directly carries its numbers, so the reader checks them against the plan, and it neither
  depends on nor changes the cell's tool and base tables (``TOOL_DATA``/``BASE_DATA`` in
  ``$config.dat``: ``$TOOL = TOOL_DATA[n]`` runs with whatever tool n holds, which no reader of
  this text can know; writing ``TOOL_DATA[n] = ..`` would overwrite a calibrated tool of the
  cell for every other program). The tables come in only through the BAS package: in the
  ``BAS.SRC`` we read (itk-thrivaldi/krl, ``floor/R1/System/bas.src``, a KR C2 copy; KSS 8's own
  was not available), ``BAS(#INITMOV,0)``, the INI fold's call, sets ``$TOOL=TOOL_DATA[1]``,
  ``$ACT_TOOL=1`` and ``BASE(0)``, i.e. ``$BASE=$WORLD``; ``BAS(#TOOL,n)`` and ``BAS(#BASE,n)`` set
  ``$TOOL=TOOL_DATA[n]`` (with ``$LOAD`` from ``LOAD_DATA[n]``) and ``$BASE=BASE_DATA[n]``; the
  inline forms' ``BAS(#FRAMES)``, ``#PTP_PARAMS``, ``#CP_PARAMS`` do the same from ``FDAT_ACT``. This
  program has no INI fold and calls no BAS, so nothing in it replaces the frames it states.
  ``tool_number``/``frame_number`` are not used by the controller; the comment line names them
  (a person can compare the job's tool with ``TOOL_DATA[n]``) and :meth:`Kuka.parse_frames` reads
  them back from it (1 and 1 when the line is missing).
* load: ``$LOAD.M = <kg>`` and ``$LOAD.CM = {X .., Y .., Z .., A 0.0, B 0.0, C 0.0}`` (the centre of
  mass in the flange frame, mm; the ``LOAD`` structure's ``M``, ``CM``, ``J`` as ``BAS.SRC``
  assigns them) only when ``Frames.tool_mass_kg`` is given, which needs ``tool_cog_mm``. The job
  gives no inertia, so ``$LOAD.J`` keeps the controller's value. Without a mass (today's jobs)
  no ``$LOAD`` is written and the controller's active load data applies.
* joint move: ``$VEL_AXIS[1..6] = <fj>`` (written when fj changes), then
  ``PTP <name>`` of its ``E6AXIS`` (all six axes), with ``C_PTP`` when pl > 0 after
  ``$APO.CPTP = <pl>`` (written when it changes). ``$VEL_AXIS`` is an INT percent (1..100) of
  the axis maximum and ``$APO.CPTP`` an INT percent (1..100) of the largest approximation
  distance: a joint feed that is not an integer in 1..100 (the Syntec program's FJ200 return
  home) is a :class:`PostError` naming the move, never a silent change.
* linear move: ``$VEL.CP = <fl/1000>`` (m/s, written when it changes), then
  ``LIN <name>`` of its ``E6POS`` ``{X .., Y .., Z .., A .., B .., C .., S <s>, T <t>}``, with ``C_DIS`` when pl > 0 after
  ``$APO.CDIS = <pl>`` (mm: pl is read as the approximation distance in mm, the same mapping
  as the ABB zone radius and the UR blend radius). KUKA's A, B, C rotate about Z, Y, X:
  A = yaw, B = pitch, C = roll of the plan's Z-Y-X angles; the target is the TCP (``$TOOL``) in
  ``$BASE``, so the controller's flange goes to ``$BASE @ target @ inverse($TOOL)``.
* E1..E6 are left out of the aggregates: the planner plans no external axes, and a missing
  aggregate component keeps its value (writing ``E1 0`` would move a configured external axis).
  A joint move with ``only_axes`` is written with all six axes (the plan holds all six).
* what the cell must still match: ``$ROBROOT`` = ``$NULLFRAME`` in the machine data (a ceiling,
  wall or track mount moves ``$BASE`` by ``T_world_robroot``); ``$IPO_MODE = #BASE`` (the machine data's
  "normal circumstances": tool on the flange, stationary workpiece; with ``#TCP``, a stationary
  tool, the two frames swap roles); the load
  data of the mounted tool when the job gives no mass; the program started from its first line
  (a block selection past the init runs with the controller's current ``$TOOL``/``$BASE``). The
  frames stay active after ``END``; ``$ACT_TOOL``/``$ACT_BASE``, the numbers the smartPAD shows,
  are not changed.

Motion parameters ("an INI-style header with BAS-free explicit speeds"). The
program calls no ``BAS(#INITMOV)``, so every motion variable it does not assign keeps what the
previous program left: a LIN after a program that set ``$ORI_TYPE = #JOINT`` would turn the tool
another way than planned, one after a low ``$VEL.ORI1`` or ``$ACC.CP`` would run slower. The
init therefore assigns, after ``$TOOL``/``$BASE`` (and ``$LOAD``) and before the first motion::

      ; motion parameters of the plan (robot file [cartesian]); BAS(#INITMOV) is not called
      $ORI_TYPE = #VAR
      $VEL.ORI1 = 200.0
      $VEL.ORI2 = 200.0
      $ACC.CP = 2.3
      $ACC.ORI1 = 153.333333333
      $ACC.ORI2 = 153.333333333
      $ACC_AXIS[1] = 100
      ...
      $ACC_AXIS[6] = 100

(the ``kuka_kr6_r700_sixx`` numbers), from ``Program.robot.cartesian`` by :func:`motion_params`:

* ``$ORI_TYPE = #VAR``, the orientation control of the plan. ``#CONSTANT`` keeps the start's
  orientation for the whole move (the end's programmed orientation is not reached), ``#JOINT``
  (the inline forms' "wrist PTP") interpolates the wrist axis angles, so the TCP's orientation
  between the ends is whatever the axes give; ``#VAR`` ("variable orientation", ``INITMOV``'s
  and ``LDEFAULT``'s value) changes the orientation continuously from the start's to the end's
  in Cartesian space, the only one of the three that interpolates start -> end like the plan's
  slerp. It is not documented as a slerp: for a conventional LIN the controller splits the
  change into a swivel of the tool's working direction and a rotation about it (``ORI1``
  "swivel", ``ORI2`` "rotation" in ``$config.dat``'s comments), each at its own rate. That is
  the plan's single-axis slerp when the change is a pure swivel or a pure rotation; otherwise
  the ends agree and the orientations between them can differ, and the speeds too: our own
  bound, not KUKA's text, if the split is as described (swivel angle ``phi``, rotation ``psi``,
  the plan's angle ``theta``): ``phi <= theta``, so ``$VEL.ORI1`` never binds before the plan's
  cap, but ``psi <= phi + theta <= 2 theta``, so ``$VEL.ORI2`` may bind below the plan's speed
  on a move that both swivels and rotates. The controller-model check compares targets, not
  the path between them.
* ``$VEL.ORI1 = $VEL.ORI2 = cartesian.max_rot_speed`` in deg/s (KSS unit, ``[GRAD/Sec]``): the
  plan caps the orientation speed ``theta u'`` at that value (:func:`planner.timing.linear.cartesian_limits_u`).
* ``$ACC.CP = cartesian.max_acc`` in m/s^2 (KSS unit, ``[m/Sec2]``, as ``$VEL.CP`` is m/s): the
  plan's TCP acceleration cap.
* ``$ACC.ORI1 = $ACC.ORI2 = max_rot_speed * max_acc / max_speed`` in deg/s^2 (``[GRAD/Sec2]``):
  the orientation acceleration the plan uses for a reorientation (``rot_acc`` in
  ``cartesian_limits_u``); ``INITMOV`` would write ``DEF_ACC_ORI1/2`` (100 deg/s^2 in the file
  below), below the plan's 153.3 on the KR 6, so a reorientation-bound LIN would run slower than planned.
* ``$ACC_AXIS[1..6] = 100`` (INT percent of the machine data's axis acceleration): the plan's
  joint limits are the robot file's, whose accelerations are estimates (the file says so);
  ``INITMOV`` writes ``DEF_ACC_PTP`` (50 %) without acceleration adaptation.
* ``$APO``: the program uses only ``C_PTP`` and ``C_DIS`` and writes ``$APO.CPTP`` /
  ``$APO.CDIS`` before their first use (the reader refuses a ``C_PTP``/``C_DIS`` before it), so
  no left-over ``$APO`` value applies; ``$APO.CVEL``/``$APO.CORI`` (``C_VEL``/``C_ORI``) are unused.
* not assigned, and why: ``$VEL_AXIS`` and ``$VEL.CP`` are written before every PTP / LIN (as
  before); ``$CIRC_TYPE`` (no CIRC), ``$JERK`` (spline motions only), ``$FILTER`` and
  ``$ADVANCE`` (controller tuning, ``INITMOV`` takes them from ``$DEF_FLT_PTP`` and
  ``DEF_ADVANCE``), ``$IPO_MODE`` (``#BASE``, a requirement on the cell, below), the correction
  frames ``TOOL_CORR``/``BASE_CORR`` (used only by BAS's ``TOOL``/``BASE``, which this program
  does not call). The values must lie under the cell's ``$VEL_MA``/``$ACC_MA`` ceilings (400 deg/s,
  10 m/s^2 and 1000 deg/s^2 on the machine data below); the planner cannot check the cell's file.

A ``Program`` without a robot or whose robot has no ``[cartesian]`` table (a hand-made one)
gets none of these lines, and the text says nothing about them. The reader accepts each line
once, before the first motion (``$ORI_TYPE = #VAR | #CONSTANT | #JOINT``; the REALs with or
without a fraction, ``$ACC_AXIS[i]`` an INT 1..100): :meth:`Kuka.parse_motion_params` returns
them. :meth:`Kuka.check_motion_params` is the read-back: a program whose robot has the table
must state every one with the plan's value (relative ``MOTION_REL_TOL``) and ``#VAR``, else a
:class:`PostError` naming the line of the first motion (or of ``END``); :meth:`Kuka.emit` runs
it on its own text, so :func:`planner.post.emit_checked` never returns a program without them.

Sources: KUKA's own BAS package of a KR C4 (KSS 8.3: Naqiu06/KUKA-Robotics, commit ddad3e7,
``KRC/R1/System/bas.src``): ``INITMOV`` calls ``ACC_PTP(100.0)`` (``$ACC_AXIS[I]=DEF_ACC_PTP``,
or the factor itself, 100, when ``$ADAP_ACC<>#NONE``), ``VEL_PTP(100.0)``, ``ACC_CP(100.0)``
(``$ACC.CP=DEF_ACC_CP``, ``$ACC.ORI1/2=DEF_ACC_ORI1/2``), ``VEL_CP(DEF_VEL_CP)``,
``$VEL.ORI1/2=DEF_VEL_ORI1/2``, ``$APO.CPTP/CDIS/CVEL/CORI=DEF_APO_*``, ``$FILTER``,
``$ADVANCE``, ``$ORI_TYPE=#VAR ; variable orientation``, ``$CIRC_TYPE``, ``$JERK``, the
correction frames, ``BASE(0)``, ``$TOOL=TOOL_DATA[1]`` and ``$IPO_MODE=#BASE`` (when
``$TCP_IPO``); its ``CP_DAT`` sets ``$ORI_TYPE`` from ``LDAT_ACT.ORI_TYP`` (``#VAR`` when absent).
The same commit's ``KRC/R1/System/$config.dat``: ``DEF_ACC_PTP=50 ; ptp acceleration [%]``,
``DEF_VEL_ORI1/2=200 [GRAD/Sec]``, ``DEF_ACC_CP=2.3 [m/Sec2]``, ``DEF_ACC_ORI1/2=100
[GRAD/Sec2]``, ``DEF_APO_CPTP=50``, ``DEF_APO_CVEL=100``, ``DEF_APO_CDIS=3.0 [mm]``,
``DEF_APO_CORI=5.0 [Grad]``, ``LDEFAULT={..,ORI_TYP #VAR,..}``; ``KRC/R1/Mada/$machine.dat``:
``$ACC_MA={CP 10.0,ORI1 1000.0,ORI2 1000.0}`` ("[M/SEC2]", "[GRAD/SEC2]"), ``$VEL_MA={CP 3.0,
ORI1 400.0,ORI2 400.0}``. ``$ORI_TYPE``'s values: industrialmonitordirect.com, "KUKA CIRC Motion
Orientation Control with $ORI_TYPE and $CIRC_TYPE" (``#CONSTANT`` "remains fixed throughout
motion", the variable type "interpolates between start and end orientations"; set on its own
line before the motion), and "Resolving KUKA LIN_REL Unwanted Axis Tilt During Rotation" (KSS
8.6: the conventional LIN's orientation is a rotation/swivel interpolation, the A, B, C angles
are not interpolated one by one); robot-forum.com threads 12859 "Kuka ORI1 ORI2 Swivel vs
Orientation" (``$VEL.ORIx`` "refer to the rotation of the TCP orientation in Cartesian space",
not to wrist axes) and 25463 "Acceleration and Velocity for CP and PTP" (KRC4 8.3: writing
``$VEL.CP``/``$ACC.CP`` directly sets the next motion's values). Public posts that write the same
lines: a RoboDK KUKA KRC post processor (``setSpeedJoints``/``setAccelerationJoints`` write
``$VEL.ORI1/2`` deg/s and ``$ACC.ORI1/2`` deg/s^2) and KRL programs that write ``$ACC_AXIS[I]``,
``$VEL.ORI1/2``, ``$ACC.ORI1/2``, ``$ORI_TYPE = #VAR`` after ``BAS(#INITMOV,0)``. The KSS 8
"Programming manual for system integrators" itself (its ``$ORI_TYPE``, ``$VEL``, ``$ACC``,
``$ACC_AXIS`` pages) was not available to us; the units are the ones KUKA's data files state.

Status and Turn. Every ``E6POS`` carries ``S`` and ``T`` computed from
the plan's joints at that target (``LinearMove.joints_deg``) by :func:`status_turn`
(:meth:`Kuka.configuration`), KUKA's definition below, which rests on the wrist root point
(where the wrist axes intersect: a spherical wrist). An arm whose wrist axes do not meet in one
point (the UR arms, solver class ``parallel3``) has none, so the dialect programs the spherical
solver class only (``Kuka.supported_classes``) and refuses another before any work, naming the
dialects that can program it (:meth:`planner.post.Dialect.refusal`). The definition:

* ``S`` bit 0, the wrist root point (the intersection of the wrist axes, D-H frame 4's origin:
  ``fk_frames(robot, q)[4]``) in the A1 coordinate system ("if axis 1 is at 0 deg it is identical
  to the $ROBROOT coordinate system; for other values it moves with axis 1"): x >= 0 is the basic
  area (0), x < 0 the overhead area (1). The A1 frame is D-H frame 0 turned about the A1 axis by
  A1's turn ``theta1 - theta_offset1``; it is ROBROOT at A1 = 0 when frame 0 has the base's axes,
  as on every library robot.
* ``S`` bit 1, the arm: 1 when A3 >= phi, 0 when A3 < phi, phi the A3 angle at which the wrist
  root point lies on the line through the A2 and A3 axes (0 deg for an arm whose A3 and A4 axes
  intersect; "depends on the offset" otherwise). Computed without joint signs: in the arm plane
  (D-H x1, the A1 axis z0) the wrist root point lies on the side of the directed line A2 axis ->
  A3 axis that is "in front" when the upper arm points up (Beckhoff's "in front of the straight
  line through axes A2 and A3"), ``(r.z0)(d.x1) - (r.x1)(d.z0) >= 0`` with ``r`` = A2 -> A3
  axis and ``d`` = A3 axis -> wrist root point. :func:`a3_status_angle_deg` gives phi from the
  D-H chain (``theta3 = -atan2(-sin(alpha3) b4, a3)``: 5.48 deg = atan(35/365) on the
  ``kuka_kr6_r700_sixx``, where the test checks bit 1 == (A3 >= phi)).
* ``S`` bit 2, the wrist: the manual's table on the controller's A5 in degrees, 0 for
  0 <= A5 < 180 or A5 < -180, 1 for -180 <= A5 < 0 or A5 >= 180 (the sign of A5).
* ``T`` bit i (i = 0..5): 1 when axis A(i+1) < 0 deg, 0 when >= 0; an axis within
  ``TURN_ZERO_DEG`` (= ``PARSE_TOL_DEG``) of 0 counts as 0, the resolution at which the text
  and the re-solved target agree (a target on the x-z plane has A1 = +-1e-9 deg).

Written in decimal, ``S 2, T 35``: the form of the E6POS literals in KUKA's own ``.dat`` files
(``DECL E6POS XP01={X 0.0,Y 90.0,Z 5.0,A 0.0,B 0.0,C 180.0,S 1,T 6,E1 0.0,...}``, quoted in
robot-forum.com thread 42877 "Status and Turn clarification"); ``S 'B010', T 'B100011'`` is the
same INT in binary (visose/Robots writes that form).

The planner's labels (:mod:`kinematics.labels`) and S, tested on every library robot
(``tests/post/test_post_kuka_config.py``):

=====================  =========================================================
planner label          S bit
=====================  =========================================================
shoulder left / right  bit 0 = 0 (basic area) / 1 (overhead area)
elbow up / down        bit 1 = 1 / 0 with shoulder left; 0 / 1 with shoulder right
                       (bit 1 = up XOR right: A3 vs phi is relative to the upper
                       arm, the label to the line A2 axis -> wrist)
wrist noflip / flip    bit 2 = 0 / 1 where A5 turns with D-H theta5 (every library
                       robot but ``fanuc_r2000ib``); 1 / 0 where A5 = -theta5
                       (``fanuc_r2000ib``): bit 2 is the controller's A5 sign
=====================  =========================================================

S selects one of the 8 branches; T then selects the 2*pi turn: an axis whose limits hold two
equivalents (A6 +-350 deg: -10 and 350) has them on both sides of 0. An axis whose limits span
more than 720 deg holds three (``abb_irb2400`` J6 +-400 deg: -330, 30, 390), two with the same
sign: no S and T select the plan's one, and the controller-model check refuses the move ("the
controller would choose"), a limit of KUKA's T, not worked around.

How the controller uses S and T (KSS 8 system integrators' manual as quoted in robot-forum.com
thread 42877: "The robot controller only takes the programmed Status and Turn values into
consideration for PTP motions. They are ignored for CP motions", and "The robot controller
retains the previous Status value. The Turn value is determined by the path in CP motions"):
for a LIN the controller keeps the configuration of the start and follows the line, the
written S and T of its target are not used. What that means here:

* the plan's MOVL keeps its configuration along the line, so the target's S must equal the
  start's (the previous move's joints, when the program has them): :meth:`Kuka.emit` refuses a
  LIN whose S differs from its start's (the line would cross a singularity, where the
  controller stops). T is not compared: a joint that crosses 0 on the line changes it, and the
  controller determines T from the path.
* the controller model in :func:`planner.post.emit_checked` still re-solves every target from
  the text alone with its S and T and requires exactly one solution, the plan's joints: the
  written S/T is the configuration the controller arrives in, and the same text is correct for
  a PTP to that point (which does use S and T).
* a linear move without planned joints, or a program without a robot (a hand-made program),
  is written without S and T (reads back with ``config`` None; the controller keeps the start's).

References for S and T: KUKA System Software 8.x, Operating and Programming Instructions for
System Integrators (KSS 8.3 SI V4, 14.01.2015), section "Status" / "Turn" under the
POS/E6POS data types: its basic/overhead-area text is quoted in robot-forum.com thread 7173
"x_value of wrist root point" (the wrist root point and the A1 coordinate system, above); its
bit 2 table ((A5 >= 0 and A5 < 180) or A5 < -180) and the T bits in a robot-forum.com answer by
SkyeFire ("The T bit is False if the associated axis is >=0, and True if <0", example
{91, -45, 37, 1, -1, 0} -> T 'b010010' = 18; read as reproduced in the nvidia/Nemotron-CC-Math-v1
dataset page and in industrialmonitordirect.com, "Converting KUKA robot axis positions to
configuration (RST)"); the manual's own pages were not available to us. Siemens SINUMERIK ONE programming manual
12/2019 (6FC5398-2EP40-0BA0), section 3.9 Transformations, p. 710 (the KUKA-compatible STAT:
bit 0 basic/overhead range by the x value of the wrist axes' intersection in the A1 system;
bit 1 A3 >= 0 deg = 1 for intersecting A3/A4 axes, "for robots with an offset between axes 3
and 4, the angle at which the value of bit 1 changes depends on the magnitude of this offset";
bit 2 A5 < 0 deg = 1). Beckhoff TwinCAT TF5200 programming manual, "Status & Turn (IS, IT)"
(infosys.beckhoff.com .../tf5200_programming_manual/814171275.html: wrist behind A1 adds 1,
wrist in front of the straight line through A2 and A3 adds 2, A5 < 0 adds 4; turn lists the
negative signs of the axis angles). visose/Robots ``src/Robots/Manufacturers/KUKA/Krl.cs``
(``configNum = shoulder | !elbow << 1 | wrist << 2``, ``turnNum`` bit i for joint i < 0, written
``S'B..',T'B......'`` on PTP to a Cartesian point only; its LIN targets carry none).
robot-forum.com thread 45777 "KUKA status bit flip/no-flip" notes that KUKA's documents differ
on bit 2; we follow the table above (the sign of A5).

Numbers: 6 decimals for joints and targets (mm, deg), 9 for the frames (mm, deg: they read back
to 1e-6 mm and 1e-9 rad), ``$VEL.CP`` with the shortest digits that read back to the same float.
The controller holds a REAL in single precision (the tables' ``TOOL_DATA[1]={X 971.150024,..}``
is float32(971.15): a ``$CONFIG.DAT`` excerpt in blog.csdn.net/weixin_39720865/article/details/111221600),
about 6e-5 mm at 1000 mm: the text is exact to the plan, the controller rounds it once more.
KRL is case-insensitive; :meth:`Kuka.parse` reads exactly what :meth:`Kuka.emit` writes and raises
:class:`PostError` with the line number on anything else, including frames after the first
motion or stated twice.
"""

from __future__ import annotations

from .. import Dialect, Frames, Program
from . import reader, writer
from .config import TURN_ZERO_DEG, a3_status_angle_deg, status_turn, status_turns
from .motion import ACC_AXIS_PERCENT, MOTION_DIGITS, MOTION_REL_TOL, ORI_TYPE, ORI_TYPES, motion_params
from .reader import kuka_frame_matrix
from .writer import FRAME_DECIMALS, GIMBAL_COS_B, KRL_NAME_CHARS, krl_frame, krl_name, matrix_to_kuka_abc, target_names

__all__ = ["ACC_AXIS_PERCENT", "DIALECT", "FRAME_DECIMALS", "GIMBAL_COS_B", "KRL_NAME_CHARS", "MOTION_DIGITS",
           "MOTION_REL_TOL", "ORI_TYPE", "ORI_TYPES", "TURN_ZERO_DEG", "Kuka", "a3_status_angle_deg", "krl_frame",
           "krl_name", "kuka_frame_matrix", "matrix_to_kuka_abc", "motion_params", "status_turn", "target_names"]


class Kuka(Dialect):
    """KRL (module docstring): :mod:`.writer` writes the ``.src`` and the ``.dat``, :mod:`.reader`
    reads them back, :mod:`.config` gives Status and Turn, :mod:`.motion` the motion parameters."""

    name = "kuka"
    #: the vendor defines this configuration data on its own arms' geometry, the spherical
    #: wrist (module docstring, "Status and Turn"): no definition for another class (UR-like arms, offset
    #: wrists) is known, so those are refused before any work (:meth:`Dialect.refusal`)
    supported_classes = frozenset({"spherical"})
    configuration_data = "Status and Turn (S, T)"
    extension = "src"
    data_extension = "dat"         # the targets, as named E6AXIS/E6POS (module docstring, "Files")
    max_fj_percent = 100.0         # $VEL_AXIS is a percent of the axis maximum, 1..100
    linear_blend = "distance"      # pl mm: the approximation distance / zone radius / blend radius
    states_frames = True           # $TOOL and $BASE in the init (module docstring)
    states_load = True            # the job's tool load, when it gives one

    def configuration(self, robot, q) -> tuple[int, int]:
        """``(S, T)`` of controller joints ``q`` (rad, (6,)): :func:`status_turn`."""
        return status_turn(robot, q)

    def configurations(self, robot, Q) -> list:
        """``(S, T)`` of every row of ``Q``: :func:`.config.status_turns`."""
        return status_turns(robot, Q)

    def file_stem(self, program_name: str) -> str:
        """KRL: the file is named as its DEF (the controller refuses a module whose names differ)."""
        return krl_name(program_name)

    def emit(self, program: Program) -> str:
        """The ``.src`` (:func:`.writer.emit`), its motion parameters read back
        (:meth:`check_motion_params`), so that no program leaves here without them."""
        text = writer.emit(program)
        self.check_motion_params(text, program)
        return text

    def emit_data(self, program: Program) -> str:
        """The ``.dat``: :func:`.writer.emit_data`."""
        return writer.emit_data(program)

    def parse(self, text: str, data: str | None = None) -> list:
        """The moves of the ``.src`` with its ``.dat``: :func:`.reader.parse`."""
        return reader.parse(text, data)

    def parse_data(self, data: str) -> tuple[str, dict]:
        """The ``.dat``'s name and declarations: :func:`.reader.parse_data`."""
        return reader.parse_data(data)

    def parse_motion_params(self, text: str) -> dict:
        """The motion parameters the init states: :func:`.reader.parse_motion_params`."""
        return reader.parse_motion_params(text)

    def check_motion_params(self, text: str, program: Program) -> None:
        """The read-back of the motion parameters: :func:`.reader.check_motion_params`."""
        reader.check_motion_params(text, program)

    def parse_frames(self, text: str) -> Frames:
        """The tool and work frame the init states: :func:`.reader.parse_frames`."""
        return reader.parse_frames(text)


DIALECT = Kuka()
