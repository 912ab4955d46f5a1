"""The ``sixr`` command line: a thin shell over the library (no logic of its own).

Heavy imports (numpy, the kinematics) happen inside the commands, so ``sixr --help`` is
instant.

pydantic's plugins are off in a ``sixr`` command: :func:`main` sets ``PYDANTIC_DISABLE_PLUGINS
= __all__`` (pydantic's documented switch, https://docs.pydantic.dev/latest/concepts/plugins/
"Disabling Plugins") before the job model is built, since looking the plugins up reads the
metadata of every installed package (7-60 ms of a cold ``sixr plan``, more in a large
environment) and the command uses none. A user who relies on a pydantic plugin (e.g. logfire's)
in ``sixr`` sets ``SIXR_PYDANTIC_PLUGINS=1``; a ``PYDANTIC_DISABLE_PLUGINS`` already set is left
as it is. The setting is this process's (and its helpers', which inherit it), never the
library's: ``import planner`` changes nothing.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

from . import registry


def _robot(args):
    import robots

    from .errors import UserError
    from .views import tool_load_args
    try:
        kw = tool_load_args(args.tool_mm)
    except UserError as exc:          # named as the option, not as the robot file's field
        raise UserError(f"--tool-mm{str(exc).removeprefix('tool_mm')}") from None
    return robots.load(args.robot, **kw)


def cmd_robots(args) -> int:
    """The library: name, IK solver class (``kinematics.ik.solver_class``; "none" where no
    registered solver handles the chain: FK only, and ``--json`` gives the reason) and title."""
    import robots
    from kinematics.ik import no_solver_reason, solver_class
    rows = []
    for name in robots.names():
        spec = robots.load(name)
        rows.append({"name": name, "title": spec.title, "solver_class": solver_class(spec),
                     "no_solver_reason": no_solver_reason(spec)})
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        w = max(len(str(row["name"])) for row in rows)
        cls = [row["solver_class"] or "none (FK only)" for row in rows]
        wc = max(len(c) for c in cls + ["solver"])
        print(f"{'robot':<{w}}  {'solver':<{wc}}  title")
        for row, c in zip(rows, cls):
            print(f"{row['name']:<{w}}  {c:<{wc}}  {row['title']}")
    return 0


def cmd_fk(args) -> int:
    from .views import fk_view
    robot = _robot(args)
    out = fk_view(robot, args.joints_deg)
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"{robot.title}, tool {out['tool_mm']:g} mm" if out["tool_mm"] is not None else robot.title)
    print(f"joints (deg): {' '.join(f'{v:g}' for v in args.joints_deg)}")
    x, y, z = out["xyz_mm"]
    print(f"TCP xyz (mm): {x:.4f} {y:.4f} {z:.4f}")
    for name in ("n", "o", "a"):
        v = out["noa"][name]
        print(f"{name}: [{v[0]:.6f}, {v[1]:.6f}, {v[2]:.6f}]")
    return 0


def cmd_ik(args) -> int:
    from .views import ik_view, target_matrix
    robot = _robot(args)
    T = target_matrix(args.xyz_mm, noa=args.noa, rpy_deg=args.rpy_deg, quat_wxyz=args.quat)
    out = ik_view(robot, T, args.q_ref_deg)
    sols = out["solutions"]
    if args.json:
        print(json.dumps(out, indent=2))
        return 0 if sols else 1
    tool = f", tool {out['tool_mm']:g} mm" if out["tool_mm"] is not None else ""
    print(f"{robot.title}{tool}; status: {out['reason']}")
    if not sols:
        return 1
    names = robot.joint_names
    print(f"{'#':>3} {'branch':>6} {'U/D':>4} {'L/R':>5} {'N/F':>6} " + "".join(f"{n:>11}" for n in names) + f"{'|sin t5|':>10}")
    for i, s in enumerate(sols):
        lab = s["labels"]
        print(f"{i + 1:>3} {s['branch'] + 1:>6} {lab['elbow']:>4} {lab['shoulder']:>5} {lab['wrist']:>6} "
              + "".join(f"{v:>11.5f}" for v in s["joints_deg"]) + f"{s['singular']['sin_theta5']:>10.4f}")
    return 0


def cmd_robot_check(args) -> int:
    """``sixr robot check``: the robot's home pose, reach, joint ranges and solver class, held
    against the data-sheet figures given (else the file's ``[datasheet]``): 0 when every figure
    agrees, 1 when one differs (named), 2 for bad input (robots.check)."""
    import robots
    from robots import check as rc
    spec = robots.load(args.robot)
    ranges = []
    for token, mn, mx in args.joint_range or []:
        j = rc.joint_index(spec, token)
        try:
            ranges.append((j, float(mn), float(mx)))
        except ValueError:
            raise rc.CheckInputError(f"--joint-range {token}: expected MIN MAX in deg, got {mn!r} {mx!r}") from None
    options = (args.home_tcp_mm, args.reach_mm, ranges)
    if any(o for o in options if o is not None):
        given: rc.Given | None = rc.Given(
            home_tcp_mm=tuple(args.home_tcp_mm) if args.home_tcp_mm else None, tol_mm=args.tol_mm,
            reach_mm=args.reach_mm, reach_of=args.reach_of, reach_tol_mm=args.reach_tol_mm,
            joint_ranges=tuple(ranges), joint_tol_deg=args.joint_tol_deg)
    else:
        given = rc.datasheet_given(spec)
    flange = given is not None and given.reach_mm is not None and given.reach_of == "flange"
    report = rc.analyse(spec, workspace=flange or not args.reach_only)
    lines = rc.compare(report, given) if given is not None else []
    status = "nothing compared" if not lines else "ok" if all(ln.ok for ln in lines) else "differs"
    if args.json:
        print(json.dumps({"report": report.as_dict(), "compared_with": given.origin if lines and given else None,
                          "comparison": [ln.as_dict() for ln in lines], "status": status}, indent=2))
    else:
        print(rc.text(report, lines, given))
    return 1 if status == "differs" else 0


def _load_job(path):
    from .job import load_job
    return load_job(path)


def cmd_select(args) -> int:
    from .pipeline import run_selection
    from .outputs.report import selection_dict, selection_table
    rep = run_selection(_load_job(args.job), args.profile)
    if args.json:
        print(json.dumps(selection_dict(rep), indent=2))
    else:
        print(selection_table(rep))
    return 0 if rep.selection.status == "ok" else 1


def cmd_compare(args) -> int:
    import numpy as np

    from .atomic import write_text
    from .pipeline import run_selection
    from .outputs.files import OutputError, check_out_file
    from .outputs.report import COMPARE_COLUMNS, compare_profile_names, compare_rows, compare_table
    from .selection.select import NEAR_SINGULAR_DEG
    for option, path in (("--csv", args.csv), ("--plot", args.plot)):
        if path is not None:
            check_out_file(path, option)
    job = _load_job(args.job)
    if args.profiles is None:
        names = compare_profile_names(job)
    else:
        names = [p.strip() for p in args.profiles.split(",") if p.strip()]
    if not names:
        print("sixr: error: --profiles: expected a comma-separated list of profile names", file=sys.stderr)
        return 2
    reports = [run_selection(job, n) for n in names]
    rows = compare_rows(reports)
    if args.csv:
        import csv
        import io
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=COMPARE_COLUMNS, extrasaction="ignore", lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
        try:
            write_text(args.csv, buf.getvalue())
        except OSError as exc:
            raise OutputError("--csv", args.csv, exc.strerror or str(exc)) from None
    if args.plot:
        from .outputs.plots import plot_profiles
        try:
            plot_profiles(reports, args.plot)
        except OSError as exc:
            raise OutputError("--plot", args.plot, exc.strerror or str(exc)) from None
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        print(f"{job.name}: {reports[0].robot.title}, {len(job.waypoints)} waypoints, from "
              f"{'the start configuration' if job.start_deg else 'home'}")
        print(compare_table(rows, reports[0].robot.joint_names))
        for rep in reports:
            sel = rep.selection
            near = [i for i in range(len(rep.job.waypoints)) if sel.status == "ok"
                    and sel.sin_theta5[i] < np.sin(np.radians(NEAR_SINGULAR_DEG))]
            notes = []
            if near:
                notes.append(f"near the wrist singularity at waypoints {near}")
            if sel.theta5_crossings:
                notes.append(f"moves into waypoints {sel.theta5_crossings} pass theta5 = 0/180")
            notes += [r for _, r in sel.failed]
            row = next(r for r in rows if r["profile"] == rep.profile.name)
            if row.get("timing_error"):
                notes.append(f"not timed: {row['timing_error']}")
            if notes:
                print(f"  {rep.profile.name}: " + "; ".join(notes))
    return 0 if all(r["status"] == "ok" for r in rows) else 1


#: jobs this long show a progress bar in `sixr plan`
PROGRESS_MIN_WAYPOINTS = 500


def cmd_plan(args) -> int:
    import time

    from .gcpause import collector_paused

    # No cyclic garbage collection during the command (given back after it, for in-process
    # callers): the imports alone set off 230 collections, 180-225 ms CPU of a cold plan of the
    # paper job, and the planner leaves almost nothing cyclic behind (574 objects after a
    # 10,000-waypoint plan, the same peak RSS with and without the collector: measured). The
    # imports' objects, which live for the process, go to the oldest generation unvisited
    # (planner.gcpause: a one-off block)
    with collector_paused(untraversed=True):
        from .outputs.plot_worker import PlotWorker, second_core_free
        t0 = time.perf_counter()
        # first: a helper that imports the joint plot's drawing while this process plans, when a core is free for it
        plotter = PlotWorker() if second_core_free() else None
        try:
            return _plan_with(args, plotter, t0)
        finally:
            if plotter is not None:
                plotter.close()


def _plan_with(args, plotter, t0: float) -> int:
    import time
    from pathlib import Path

    from .model import plan_summary
    from .outputs.files import OutputError, check_out_dir, safe_folder_name, write_outputs
    from .pipeline import plan
    if args.out:
        check_out_dir(args.out, "--out")      # before the work: a bad --out costs nothing
    job = _load_job(args.job)
    out = Path(args.out) if args.out else Path("out") / safe_folder_name(job.name)
    if not args.out:
        check_out_dir(out, "--out (default out/<job name>)")
    show = len(job.waypoints) >= PROGRESS_MIN_WAYPOINTS or args.verbose
    tty = sys.stderr.isatty()
    steps = ("loaded", "planned (selection, time law, program)", "outputs written")

    def stage(k: int, detail: str = "") -> None:
        """A progress bar over the pipeline's stages, on stderr (one line per stage off a terminal)."""
        if not show:
            return
        done = int(20 * (k + 1) / len(steps))
        line = f"[{'#' * done}{'.' * (20 - done)}] {k + 1}/{len(steps)} {steps[k]}{detail} ({time.perf_counter() - t0:.2f} s)"
        end = "\n" if (not tty or k == len(steps) - 1) else ""
        print(("\r" if tty else "") + line.ljust(100), end=end, file=sys.stderr, flush=True)

    stage(0, f": {len(job.waypoints)} waypoints")
    p = plan(job, profile=args.profile, mode=args.mode, dialect=args.dialect, dt=args.dt_ms / 1000.0,
             blend=args.blend, return_home_fj=args.return_home_fj, program_timing=args.timing)
    stage(1, ": " + ", ".join(f"{k} {v:.2f} s" for k, v in p.stage_seconds.items()))
    try:
        files = write_outputs(p, out, plotter=plotter)
    except OSError as exc:      # what the check could not foresee (a full disk, a name too long)
        raise OutputError("--out", out, exc.strerror or str(exc)) from None
    stage(2)
    s = plan_summary(p)
    print(f"{s.job}: {s.robot_title}; profile {s.profile}, mode {s.mode}")
    print(f"  {s.waypoints} waypoints, cycle time {s.cycle_time_s:.3f} s, {s.samples} samples at {s.dt_s * 1000:g} ms")
    print(f"  motion {s.motion_deg:.1f} deg in all, {s.configuration_changes} configuration changes, "
          f"{len(s.selection_warnings)} warnings")
    for w in s.selection_warnings[:5]:
        print(f"  warning: {w}")
    for n in s.timing_notes[:8]:       # what the time law decided (stops, blends, slowdowns)
        print(f"  timing: {n}")
    hidden = max(0, len(s.selection_warnings) - 5) + max(0, len(s.timing_notes) - 8)
    if hidden:
        print(f"  ... and {hidden} more in {out}/plan.json (selection.warnings, timing.notes)")
    print(f"  wrote {out}/: " + ", ".join(f.name for f in files))
    return 0


def cmd_batch(args) -> int:
    from .batch import run_batch
    from .outputs.files import check_out_dir
    if args.workers is not None and args.workers < 1:
        print(f"sixr: error: --workers: expected at least 1 process, got {args.workers}", file=sys.stderr)
        return 2
    check_out_dir(args.out, "--out")
    profiles = [p.strip() for p in args.sweep_profiles.split(",") if p.strip()] if args.sweep_profiles else None

    def progress(done, total):
        bar = "#" * int(20 * done / total)
        print(f"\r[{bar:<20}] {done}/{total} jobs", end="\n" if done == total else "", file=sys.stderr, flush=True)

    rows = run_batch(args.jobs, args.out, workers=args.workers, profiles=profiles, dask=args.dask, mode=args.mode,
                     dialect=args.dialect, progress=progress, out_option="--out")
    ok = sum(r["status"] == "ok" for r in rows)
    print(f"{ok} of {len(rows)} planned; summary in {args.out}/summary.csv")
    for r in rows:
        if r["status"] != "ok":
            print(f"  {r['job']}{' [' + r['profile'] + ']' if r['profile'] else ''}: {r['error']}")
    return 0 if ok == len(rows) else 1


def _loopback(host: str) -> bool:
    import ipaddress
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def cmd_serve(args) -> int:
    """``sixr serve``: check the options, open the store (a locked or damaged one refuses with
    exit 2), bind the socket (so a port in use is a message, and ``--port 0`` takes a free one),
    print the page's, the API docs' and the data directory's place, and serve."""
    import os
    import socket

    from .service.store import backup
    if args.backup is not None:
        print(f"backed up {backup(args.data, args.backup)} from {args.data}")
        return 0
    from .service.middleware import TOKEN_RE
    token = args.token if args.token is not None else os.environ.get("SIXR_TOKEN") or None

    def refuse(msg: str) -> int:
        print(f"sixr: error: {msg}", file=sys.stderr)
        return 2
    if token is not None and not TOKEN_RE.fullmatch(token):
        return refuse("--token: expected 16 to 256 characters from A-Z a-z 0-9 . _ ~ + / = - (e.g. python -c "
                      "'import secrets; print(secrets.token_urlsafe(32))')")
    if not _loopback(args.host) and token is None and not args.insecure:
        return refuse(f"--host {args.host}: not a loopback address, and the service has no user authentication; "
                      f"give --token TOKEN (or SIXR_TOKEN) to require a bearer token, or --insecure to serve "
                      f"anyone who can reach {args.host}")
    for name in ("keep_days", "header_timeout_s", "body_timeout_s", "keep_alive_s", "plan_timeout_s", "job_timeout_s"):
        v = getattr(args, name)
        if not (math.isfinite(v) and (v >= 0 if name == "keep_days" else v > 0)):
            what = ">= 0 days (0: keep every job)" if name == "keep_days" else "a positive number of seconds"
            return refuse(f"--{name.replace('_', '-')}: expected {what}, got {v:g}")
    if args.workers < 1:
        return refuse(f"--workers: expected at least 1, got {args.workers}")
    if args.job_workers is not None and not 1 <= args.job_workers <= args.workers:
        return refuse(f"--job-workers: expected 1 to --workers ({args.workers}), got {args.job_workers}")
    if args.queue_limit < 0:
        return refuse(f"--queue-limit: expected 0 or more waiting requests per lane, got {args.queue_limit}")
    if not 0 <= args.port <= 65535:
        return refuse(f"--port: expected 0 to 65535, got {args.port}")
    from kinematics import accel
    try:
        kernels = accel.describe()        # what the workers will do (they enable the kernels as they warm up)
    except accel.AccelError as exc:
        return refuse(str(exc))
    import uvicorn

    from .service import create_app
    from .service.middleware import allowed_hosts, header_deadline_protocol
    host = args.host.strip("[]")
    sock = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, args.port))
    except OSError as exc:
        sock.close()
        return refuse(f"--host {args.host} --port {args.port}: cannot listen there ({exc.strerror})")
    port = sock.getsockname()[1]
    try:
        app = create_app(args.data, workers=args.workers, job_workers=args.job_workers, queue_limit=args.queue_limit,
                         plan_timeout_s=args.plan_timeout_s, job_timeout_s=args.job_timeout_s,
                         keep_days=args.keep_days, body_timeout_s=args.body_timeout_s,
                         token=token, hosts=allowed_hosts(host, port, tuple(args.allow_host)))
    except BaseException:
        sock.close()
        raise
    shown = f"[{host}]" if ":" in host else host
    url = f"http://{'127.0.0.1' if host in ('0.0.0.0', '') else '[::1]' if host == '::' else shown}:{port}"
    keep = "forever" if args.keep_days == 0 else f"{args.keep_days:g} days"
    print(f"sixr serve: the page  {url}/" + ("?token=TOKEN (once; a cookie keeps it)" if token else ""))
    print(f"            API docs  {url}/docs (OpenAPI {url}/openapi.json)")
    print(f"            data      {os.path.abspath(args.data)} (finished jobs kept {keep})")
    print(f"            kernels   {kernels}")
    if token is None and not _loopback(args.host):
        print("            WARNING: --insecure: no token, anyone who can reach this address can use it")
    print("            (Ctrl-C stops it; running plans finish first)", flush=True)
    config = uvicorn.Config(app, log_level="warning", http=header_deadline_protocol(args.header_timeout_s),
                            timeout_keep_alive=args.keep_alive_s, h11_max_incomplete_event_size=MAX_HEADER_BYTES)
    try:
        uvicorn.Server(config).run(sockets=[sock])
    except KeyboardInterrupt:   # uvicorn re-raises the signal it caught once it has shut down (drained, store closed)
        pass
    print("sixr serve: stopped", flush=True)
    return 0


#: the largest request head (request line and headers) ``sixr serve`` reads, bytes (h11's default)
MAX_HEADER_BYTES = 16 * 1024


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sixr", description="Task planning for 6R industrial arms (sixr-planner).")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    s = sub.add_parser("robots", help="list the robot library")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_robots)

    def robot_args(s):
        s.add_argument("robot", help="library name (see `sixr robots`) or path to a robot TOML file")
        s.add_argument("--tool-mm", type=float, default=None, metavar="L",
                       help="tool length along the flange z axis, mm (default: the robot file's)")
        s.add_argument("--json", action="store_true", help="machine-readable output")

    s = sub.add_parser("fk", help="forward kinematics: controller joints (deg) -> TCP pose")
    robot_args(s)
    s.add_argument("--joints-deg", type=float, nargs=6, required=True, metavar="Q")
    s.set_defaults(func=cmd_fk)

    s = sub.add_parser("ik", help="inverse kinematics: every in-limit solution of a TCP pose")
    robot_args(s)
    s.add_argument("--xyz-mm", type=float, nargs=3, required=True, metavar=("X", "Y", "Z"))
    g = s.add_mutually_exclusive_group(required=True)
    g.add_argument("--noa", type=float, nargs=9, metavar="V", help="n, o, a vectors (columns of R): nx ny nz ox oy oz ax ay az")
    g.add_argument("--rpy-deg", type=float, nargs=3, metavar=("ROLL", "PITCH", "YAW"), help="Z-Y-X: R = Rz(yaw) Ry(pitch) Rx(roll)")
    g.add_argument("--quat", type=float, nargs=4, metavar=("W", "X", "Y", "Z"), help="unit quaternion (w, x, y, z)")
    s.add_argument("--q-ref-deg", type=float, nargs=6, default=None, metavar="Q",
                   help="reference joints for free joints at singularities (default 0)")
    s.set_defaults(func=cmd_ik)

    s = sub.add_parser("robot", help="robot file tools: `sixr robot check FILE` (compare with the data sheet)")
    rsub = s.add_subparsers(dest="robot_command", required=True, metavar="SUBCOMMAND")
    s = rsub.add_parser(
        "check", help="home TCP, reach, joint ranges, solver class; compared with the data sheet's figures",
        description="Print a robot's home TCP pose, reach (wrist point from the J1 axis), workspace radius, "
                    "joint ranges and IK solver class, and compare them with the maker's figures given here "
                    "(else the file's [datasheet] table). Exit 0: all agree; 1: a figure differs (named); "
                    "2: bad input.")
    s.add_argument("robot", metavar="FILE_OR_NAME", help="robot TOML file or library name")
    s.add_argument("--home-tcp-mm", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
                   help="the data sheet's TCP at the file's [home] joints with its default tool, base frame, mm")
    s.add_argument("--tol-mm", type=float, default=1.0, help="home TCP tolerance per coordinate, mm (default 1)")
    s.add_argument("--reach-mm", type=float, default=None, metavar="R", help="the maker's reach, mm")
    s.add_argument("--reach-of", default="wrist", choices=("wrist", "flange"),
                   help="what the reach is measured to, from the J1 axis: the wrist point (default; KUKA point P, "
                        "ABB axis 5, Fanuc J5 axis) or the flange centre (Staubli 'between axis 1 and 6')")
    s.add_argument("--reach-tol-mm", type=float, default=None, metavar="T",
                   help="reach tolerance, mm (default: the larger of 5 mm and 1%% of --reach-mm)")
    s.add_argument("--joint-range", nargs=3, action="append", default=None, metavar=("J", "MIN", "MAX"),
                   help="a joint's range from the data sheet, deg (J: 1..6 or the joint's name); repeatable")
    s.add_argument("--joint-tol-deg", type=float, default=0.01, help="joint range tolerance, deg (default 0.01)")
    s.add_argument("--reach-only", action="store_true",
                   help="skip the workspace radius (flange/TCP maxima over four joints, ~1 s)")
    s.add_argument("--json", action="store_true", help="machine-readable output (the same numbers)")
    s.set_defaults(func=cmd_robot_check)

    s = sub.add_parser("select", help="choose the best configuration at every waypoint of a job")
    s.add_argument("job", help="job file (.toml or .json)")
    s.add_argument("--profile", default=None, help="weight profile (default: the job's, else 'paper')")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_select)

    s = sub.add_parser("plan", help="plan a job: NC program, trajectory (MCAP, CSV), plan.json, joint plot")
    s.add_argument("job", help="job file (.toml or .json)")
    s.add_argument("--out", default=None, metavar="DIR",
                   help="output folder, made if missing (default out/<job name, made safe as a folder name>)")
    s.add_argument("--dialect", default=registry.DEFAULT_DIALECT, choices=registry.DIALECTS,
                   help=f"NC dialect (default {registry.DEFAULT_DIALECT})")
    s.add_argument("--profile", default=None, help="weight profile (default: the job's, else 'paper')")
    s.add_argument("--mode", default=registry.DEFAULT_MODE, choices=registry.MODES,
                   help=f"time law (default {registry.DEFAULT_MODE}; fixed: the job's duration_s per waypoint)")
    s.add_argument("--blend", default=registry.DEFAULT_BLEND, choices=registry.BLENDS,
                   help="passing velocities of pl > 0 waypoints (ptp)")
    s.add_argument("--dt-ms", type=float, default=4.0, help="control period, ms, 0.1 to 100 (default 4)")
    s.add_argument("--return-home-fj", type=float, default=None, metavar="FJ",
                   help="end the program with a move back to the start configuration at this FJ")
    s.add_argument("--timing", default=registry.DEFAULT_PROGRAM_TIMING, choices=registry.PROGRAM_TIMINGS,
                   help="program timing: the feeds (default), or each move's planned duration where the "
                        "language can state it (RAPID \\T, Fanuc sec, URScript t=)")
    s.add_argument("-v", "--verbose", action="store_true", help="print the stages")
    s.set_defaults(func=cmd_plan)

    s = sub.add_parser("batch", help="plan many jobs in parallel (process pool or a Dask cluster)")
    s.add_argument("jobs", nargs="+", metavar="JOBS",
                   help="job files or folders of them (a file may hold [[jobs]] or a JSON list)")
    s.add_argument("--out", required=True, metavar="DIR",
                   help="output folder: one folder per job (its name made safe), summary.csv, summary.json")
    s.add_argument("--workers", type=int, default=None, help="processes (default one per core)")
    s.add_argument("--dask", default=None, metavar="ADDRESS",
                   help="run on a Dask scheduler, e.g. tcp://host:8786 (the files come back to this machine's --out)")
    s.add_argument("--sweep-profiles", default=None, metavar="A,B,C", help="plan every job under each profile")
    s.add_argument("--mode", default=registry.DEFAULT_MODE, choices=registry.MODES)
    s.add_argument("--dialect", default=registry.DEFAULT_DIALECT, choices=registry.DIALECTS)
    s.set_defaults(func=cmd_batch)

    s = sub.add_parser(
        "serve", help="run the HTTP service (FastAPI) on 127.0.0.1",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Run the HTTP service: the API under /v1, its docs at /docs, the browser page at /.",
        epilog="""security: the service has NO user authentication. By default it listens on 127.0.0.1 only,
  where any local user and program can use it. A non-loopback --host is refused unless
  --token TOKEN (a shared bearer token: every route but /v1/health then needs
  'Authorization: Bearer TOKEN'; open the page once as /?token=TOKEN, a cookie keeps it) or
  --insecure (anyone who can reach the address can plan, read and delete jobs). Over plain
  HTTP the token travels in clear: put a TLS proxy in front on an untrusted network. The Host
  header must be the bound address or a loopback name (DNS rebinding); --allow-host adds names.

backup: sixr serve --data DIR --backup OUT copies the job store (SQLite's online backup,
  safe while the service runs) to the new file OUT and exits; copy DIR/jobs/ (the artifact
  files) after it. To restore: stop the service, put OUT in place of DIR/jobs.sqlite.""")
    s.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1; see security below)")
    s.add_argument("--port", type=int, default=8000, help="port (default 8000; 0: a free one, printed)")
    s.add_argument("--data", default="sixr-data", metavar="DIR", help="job store and artifacts (default ./sixr-data)")
    s.add_argument("--workers", type=int, default=2, help="planning worker processes (default 2)")
    s.add_argument("--job-workers", type=int, default=None, metavar="N",
                   help="at most this many workers run asynchronous jobs at once, so synchronous plans never wait "
                        "for a job to end (default --workers - 1, at least 1)")
    s.add_argument("--queue-limit", type=int, default=32, metavar="N",
                   help="requests waiting for a worker, per lane (synchronous plans, jobs), before 503 (default 32)")
    s.add_argument("--plan-timeout-s", type=float, default=60.0, metavar="S",
                   help="a synchronous plan's deadline from its arrival: 504 and its worker stopped (default 60)")
    s.add_argument("--job-timeout-s", type=float, default=600.0, metavar="S",
                   help="an asynchronous job's deadline once a worker has it: failed and its worker stopped (default 600)")
    s.add_argument("--token", default=None, metavar="TOKEN",
                   help="require this bearer token on every route but /v1/health (default: $SIXR_TOKEN, else none)")
    s.add_argument("--insecure", action="store_true", help="allow a non-loopback --host without a token")
    s.add_argument("--allow-host", action="append", default=[], metavar="NAME",
                   help="also accept this Host name (a DNS name of this machine), with the port; repeatable")
    s.add_argument("--keep-days", type=float, default=30.0, metavar="DAYS",
                   help="delete finished jobs and their files this long after they finished, checked at start "
                        "and hourly (default 30; 0: keep every job)")
    s.add_argument("--backup", default=None, metavar="OUT", help="copy the job store of --data to the new file OUT and exit")
    s.add_argument("--header-timeout-s", type=float, default=10.0, metavar="S",
                   help="a request's headers must arrive within this, else 408 and the connection closes (default 10)")
    s.add_argument("--body-timeout-s", type=float, default=30.0, metavar="S",
                   help="a request's body must arrive within this of its headers, else 408 (default 30)")
    s.add_argument("--keep-alive-s", type=float, default=5.0, metavar="S",
                   help="an idle kept-alive connection is closed after this (uvicorn's timeout_keep_alive, default 5)")
    s.set_defaults(func=cmd_serve)

    s = sub.add_parser("compare-weights", help="plan a job under several weight profiles and compare")
    s.add_argument("job", help="job file (.toml or .json)")
    s.add_argument("--profiles", default=None, metavar="PROFILES",
                   help="comma-separated profile names (default: every built-in one, then the job's own "
                        "[weights.NAME])")
    s.add_argument("--csv", default=None, metavar="F", help="write the table as CSV")
    s.add_argument("--plot", default=None, metavar="F.png", help="plot the joint paths per profile")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_compare)
    return p


#: set to ``1``, keeps pydantic's plugins on in a ``sixr`` command (module docstring)
KEEP_PYDANTIC_PLUGINS = "SIXR_PYDANTIC_PLUGINS"


def _pydantic_plugins_off() -> None:
    """``PYDANTIC_DISABLE_PLUGINS = __all__`` unless the user set it or asked to keep the plugins
    (:data:`KEEP_PYDANTIC_PLUGINS`); pydantic reads it whenever it builds a validator."""
    if os.environ.get(KEEP_PYDANTIC_PLUGINS) != "1":
        os.environ.setdefault("PYDANTIC_DISABLE_PLUGINS", "__all__")


def main(argv: list[str] | None = None) -> int:
    _pydantic_plugins_off()
    args = build_parser().parse_args(argv)
    for name in ("joints_deg", "xyz_mm", "noa", "rpy_deg", "quat", "q_ref_deg", "home_tcp_mm"):
        vals = getattr(args, name, None)
        if vals is not None and not all(math.isfinite(v) for v in vals):
            print(f"sixr: error: --{name.replace('_', '-')}: expected finite numbers, got {vals}", file=sys.stderr)
            return 2
    try:
        return int(args.func(args))
    except Exception as exc:
        # imported here, not before the command: `sixr --help` imports no kinematics, and
        # `sixr plan` starts its plot worker before numpy and the kinematics are imported
        from .errors import UserError
        if not isinstance(exc, UserError):
            raise
        # the input's fault (job, robot file, kinematics argument, plan, program)
        print(f"sixr: error: {exc}", file=sys.stderr)
        return 2


def entry() -> int:
    """The ``sixr`` process: :func:`main` on the command line, then :func:`gc.freeze` of every
    object left, as the process is about to exit. The interpreter's shutdown otherwise runs the
    cyclic collector over all of them (the imports' classes, pydantic's validators, numpy's
    modules) while it clears the modules: 60-150 ms of a cold ``sixr plan`` of the paper job
    after its last output (measured, this machine: the whole command 0.40-0.46 s against
    0.47-0.59 s over three alternating rounds; 0.496 against 0.565 s, best of 12 alternating).
    Objects outside reference cycles are still freed as before; cycles are left to the
    process's exit, which loses nothing: every output is closed and
    renamed before :func:`main` returns, and the interpreter flushes stdout and stderr itself.
    In-process callers use :func:`main`, which leaves the collector on or off as it found it."""
    import gc
    code = main()
    gc.freeze()
    return code


if __name__ == "__main__":
    sys.exit(entry())
