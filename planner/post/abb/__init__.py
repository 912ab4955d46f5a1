"""ABB RAPID (IRC5 / OmniCore, "Technical reference manual - RAPID Instructions, Functions and
Data types": MoveAbsJ, MoveL, ConfL; data types jointtarget, robtarget, confdata, speeddata,
zonedata, tooldata, wobjdata, loaddata; RAPID Reference Manual, "Data": data scope, persistent
and constant declarations).

A ``.mod`` file: ``MODULE <name>``, the module's tool, work object, speed and zone data, then
its targets, ``PROC main()`` with the moves ... ``ENDPROC``, ``ENDMODULE``; comments are ``! ...``
lines.

* tool: ``LOCAL PERS tooldata tool_plan<n> := [TRUE, [[x,y,z],[q1,q2,q3,q4]], [mass, [cx,cy,cz],
  [1,0,0,0], 0, 0, 0]];``: robhold TRUE (the robot holds the tool), tframe the plan's flange -> TCP
  transform (``Frames.T_flange_tcp``) in the wrist coordinate system (tool0, the flange), mm and
  the unit quaternion with q1 = w; tload the tool's load (below), a point mass (aom identity,
  inertia 0).
* work object: ``LOCAL PERS wobjdata wobj_plan<n> := [FALSE, TRUE, "", [[x,y,z],[q1,..,q4]],
  [[0,0,0],[1,0,0,0]]];``: robhold FALSE (the robot holds the tool), ufprog TRUE (a fixed user
  frame, no coordinated mechanical unit, ufmec ""), uframe the plan's work frame
  (``Frames.T_base_work``), oframe identity, so that a target pose is ``uframe @ oframe @ target``.
  ``<n>`` are the plan's tool and frame numbers (:class:`Frames`; RAPID names its data, so the
  numbers are carried in the names; a hand-written module with other names reads as 1 and 1).
  Both are ``LOCAL``: local data hides global data of the same name inside the module, so a
  ``tool_plan1`` the cell already has in another module cannot take this one's place.
* targets: every move's target is a named constant declared in the module before ``PROC main()``,
  in the order of the moves, as RobotStudio writes taught targets (``CONST robtarget
  Target_10:=[...];``, References), and the move names it:
  ``LOCAL CONST jointtarget jpos1_start := [[j1,..,j6],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];``
  for ``MoveAbsJ jpos1_start, ...``, ``LOCAL CONST robtarget p2_corner := [[x,y,z],[q1,q2,q3,q4],
  [cf1,cf4,cf6,cfx],[9E+09,..]];`` for ``MoveL p2_corner, ...`` (the values as described under
  joint move and linear move below). Names (:func:`target_names`): ``jpos<k>`` for a jointtarget,
  ``p<k>`` for a robtarget (the FlexPendant's default names, ``jpos10``, ``p10``), k = 1, 2, ...
  the move's place in the program, then ``_<name>`` with the move's ``name`` (the waypoint's):
  accents dropped, every run of characters other than letters, digits and ``_`` one ``_``, a
  leading k not repeated (the paper job's ``1 start`` is ``jpos1_start``), at most 32 characters
  (RAPID's identifier limit, as :func:`rapid_name`); a move without a name is ``jpos<k>`` /
  ``p<k>``, the return home (a JointMove with ``only_axes`` and no name) ``jhome``. The
  ``jpos<k>`` / ``p<k>`` prefix, never cut, differs for every move, also without regard to case
  (RAPID does not tell upper from lower case in names), and begins no reserved word, so the
  names are valid and unique without a counter (as Fanuc's ``P[k:NAME]``); a name that still
  repeats (a second return home, the module's own name) gets ``_2``, ``_3``, .... Two moves to
  the same target each get a constant of their own: simpler, and one name per waypoint, as the
  job names them. ``CONST``: the value of a constant cannot be modified (a variable can be
  assigned by any routine, and a persistent's new value is written back into its declaration,
  References), so a running program cannot change a target and what the robot moves to is the
  value read back here. ``LOCAL``, as the tool and work object data: local data hides global
  data of the same name, so a ``p2_corner`` that another module of the task declares cannot
  take this one's place.
* joint move: ``MoveAbsJ jpos<k>..., vfj<fj>, <zone>, tool_plan<n>;`` to the jointtarget
  ``[[j1,..,j6],[9E+09,..]]`` (robax in degrees, no external axes: every extax 9E+09). The joint
  target depends on neither tool nor work object;
  the Tool argument gives the TCP whose speed and corner path the controller computes and the load
  of its dynamic model, and ``\\WObj`` can be left out when the robot holds the tool, so it is.
  RAPID has no joint-percent speed on MoveAbsJ, so each joint feed gets a speeddata of its own,
  declared in the module: ``CONST speeddata vfj<fj> := [50*fj, 5*fj, 5000, 1000];`` (v_tcp mm/s,
  v_ori deg/s, v_leax, v_reax): fj 100 is ``[5000, 500, 5000, 1000]``, the predefined v5000, and
  the controller caps every axis at its own maximum, so a faster request (the FJ200 return home)
  runs at the arm's limit. Parse-back reads fj = v_tcp / 50 from the declaration and checks
  v_ori = 5*fj.
* linear move: ``MoveL p<k>..., vfl<fl>, <zone>, tool_plan<n> \\WObj:=wobj_plan<n>;`` to the
  robtarget ``[[x,y,z],[q1,q2,q3,q4],[cf1,cf4,cf6,cfx],[9E+09,..]]`` (trans mm, rot, robconf,
  no external axes): the TCP of tool_plan<n> to the target given in wobj_plan<n> (without
  ``\\WObj`` the target would be in the world frame), with
  ``CONST speeddata vfl<fl> := [fl, 500, 5000, 1000];`` (the predefined vN pattern), the
  orientation the quaternion (q1 = w) of Rz(yaw) Ry(pitch) Rx(roll), the robot configuration
  (confdata) of the planned joints ``LinearMove.joints_deg`` (below), and ``ConfL \\On;`` before
  the first MoveL. A MoveL without planned joints (or a program without a robot) cannot have
  its confdata: it is written ``[0,0,0,0]`` under ``ConfL \\Off;`` and a comment says how many
  there are. Joint moves are MoveAbsJ (joint values, no configuration), no MoveJ is written, so
  no ConfJ either; the reader ignores a ConfJ line.
* blending: pl 0 is ``fine``; pl > 0 is a zone of pl mm declared in the module,
  ``CONST zonedata zpl<pl> := [FALSE, pl, 1.5*pl, 1.5*pl, 0.15*pl, 1.5*pl, 0.15*pl];``, the same
  proportions as the predefined zN (z10 = [FALSE, 10, 15, 15, 1.5, 15, 1.5]); parse-back reads
  pl = pzone_tcp (an integer) and checks the rest.

Tool load: ``Frames.tool_mass_kg`` and ``tool_cog_mm`` (the centre of gravity in the wrist
frame, mm) when the job gives them; else :data:`DEFAULT_TOOL_MASS_KG` = 1 kg at the midpoint of
the flange -> TCP segment, a stated nominal (the program says so in a comment). The load must
be > 0 (the controller reports a 0 kg load as "Undefined load", event 41438, References), and a
load far from the real one costs path accuracy (overshoot) or capacity (loaddata), so a
0.001 kg placeholder would only hide the problem: the cell must identify the tool's load (ABB's
LoadIdentify) and enter it in the tooldata.
A program without frames (``Program.frames`` None) declares the flange and the base frame
(identity) with that default load and says so.

What the cell must still match: the world frame must be the robot's base frame (wobjdata's
uframe is given in the world frame; the plan's work frame is base -> work), i.e. the base frame
calibration must be identity or the uframe corrected by it; the controller's joint zeros and
directions must be the kinematic model's (the MoveAbsJ values and the confdata quadrants are the
plan's joints); the real tool's TCP must be the job's tool (tframe), its load the stated one.

Configuration data (``confdata``, :func:`confdata`, :meth:`Abb.configuration`): a Cartesian
target has up to 8 IK solutions and their 2*pi turns; ABB names one by four integers.
The data is defined on the arm's geometry (the wrist centre where axes 4, 5, 6 meet: the
spherical wrist of ABB's six-axis arms), and its meaning is the arm model's (RAPID Reference
Manual, confdata, "Robot configuration data for 6400C": cf1 means another thing on that arm):
the dialect programs the spherical solver class only (``Abb.supported_classes``); a robot of
another class (the UR arms, ``parallel3``) is refused before any work, naming the dialects that
can program it (:meth:`planner.post.Dialect.refusal`).

* cf1, cf4, cf6: the quadrant (quarter revolution) of axes 1, 4 and 6, controller degrees:
  ``int(angle / 90)`` for angle >= 0, ``int(angle / 90 - 1)`` for angle < 0, so 0 is 0..90,
  1 is 90..180, -1 is -90..0 (:func:`quadrant`). They select the turn: a 2*pi variant of axis 1,
  4 or 6 lies four quadrants away (five between a negative multiple of 90 deg and its positive
  twin), so every variant ``kinematics.variants`` expands on these axes has its own cf1/cf4/cf6;
  the other shoulder is axis 1 + 180 deg (cf1 two apart), the other wrist axes 4 and 6 + 180 deg
  (cf4, cf6 two apart).
* cfx = 4 b1 + 2 b2 + b3, 0..7, from three conditions of the arm (ABB's table, References):
  b1 the wrist centre behind axis 1 (not in front of it), b2 the wrist centre behind the lower
  arm (the link from axis 2 to axis 3), b3 axis 5 negative. Computed from the arm's own geometry,
  not from joint ranges (:func:`cfx_bits`: D-H frames of ``kinematics.fk_frames``, the wrist
  centre the origin of frame 4): "in front of" axis 1 is the side the arm faces at its axis-1
  angle (frame 1's x, ABB's base x at axis 1 = 0), "in front of" the lower arm the side that is in
  front when the lower arm stands up, both measured in the frame that turns with axis 1. So the
  IRB 2400's parallel-arm coupling (controller axis 3 measured from the horizontal) and any
  elbow offset are in the geometry, not in a rule on axis 3's value. Each condition changes only
  where the arm passes a singularity: wrist centre on the axis-1 line, on the lower arm's line
  (arm stretched or folded), axis 5 = 0.

The planner's labels (:mod:`kinematics.labels`) and cfx, on every library robot (the test checks
it against the geometry of random joint vectors of each):

==========================  ==========================  =============================  ===============
planner label               b1: wrist centre, axis 1    b2: wrist centre, lower arm    cfx noflip/flip
==========================  ==========================  =============================  ===============
shoulder left, elbow up     in front (0)                in front (0)                   0 / 1
shoulder left, elbow down   in front (0)                behind (1)                     2 / 3
shoulder right, elbow down  behind (1)                  in front (0)                   4 / 5
shoulder right, elbow up    behind (1)                  behind (1)                     6 / 7
==========================  ==========================  =============================  ===============

b1 is the planner's shoulder (left is the +x1 side, ``u >= 0``). b2 is measured in the arm's own
frame, the planner's elbow in the direction it reaches: reaching backwards (right), elbow up
(above the line from axis 2 to the wrist centre) has the wrist centre behind the lower arm, so
b2 = [elbow down] xor [shoulder right]. b3 = [wrist flip] for axis 5 with sign +1 and no offset
(D-H theta5 = axis 5: both ABB arms, the KUKA, lai6r, Puma, Staubli) while |axis 5| < 180 deg;
it is [wrist noflip] on the Fanuc R-2000iB (axis 5 sign -1), and inverted again beyond
+-180 deg (lai6r's axis 5 reaches +-200 deg: its two turns then differ in b3).

How the controller uses it: with ``ConfL \\On`` it checks the configuration and stops program
execution rather than reach the target in another one (during a linear move as soon as an axis
deviates from the programmed configuration by more than the configured number of degrees;
before an axis-by-axis move starts when the programmed position is not reached in it); without
the check the robot takes the configuration closest to its current one (References: the RAPID
Reference Manual's "Robot configuration" section). The controller model of
:func:`planner.post.emit_checked` does the same from the text alone: every IK solution and
in-limit turn of the written target, those with the written confdata, exactly one, the planned
joints.

Two solutions with one confdata: on the IRB 2400 and IRB 1200 no two of the discrete solutions
share one. The 8 branches differ in cfx, the turns of axes 1, 4, 6 in cf1/cf4/cf6, and axes 2, 3
and 5 span less than 360 deg (IRB 2400: 210, 125, 240 deg; IRB 1200: 230, 270, 260 deg), so they
have no second turn; at the shoulder singularity the two shoulders still differ in cf1 (axis 1
+ 180 deg), at the elbow singularity the two elbows are one joint vector. The exception is the
wrist singularity (|sin theta5| < ``WRIST_SINGULAR_SIN``): axes 4 and 6 then turn together and a
continuum of joint vectors has the same confdata, so the controller, not the plan, would pick
axis 4; such a MoveL target is refused (:class:`PostError` naming the move; the IK model, which
holds axis 4 at the plan's value there, would not see it). Robots whose axis 2, 3 or 5 spans
360 deg or more can be written in RAPID too and do have such targets: the Fanuc R-2000iB's axis
3 (-132..230 deg: a target with it within 2 deg of a limit has a second turn of axis 3 with the
same confdata) and lai6r's axis 3 (-270..90 deg, exactly at a limit); the controller model
refuses them ("2 solutions of its target share the written configuration"). lai6r's axis 5
(+-200 deg) does not: its two turns have opposite signs.

Numbers: 6 decimals for degrees and mm, 12 for quaternions (frames read back to 1e-6 mm and
about 1e-12 rad), speeds and masses with the shortest digits that read back to the same float. The
orientation reads back as the Z-Y-X angles of the quaternion's matrix (kinematics
``matrix_to_rpy`` with pitch in [-90, 90]), entries within 1e-10 of -1, 0, 1 snapped so the
axis-aligned (gimbal-lock) poses read back as they were planned; a plan whose angles are not in
that canonical form fails the parse-back check. The reader is strict: one tooldata and one
wobjdata, persistent, robot-held tool with a load > 0, a fixed user frame; every move uses them
(a move with tool0 or wobj0, or with data the module does not declare, is a PostError naming the
line), a MoveL needs a ConfL before it and a cfx in 0..7; its confdata reads back as
``LinearMove.config`` under ``ConfL \\On`` (and is then checked by the controller model), as None
under ``ConfL \\Off``. Whitespace inside a declaration's aggregate is free, as in RAPID, so a declaration written
by hand in the manual's layout reads too; the frame read back is ``uframe @ oframe``.

Targets read back: a move names a target declared before ``PROC main()`` (RAPID's names do not
tell case, so neither does the lookup), of the instruction's type, or writes it inline, ``MoveL
[[x,y,z],...], v100, ...`` (RAPID allows both, and a hand-written module may); an undeclared
name, a name declared twice (two targets, or a target and other data, also when they differ only
in case), a declared type that does not fit the instruction (a robtarget for MoveAbsJ, a
jointtarget for MoveL), a target declared PERS or VAR, or one named by a reserved word is a
:class:`PostError` naming the line. A declared and an inline target are checked alike: the
aggregate (whitespace free) with six robot axes, or a position, a unit quaternion and integer
confdata with cfx in 0..7, every external axis 9E+09, finite numbers; an error in a declared
value names the declaration's line, one of the move (ConfL, tool, work object, speed, zone, the
target's name or type) the move's. A declared target no move uses is allowed (RobotStudio's
modules have them). The moves read back carry no ``name``: a name is a label, not data (as the
Fanuc reader's position comments).

Planned timing (``--timing plan``, ``Abb.states_durations``): a move with ``duration_s`` gets the
optional argument ``\\T`` (Time, a num in seconds) right after its speed data, as the manual's
syntax places it (``MoveAbsJ ... Speed [\\V] | [\\T] Zone [\\Z] [\\Inpos] Tool [\\WObj]``; MoveL
the same):  ``MoveAbsJ jpos1, vfj40 \\T:=2.224000, fine, tool_plan1;`` and ``MoveL p2,
vfl150 \\T:=0.916000, zpl5, tool_plan1 \\WObj:=wobj_plan1;``. ``\\T`` is the total time of the
move and replaces the speeds of the speed data (which stay declared and written, so the feeds
still read back; ``\\V`` and ``\\T`` exclude each other); a move without ``duration_s`` is written
as before, so a program planned without ``--timing plan`` is byte for byte what it was. The
time has 6 decimals (round-off <= 5e-7 s), so ``DURATION_TOL_S`` stays the class default, 1e-6
s; a time <= 0, not finite, or 0 at 6 decimals is a PostError naming the move. The reader takes
``Speed \\T:=t,`` with or without a space or a comma before the backslash (the manual writes
``v500 \\T:=5,``, the ROS-Industrial driver ``move_speed, \\T:=...,``) and returns t in
``duration_s`` (None without ``\\T``); a ``\\T`` <= 0 is a PostError. A comment in the module says
how many moves carry a time.

How close the controller's cycle is then likely to be to the plan's: the programmed time is a
time, not a speed, so it is the same whatever the controller's speed profile would have made of
the feed, and on moves that end in ``fine`` (every joint move, every linear move not blended) the
move starts and ends at rest on both sides, so the sum of the times, the plan's cycle, is what
the controller is asked for. What could not be established from what was read: (1) the shape of
the controller's acceleration inside the time (the plan's trajectory is its own time law; the
controller plans its own profile to the same end time, and no source read documents that
profile or whether the controller lengthens a move whose time its own dynamic model, with the
stated tool load, cannot meet); (2) how the time of a move that ends in a zone (``zpl<pl>``,
the blended corner of two MoveL) is split with the corner path (the plan's split is
:mod:`planner.timing.blend`'s; the controller's is not documented in what was read), so the moves
around a blended corner may each differ from the plan by part of the corner time while their
sum likely still holds; (3) the speed override: the time scales with it (a blog example: after
``VelSet 50, 800`` a ``MoveL p3, v1000 \\T:=5, z10, tool1`` takes 10 s; the pendant's speed override
likely the same, not documented in what was read), so the cell must run at 100 % and without a VelSet below
100 for the cycle to be the plan's. A ROS-Industrial maintainer reports that their driver's
MoveAbsJ ``\\T`` trajectories (zone z10 between points) do not finish within the time MoveIt
planned (References): expect the real cycle at or somewhat above the plan's, most for short,
blended moves, and measure it on the cell (nothing read quantifies it).

References (what was read; the current ABB manual itself was not available):

* Configuration data: ABB, RAPID Reference Manual (BaseWare, yumpu.com document 5679047), data
  type *confdata* (page 165 of the viewer: "the current quadrant of axis 1, axis 4 and axis 6 ...
  quadrant 0 is the first quarter revolution, 0-90 deg, in a positive direction from the zero
  position; quadrant 1 is the next revolution, 90-180 deg ... Quadrant -1 is the revolution
  0 deg - (-90 deg)") and Motion and I/O principles, section 4 "Robot configuration" (page 153:
  the quarter revolution ``int(angle / (pi/2))`` of a positive and ``int(angle / (pi/2) - 1)``
  of a negative joint angle, Figures 33-34; "if the correct configuration is not attained,
  program execution will stop"; during linear movement with the check active "program execution
  stops as soon as any one of the axes deviates more than the specified number of degrees";
  with a configuration check on axis-by-axis or modified linear movement "the robot always moves
  to the programmed axis configuration. If the programmed position and orientation are not
  achieved, program execution stops before starting the movement"; page 154: the
  configuration error of a position "programmed off-line with a faulty configuration"). That
  edition predates cfx. The eight-configuration table (cfx 0..7: wrist centre in front of /
  behind axis 1, in front of / behind the lower arm, axis 5 positive / negative) as given in
  CEAD-group/py-opw-kinematics ``AXIS_CONFIGURATION.md`` and in 4rtur1t0/ARTE
  ``RAPID/functions/compute_configuration.m``, which cites ABB's online Technical reference
  manual page on confdata (RapidIFDTechRefManual). ARTE computes the conditions as here: the x
  of the wrist centre in D-H frame 1 (axis 1) and its y in frame 2 (the lower arm), both turning
  with axis 1, and the sign of axis 5; CEAD-group ``src/axis_configuration.rs`` takes the
  lower-arm condition from axis 3 (< -90 deg, no elbow offset); its IRB 1660 test vectors (cfx 4
  and 5) agree with this module (tests/post/test_post_abb_config.py).
  ros-industrial-attic/robodk_postprocessors ``ABB_RAPID_IRC5.py``: cf1/cf4/cf6 =
  ``floor(joint / 90)`` (the same but at negative multiples of 90 deg), cfx = 4 rear + 2 lower
  arm + flip. RobotComponents/RobotComponents ``RobotComponents/Kinematics/InverseKinematics.cs``:
  configurations 0-3 with the wrist centre in front of axis 1, 4-7 with axis 1 turned 180 deg.
  The ConfL page of the Technical reference manual itself was not available.

* ABB, RAPID Reference Manual (BaseWare, "Basic Characteristics RAPID", yumpu.com document
  5679047): data types *tooldata* (robhold, tframe "defined using the wrist coordinate system",
  tload, the example ``gripper := [TRUE, [[97.4, 0, 223.1], [0.924, 0, 0.383, 0]], [5, [23, 0, 75],
  [1, 0, 0, 0], 0, 0, 0]]`` rotated 45 deg about y, i.e. q1 = w; "should be defined as a
  persistent variable (PERS)"; tool0 is the wrist coordinate system), *loaddata* (the centre of
  gravity of a tool in the wrist coordinate system; all inertia 0 = a point load; a wrong load
  impairs path accuracy), *wobjdata* (robhold, ufprog, ufmec; uframe "defined in the world
  coordinate system" when the robot holds the tool; oframe "defined in the user coordinate
  system"), MoveC / ArcC argument ``[\\WObj]`` ("When this argument is omitted, the robot position
  is referenced to the world coordinate system"), section 5.1 Data scope (local program data
  hides global data with the same name).
* Data declarations: ABB, RAPID Reference Manual (BaseWare, "Basic Characteristics RAPID",
  yumpu.com document 5679047), section 5.1 Data scope (page 96 of the viewer: "A constant
  represents a static value and cannot be assigned a new value"; a persistent's update "cause[s]
  the initialisation value of the persistent declaration to be updated"; "The optional local
  directive of a data declaration classifies data as local (within the module), otherwise it is
  global"; "Within its scope, local program data hides any global data or routine with the same
  name"), 5.3 Persistent declaration and 5.4 Constant declaration (page 98: "The value of a
  constant cannot be modified", ``CONST num pi := 3.141592654;``). Data types robtarget and
  jointtarget: ros-industrial abb_rapid_msgs ``RobTarget.msg`` (docs.ros.org; trans, rot q1..q4,
  robconf cf1, cf4, cf6, cfx, extax, after the Technical reference manual); an ABB forum thread's
  ``P1=[[568,190,300],[0,0.707107,-0.707107,0],[-1,0,-1,0],[9E+09,9E+09,9E+09,9E+09,9E+09,0]]``
  (tech-community.robotics.abb.com/t/robtarget-data/1541); RobotStudio's modules in public
  repositories (``MODULE Module1`` then ``CONST robtarget Target_10:=[[307.988,295.417,
  -1179.517],[0,1,0,0],[0,0,0,0],[9E+09,...]];``; the search index did not name the
  repositories), global constants there. Reserved words: the keywords of the
  RAPID grammar in BossyMr/intellij-rapid ``src/main/grammar/Rapid.bnf`` (ALIAS ... XOR, TASK;
  its data rule ``[LOCAL | TASK] (VAR | PERS | CONST) type name [:= value];``), 45 of which
  rapidchecker's grammar lists as reserved (it does not flag a target named by one); the kernel
  manual's own list and its identifier length were not read (32, as the module's other names).
* ABB, Application manual MultiMove, 3HAC021272-001 rev. H, section 6.3 Coordinated work
  objects (manualshive.com): ufprog TRUE for a work object no mechanical unit moves, ufmec "".
* MoveAbsJ arguments (a Chinese translation of the manual's MoveAbsJ section,
  abbjqr.gbsrobot.com/news/index.php?itemid=24292): ``... Zone [\\Z] [\\Inpos] Tool [\\WObj]``;
  Tool: the TCP and load of the tool data, the TCP used for the speed and corner path; \\WObj may
  be omitted when the robot holds the tool.
* ros-industrial/abb_libegm issue #73: controller event 41438 "Undefined load" for a loaddata of
  0 kg (``load0`` is 0.001 kg); robotics/open_abb ``RAPID/SERVER.mod``: ``PERS tooldata`` /
  ``PERS wobjdata`` aggregates in this layout, ``MoveL ..., currentTool \\WObj:=currentWobj``.
* ros-industrial/abb_robot_driver_interfaces ``abb_rapid_msgs/msg/ToolData.msg`` and
  ``WObjData.msg``: the same field meanings, after the Technical reference manual.
* ``\\T`` (Time): a Chinese translation of the manual's motion instructions, "ABB机器人常用指令详解"
  (360docs.net/doc/7114964515.html): the argument list ``MoveAbsJ [\\Conc] ToJointPos [\\ID]
  [\\NoEOffs] Speed [\\V] | [\\T] Zone [\\Z] [\\Inpos] Tool [\\Wobj]``, and the examples with the time
  after the speed data, ``MoveC *, *, v500 \\T:=5, fine, grip3;`` and a MoveAbsJ to a fine point,
  each "整个运动需要 5 秒钟" (the whole movement takes 5 seconds). A CSDN blog on ABB speed control
  (blog.csdn.net/weixin_39917576/article/details/111179201): ``VelSet 50, 800;`` then ``MoveL p3,
  v1000 \\T:=5, z10, tool1;`` takes 10 s ("T 代表限定时间", T is the stated time, scaled by the 50 %
  override). ros-industrial/abb ``abb_driver/rapid/ROS_motion.mod``: ``MoveAbsJ target, move_speed,
  \\T:=trajectory{current_index}.duration, stop_mode, tool0;`` (z10 between the points, fine at the
  end), the time stated per move of a planned trajectory; and a maintainer's comment there
  (gavanderhoorn, 2021-01-11, in the ros-industrial/abb thread stored as github.com/ros-industrial/
  abb/pull/10) that this RAPID implementation "is unable to execute the transferred trajectory
  within the time expected by MoveIt's trajectory execution manager". The English MoveL / MoveAbsJ
  pages of the Technical reference manual were searched for and not found.
"""

from __future__ import annotations

from .. import Dialect, Frames, Program
from .._numbers import quat_of_rpy_deg, rpy_deg_of_matrix
from . import reader, writer
from .config import QUADRANT_TOL_DEG, SIDE_TOL_M, cfx_bits, confdata, quadrant, wrist_singular
from .syntax import RAPID_NAME_CHARS, RAPID_RESERVED_WORDS, rapid_name
from .writer import DEFAULT_TOOL_MASS_KG, HOME_TARGET, target_name, target_names, tool_names

__all__ = ["DEFAULT_TOOL_MASS_KG", "DIALECT", "HOME_TARGET", "QUADRANT_TOL_DEG", "RAPID_NAME_CHARS",
           "RAPID_RESERVED_WORDS", "SIDE_TOL_M", "Abb", "cfx_bits", "confdata", "quadrant", "quat_of_rpy_deg",
           "rapid_name", "rpy_deg_of_matrix", "target_name", "target_names", "tool_names", "wrist_singular"]


class Abb(Dialect):
    """RAPID (module docstring): :mod:`.writer` writes the module, :mod:`.reader` reads it back,
    :mod:`.config` gives the confdata, :mod:`.syntax` holds RAPID's rules both follow."""

    name = "abb"
    #: the vendor defines this configuration data on its own arms' geometry, the spherical
    #: wrist (module docstring, "Configuration data"): no definition for another class (UR-like arms, offset
    #: wrists) is known, so those are refused before any work (:meth:`Dialect.refusal`)
    supported_classes = frozenset({"spherical"})
    configuration_data = "confdata [cf1, cf4, cf6, cfx]"
    extension = "mod"
    linear_blend = "distance"      # pl mm: the approximation distance / zone radius / blend radius
    states_frames = True           # PERS tooldata / wobjdata declared in the module, used by every move
    states_load = True            # tload: the job's, or the stated nominal when it gives none
    states_durations = True        # ``\T:=<s>`` after the speed data (module docstring, "Planned timing")
    #: a duration is written with 6 decimals (the writer's ``_DURATION_DECIMALS``: round-off
    #: <= 5e-7 s), so the class default 1e-6 s holds
    DURATION_TOL_S = 1e-6

    def configuration(self, robot, q) -> tuple[int, int, int, int]:
        """``(cf1, cf4, cf6, cfx)`` of controller joints ``q`` (rad, (6,)): :func:`confdata`."""
        return confdata(robot, q)

    def configurations(self, robot, Q) -> list:
        """``(cf1, cf4, cf6, cfx)`` of every row of ``Q``: :func:`.config.confdatas`."""
        from .config import confdatas
        return confdatas(robot, Q)

    def file_stem(self, program_name: str) -> str:
        """RAPID: the module file is named as its MODULE (RobotStudio and the controller's file
        manager expect ``NAME.mod`` for ``MODULE NAME``)."""
        return rapid_name(program_name)

    def emit(self, program: Program) -> str:
        """The module's text: :func:`.writer.emit`."""
        return writer.emit(program)

    def parse(self, text: str, data: str | None = None) -> list:
        """The module's moves: :func:`.reader.parse`."""
        self.refuse_data(data)          # a RAPID module holds its own data
        return reader.parse(text)

    def parse_frames(self, text: str) -> Frames:
        """The tooldata and wobjdata the module declares: :func:`.reader.parse_frames`."""
        return reader.parse_frames(text)


DIALECT = Abb()
