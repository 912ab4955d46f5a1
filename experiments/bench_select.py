"""Benchmark of the branch selection DP (:func:`planner.selection.select.select`): wall time and peak memory
on synthetic ladders, against baselines solving the same graph in the same run.

Ladders are built directly as ``Candidates`` (random joints inside the limits, random IK branch
ids, singularity measures uniform in (0.05, 1); seeded), so only the DP is measured, not IK.

Baselines:

* ``py``: a plain-Python Viterbi (lists and floats, no numpy in the inner loop) with its own
  implementation of the cost terms, run on the first ``--py-waypoints`` rungs of the same ladder;
  its time per edge is **extrapolated** to the full ladder (marked ``~``). Its optimum is
  checked against ``select`` on that prefix.
* ``dijkstra``: ``scipy.sparse.csgraph.dijkstra`` from the start node over the same layered graph
  as a CSR matrix (node costs folded into the incoming edges; edge weights from the
  :mod:`planner.selection.costs` terms), on the sizes whose edge count is at most ``--max-graph-edges``.
  ``build`` is the time to fill the CSR arrays, ``solve`` the dijkstra call; the ratio uses solve.
  Its optimum is checked against ``select`` on the full ladder.

``select`` time is the best of 3 calls (the whole call, including the walk back and the
summary), ``first s`` the first call on a fresh ladder (the first row's is the first call in the
process: nothing warmed up); peak memory is the tracemalloc peak of one more call; ``bp MB`` is
the back-pointer memory, W*K bytes (uint8; uint16 above 256 candidates). Absolute times drift here by up to 2x; the ratios against the
same-run baselines are the figures to compare.

Large rung pair (issue 14): one move between two rungs of ``--pair-k`` candidates (default
:data:`planner.selection.candidates.MAX_CANDIDATES`, the most a waypoint may have; 1,500 with
``--quick``), time (best of 3) and tracemalloc peak of ``select`` computing each move in blocks of
:data:`planner.selection.select.EDGE_BLOCK` entries against the same call with the whole matrices
at once (``block`` above any move: the computation before issue 14), as ratios; the two must
choose the same indices with the same cost.

Optional ``--descartes PATH``: a local descartes_light ladder benchmark executable (none ships
with this repository, and none exists on the machine this was written on: the option is untested
against a real one), run as ``PATH LADDER W K`` on each row's ladder with the uniform profile and
timed in the same run (best of 3, wall time of the whole process); the file format and the
``cost=`` line it must print are in :func:`descartes_time`. Without it those columns show ``-``.

Run: ``python experiments/bench_select.py [--quick] [--pair-k K] [--descartes PATH]``. ``--quick`` uses small sizes (the test
suite runs it). ``--rows 10000x64 --profiles uniform --no-baselines`` times only ``select`` on the chosen ladders
(wall and process time, the cost and a digest of the indices), which runs on an older tree of the code too: to
compare two trees in one session, run it with ``PYTHONPATH`` set to each in turn (the script of this tree).
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import platform
import sys
import time
import tracemalloc

import numpy as np

import robots
from kinematics.labels import BRANCH_LABELS
from planner.selection.candidates import MAX_CANDIDATES, Candidates, Rung
from planner.selection.costs import EDGE_TERMS, NODE_TERMS, Side
from planner.selection.select import EDGE_BLOCK, make_context, select, start_side
from planner.selection.weights import get_profile

FULL_ROWS = [(1_000, 50), (10_000, 64), (100_000, 16)]   # the issue-17 rows: 10k x 64 and 100k x 16
QUICK_ROWS = [(200, 16), (300, 50)]
PROFILES = ["uniform", "singularity-averse"]
TARGET = (10_000, 64, 0.2)          # waypoints, candidates, seconds (the target)
DESCARTES = (10.4, 1_200, 151_200)  # s, points, joint solutions (descartes PR #155)
REL_TOL = 1e-9
WHOLE = 1 << 62                     # a block larger than any move: each move's matrices whole


# ----------------------------------------------------------------------------- ladders
def make_ladder(robot, W: int, K: int, rng) -> Candidates:
    lo, hi = np.asarray(robot.lower), np.asarray(robot.upper)
    q = rng.uniform(lo, hi, (W, K, 6))
    branch = rng.integers(0, 8, (W, K))
    meas = rng.uniform(0.05, 1.0, (4, W, K))
    zeros = np.zeros(K, dtype=int)
    T = np.zeros((1, 4, 4))
    rungs = [Rung(q=q[i], branch=branch[i], sample=zeros, sin_theta5=meas[0, i], shoulder_m=meas[1, i],
                  elbow=meas[2, i], limit_margin=meas[3, i], T_base_tcp=T) for i in range(W)]
    out = Candidates(rungs=rungs)
    # the rungs are consecutive slices of whole arrays, as Candidates.build leaves them: its
    # ``flat`` is those arrays (the DP reads its batches and the path from them, as in a plan)
    out.__dict__["flat"] = {"q": q.reshape(W * K, 6), "branch": branch.reshape(-1), "sin_theta5": meas[0].reshape(-1),
                            "shoulder_m": meas[1].reshape(-1), "elbow": meas[2].reshape(-1),
                            "limit_margin": meas[3].reshape(-1), "offsets": np.arange(0, W * K + 1, K)}
    return out


def n_edges(W: int, K: int) -> int:
    return K + (W - 1) * K * K


def best_of(fn, reps: int) -> tuple[float, object]:
    best, out = math.inf, None
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def peak_mb(fn) -> float:
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1] / 1e6
    finally:
        tracemalloc.stop()


# ----------------------------------------------------------------------------- plain-Python Viterbi
def _check_supported(p):
    if p.time > 0 or p.max_step_deg is not None:
        raise SystemExit(f"plain-Python baseline: profile {p.name!r} uses terms it does not implement (time, max_step)")


def py_viterbi(ctx, start: Side, rungs: list[Rung]) -> float:
    """Optimum cost by a plain-Python Viterbi; its own implementation of the profile's terms.

    Inputs are converted to lists first (not timed by the caller); the inner loop is pure Python.
    """
    p = ctx.profile
    _check_supported(p)
    pi = math.pi
    w0, w1, w2, w3, w4, w5 = (p.motion * w for w in p.joint_weights)
    off, sgn = ctx.theta5_offset, ctx.theta5_sign
    sh, el, wr = ([getattr(lab, part) for lab in BRANCH_LABELS] for part in ("shoulder", "elbow", "wrist"))
    cc_table = [[p.config_change * ((sh[a] != sh[b]) + (el[a] != el[b]) + (wr[a] != wr[b])) for b in range(8)]
                for a in range(8)]
    use_cross, use_cc = p.wrist_cross > 0, p.config_change > 0

    def hinge(x, thr):
        v = 1.0 - x / thr
        return v * v if v > 0.0 else 0.0

    thr_w = math.sin(math.radians(p.wrist_threshold_deg))
    thr_s = p.shoulder_threshold_mm / 1000.0
    thr_e = p.elbow_threshold
    thr_l = math.radians(p.limit_threshold_deg)

    def side_lists(s):
        q = s.q.tolist()
        node = []
        for i in range(len(q)):
            c = 0.0
            if p.wrist > 0:
                c += p.wrist * hinge(float(s.sin_theta5[i]), thr_w)
            if p.shoulder > 0:
                c += p.shoulder * hinge(float(s.shoulder_m[i]), thr_s)
            if p.elbow > 0:
                c += p.elbow * hinge(float(s.elbow[i]), thr_e)
            if p.limit > 0:
                c += p.limit * hinge(float(s.limit_margin[i]), thr_l)
            node.append(c)
        t5 = [off + sgn * qi[4] for qi in q]
        return q, node, t5, [int(b) for b in s.branch]

    data = [side_lists(start)] + [side_lists(r) for r in rungs]
    return _py_dp(data, (w0, w1, w2, w3, w4, w5), cc_table, use_cross, p.wrist_cross, use_cc, pi)


def _py_dp(data, w, cc_table, use_cross, wcross, use_cc, pi):
    w0, w1, w2, w3, w4, w5 = w
    floor = math.floor
    inf = math.inf
    prev_q, _, prev_t5, prev_br = data[0]
    acc = [0.0]
    back = []
    for q, node, t5, br in data[1:]:
        new_acc, bp = [], []
        for b in range(len(q)):
            b0, b1, b2, b3, b4, b5 = q[b]
            tb, bb = t5[b], br[b]
            best, arg = inf, -1
            for a in range(len(prev_q)):
                qa = prev_q[a]
                c = (w0 * abs(b0 - qa[0]) + w1 * abs(b1 - qa[1]) + w2 * abs(b2 - qa[2])
                     + w3 * abs(b3 - qa[3]) + w4 * abs(b4 - qa[4]) + w5 * abs(b5 - qa[5]))
                if use_cross:
                    ta = prev_t5[a]
                    lo, hi = (ta, tb) if ta < tb else (tb, ta)
                    if (floor(lo / pi) + 1.0) * pi < hi:
                        c += wcross
                if use_cc:
                    c += cc_table[prev_br[a]][bb]
                c += acc[a]
                if c < best:
                    best, arg = c, a
            new_acc.append(best + node[b])
            bp.append(arg)
        back.append(bp)
        acc, prev_q, prev_t5, prev_br = new_acc, q, t5, br
    return min(acc)


# ----------------------------------------------------------------------------- dijkstra over the same graph
def _side(r: Rung) -> Side:
    return Side(q=r.q, branch=r.branch, sin_theta5=r.sin_theta5, shoulder_m=r.shoulder_m, elbow=r.elbow,
                limit_margin=r.limit_margin)


def build_csr(ctx, start: Side, rungs: list[Rung]):
    """The layered graph as CSR arrays. Node 0 is the start; candidate b of rung i is 1 + i*K + b.
    Edge (a -> b) into rung i weighs E_i(a, b) + N_i(b)."""
    p = ctx.profile
    nodes = [f for _, f, on in NODE_TERMS if on(p)]
    edges = [f for _, f, on in EDGE_TERMS if on(p)]
    W, K = len(rungs), len(rungs[0])
    E = n_edges(W, K)
    data = np.empty(E)
    prev = start
    pos = 0
    for i, r in enumerate(rungs):
        s = _side(r)
        c = np.zeros((K, len(prev.q)))          # edge terms are (to, from)
        for f in edges:
            c = c + f(ctx, prev, s, i)
        nc = np.zeros(K)
        for f in nodes:
            nc = nc + f(ctx, s)
        c += nc[:, None]
        data[pos:pos + c.size] = c.T.ravel()    # CSR rows are the "from" nodes
        pos += c.size
        prev = s
    cols = np.arange(K, dtype=np.int32)
    idx_start = 1 + cols
    idx_rest = (1 + K * np.arange(1, W, dtype=np.int32)[:, None, None] + np.zeros((1, K, 1), dtype=np.int32)
                + cols[None, None, :]).ravel()
    indices = np.concatenate([idx_start, idx_rest])
    N = 1 + W * K
    out_deg = np.zeros(N, dtype=np.int64)
    out_deg[0] = K
    out_deg[1:1 + (W - 1) * K] = K
    indptr = np.concatenate([[0], np.cumsum(out_deg)]).astype(np.int64)
    return data, indices, indptr, N


def dijkstra_cost(data, indices, indptr, N, W, K) -> float:
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra
    G = csr_matrix((data, indices, indptr), shape=(N, N))
    dist = dijkstra(G, directed=True, indices=0)
    return float(dist[1 + (W - 1) * K:].min())


# ----------------------------------------------------------------------------- one large rung pair
def rung_pair(robot, K: int, q_start, rng) -> bool:
    """Blocks against whole matrices on one K x K move (see the module docstring)."""
    cands = make_ladder(robot, 2, K, rng)
    fj = np.full(2, 100.0)
    print(f"\nlarge rung pair: start -> {K} -> {K} candidates ({K * K:,} entries in the second move); "
          f"blocks of {EDGE_BLOCK:,} entries vs the whole matrices (before issue 14), same run")
    hdr = f"{'profile':<18} {'whole s':>8} {'blocks s':>8} {'time ratio':>10} {'whole MB':>9} {'blocks MB':>9} {'mem ratio':>9}  same path"
    print(hdr)
    print("-" * len(hdr))
    good = True
    for pname in PROFILES:
        p = get_profile(pname)
        runs = {}
        for block in (WHOLE, EDGE_BLOCK):
            call = functools.partial(select, robot, cands, p, q_start, fj, block=block)
            t, sel = best_of(call, 3)
            runs[block] = (t, peak_mb(call), sel)
        (tw, mw, sw), (tb, mb, sb) = runs[WHOLE], runs[EDGE_BLOCK]
        same = bool(np.array_equal(sw.index, sb.index) and sw.cost == sb.cost)
        good &= same
        print(f"{pname:<18} {tw:>8.3f} {tb:>8.3f} {tb / tw:>9.2f}x {mw:>9.1f} {mb:>9.1f} {mb / mw:>8.3f}x  "
              f"{'yes' if same else 'NO'}")
    return good


# ----------------------------------------------------------------------------- descartes_light (optional)
def descartes_time(path: str, cands: Candidates, q_start, p, reps: int) -> tuple[float, float | None]:
    """Best-of-``reps`` wall time of ``PATH LADDER W K`` on the same ladder, and the cost it prints.

    The ladder file is little-endian float64: the 6 joint weights (``motion * joint_weights``),
    the start joints (6), then the W x K x 6 candidate joints, rung by rung (rad). The program
    solves the weighted-L1 ladder (the uniform profile: motion only) and prints a line
    ``cost=<float>``; its wall time includes its start and reading the file.
    """
    import subprocess
    import tempfile
    W, K = len(cands.rungs), len(cands.rungs[0].q)
    w = p.motion * np.asarray(p.joint_weights, dtype="<f8")
    with tempfile.NamedTemporaryFile(suffix=".ladder", delete=False) as fh:
        fh.write(w.tobytes())
        fh.write(np.asarray(q_start, dtype="<f8").tobytes())
        for r in cands.rungs:
            fh.write(np.ascontiguousarray(r.q, dtype="<f8").tobytes())
        name = fh.name
    best, cost = math.inf, None
    try:
        for _ in range(reps):
            t0 = time.perf_counter()
            out = subprocess.run([path, name, str(W), str(K)], capture_output=True, text=True, check=True).stdout
            best = min(best, time.perf_counter() - t0)
            for line in out.splitlines():
                if line.startswith("cost="):
                    cost = float(line.split("=", 1)[1])
    finally:
        os.unlink(name)
    return best, cost


# ----------------------------------------------------------------------------- select only
def select_only(robot, rows, profiles, reps: int = 5) -> int:
    """``--no-baselines``: each row's select time, best of ``reps`` (wall and process time), the
    cost and a digest of the chosen indices (two trees must print the same), on the same seeded
    ladders as the full run. Only modules of this tree are imported (no scipy)."""
    import hashlib
    rng = np.random.default_rng(0)
    q_start = rng.uniform(robot.lower, robot.upper)
    print(f"select only, best of {reps}; robot {robot.name}; numpy {np.__version__}")
    print(f"{'waypoints':>9} {'K':>3} {'profile':<18} {'wall s':>8} {'cpu s':>8} {'cost':>22}  indices")
    for W, K in rows:
        cands = make_ladder(robot, W, K, rng)
        fj = np.full(W, 100.0)
        for pname in profiles:
            p = get_profile(pname)
            wall = cpu = math.inf
            sel = None
            for _ in range(reps):
                t0, c0 = time.perf_counter(), time.process_time()
                sel = select(robot, cands, p, q_start, fj)
                wall, cpu = min(wall, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
            assert sel is not None and sel.status == "ok", sel
            digest = hashlib.sha1(np.asarray(sel.index, dtype=np.int64).tobytes()).hexdigest()[:12]
            print(f"{W:>9} {K:>3} {pname:<18} {wall:>8.3f} {cpu:>8.3f} {sel.cost!r:>22}  {digest}", flush=True)
    return 0


# ----------------------------------------------------------------------------- main
def rel_err(a: float, b: float) -> float:
    return abs(a - b) / max(abs(a), abs(b), 1e-300)


def fmt_s(t: float) -> str:
    return f"{t:.3g}" if t < 100 else f"{t:.0f}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small sizes, for the test suite")
    ap.add_argument("--robot", default="lai6r")
    ap.add_argument("--py-waypoints", type=int, default=None,
                    help="rungs the plain-Python baseline runs (default 200; 20 with --quick)")
    ap.add_argument("--max-graph-edges", type=float, default=50e6,
                    help="largest graph (edges) the dijkstra baseline builds (default 5e7, ~0.6 GB)")
    ap.add_argument("--descartes", metavar="PATH", default=None,
                    help="a local descartes_light ladder benchmark executable, timed on the same ladders "
                         "(uniform profile; see the module docstring for its interface); skipped when not given")
    ap.add_argument("--pair-k", type=int, default=None,
                    help=f"candidates per rung of the large rung pair (default {MAX_CANDIDATES}; 1500 with --quick)")
    ap.add_argument("--rows", default=None, metavar="WxK,...",
                    help="only these ladders, e.g. 10000x64,100000x16 (default: the issue-17 rows; the --quick ones with --quick)")
    ap.add_argument("--profiles", default=None, metavar="NAME,...",
                    help=f"only these weight profiles (default: {','.join(PROFILES)})")
    ap.add_argument("--no-baselines", action="store_true",
                    help="time select only (no plain-Python, dijkstra or large-pair runs): for comparing two trees of "
                         "the code in one session, each with its own PYTHONPATH")
    ap.add_argument("--kernels", action="store_true",
                    help="with --no-baselines: also the rows of the compiled kernels against the numpy path (the full "
                         "run always prints them)")
    args = ap.parse_args(argv)
    robot = robots.load(args.robot)
    rows = QUICK_ROWS if args.quick else FULL_ROWS
    if args.rows:
        rows = [tuple(int(x) for x in r.lower().split("x")) for r in args.rows.split(",")]
    profiles = args.profiles.split(",") if args.profiles else PROFILES
    if args.no_baselines:
        rc = select_only(robot, rows, profiles)
        if args.kernels:
            kernel_rows(robot, rows, profiles, 3)
        return rc
    W_py = args.py_waypoints or (20 if args.quick else 200)
    reps = 3
    try:
        import scipy
        import scipy.sparse.csgraph  # imported here, not inside the first timed call
        have_scipy = True
    except ImportError:  # pragma: no cover
        have_scipy = False

    print(f"machine: {platform.machine()} {platform.processor() or ''}".rstrip() + f", {os.cpu_count()} cores, "
          f"{platform.python_implementation()} {platform.python_version()}, numpy {np.__version__}"
          + (f", scipy {scipy.__version__}" if have_scipy else ", scipy missing (no dijkstra baseline)")
          + f"; robot {robot.name}")
    print(f"select: best of {reps}; py baseline: plain-Python Viterbi on the first {W_py} rungs, time per edge "
          f"extrapolated to the full ladder (~); dijkstra: scipy csgraph on graphs up to "
          f"{args.max_graph_edges:.3g} edges")

    rng = np.random.default_rng(0)
    q_start = rng.uniform(robot.lower, robot.upper)
    results = []
    skipped = []
    checks = []
    for W, K in rows:
        cands = make_ladder(robot, W, K, rng)
        fj = np.full(W, 100.0)
        E = n_edges(W, K)
        for pname in profiles:
            p = get_profile(pname)
            ctx = make_context(robot, p, fj)
            start = start_side(robot, q_start)
            call = functools.partial(select, robot, cands, p, q_start, fj)
            t_first, _ = best_of(call, 1)    # the first call on this ladder (on the first row: in the process)
            t_sel, sel = best_of(call, reps)
            assert sel.status == "ok", sel.status
            mem = peak_mb(call)

            # plain-Python Viterbi on a prefix, checked against select on the same prefix
            wp = min(W_py, W)
            pre = Candidates(rungs=cands.rungs[:wp])
            t_py_pre, c_py = best_of(functools.partial(py_viterbi, ctx, start, pre.rungs), 1)
            c_sel_pre = select(robot, pre, p, q_start, fj[:wp]).cost
            e_py = rel_err(c_py, c_sel_pre)
            checks.append((W, K, pname, f"py ({wp} rungs)", c_py, c_sel_pre, e_py))
            t_py = t_py_pre / n_edges(wp, K) * E

            # dijkstra on the full graph when it fits
            t_build = t_dij = math.nan
            if not have_scipy:
                pass
            elif E <= args.max_graph_edges:
                t0 = time.perf_counter()
                data, indices, indptr, N = build_csr(ctx, start, cands.rungs)
                t_build = time.perf_counter() - t0
                if not (data > 0).all():   # csgraph may drop explicit zeros: do not trust it then
                    skipped.append(f"dijkstra {W} x {K} {pname}: a zero-weight edge (csgraph may drop it); skipped")
                else:
                    t_dij, c_dij = best_of(functools.partial(dijkstra_cost, data, indices, indptr, N, W, K), 1)
                    checks.append((W, K, pname, "dijkstra (full)", c_dij, sel.cost, rel_err(c_dij, sel.cost)))
                del data, indices, indptr
            else:
                skipped.append(f"dijkstra {W} x {K} {pname}: {E:.3g} edges > --max-graph-edges "
                               f"{args.max_graph_edges:.3g} (CSR ~{E * 12 / 1e9:.1f} GB); not run")
            t_desc = math.nan
            if args.descartes and pname == "uniform":
                t_desc, c_desc = descartes_time(args.descartes, cands, q_start, p, reps)
                if c_desc is not None:
                    checks.append((W, K, pname, "descartes", c_desc, sel.cost, rel_err(c_desc, sel.cost)))
            elif not args.descartes and pname == "uniform":
                skipped.append(f"descartes {W} x {K}: no --descartes PATH given; not run")
            results.append((W, K, pname, t_sel, t_sel / W * 1e6, t_sel / E * 1e9, mem, W * K * (1 if K <= 256 else 2) / 1e6,
                            t_py, t_build, t_dij, t_first, t_desc))

    print()
    hdr = (f"{'waypoints':>9} {'K':>3} {'profile':<18} {'select s':>9} {'us/rung':>8} {'ns/edge':>8} {'peak MB':>8}"
           f" {'bp MB':>6} {'py s':>8} {'py/select':>10} {'build s':>8} {'dijkstra s':>10} {'dij/select':>10}"
           f" {'(b+d)/select':>12} {'first s':>8} {'first/later':>11} {'descartes s':>11} {'desc/select':>11}")
    print(hdr)
    print("-" * len(hdr))
    for W, K, pname, t_sel, us, ns, mem, bp, t_py, t_build, t_dij, t_first, t_desc in results:
        dij = "-" if math.isnan(t_dij) else fmt_s(t_dij)
        bld = "-" if math.isnan(t_build) else fmt_s(t_build)
        rdij = "-" if math.isnan(t_dij) else f"{t_dij / t_sel:.2f}x"
        rbd = "-" if math.isnan(t_dij) else f"{(t_build + t_dij) / t_sel:.2f}x"
        print(f"{W:>9} {K:>3} {pname:<18} {t_sel:>9.3g} {us:>8.1f} {ns:>8.1f} {mem:>8.1f} {bp:>6.1f}"
              f" {'~' + fmt_s(t_py):>8} {'~' + f'{t_py / t_sel:.0f}x':>10} {bld:>8} {dij:>10} {rdij:>10} {rbd:>12}"
              f" {t_first:>8.3g} {t_first / t_sel:>10.2f}x"
              + (f" {'-':>11} {'-':>11}" if math.isnan(t_desc) else f" {t_desc:>11.3g} {t_desc / t_sel:>10.2f}x"))
    print("(~ = extrapolated from the plain-Python run on the prefix; dij/select = dijkstra solve only, "
          "(b+d)/select = building the CSR edge weights plus the solve; first s = the first select call on the "
          "ladder, the first row's being the first in the process, first/later = against the best of the later "
          f"calls; bp MB = the back-pointers, uint8 (uint16 above 256 candidates); descartes = --descartes PATH, "
          f"best of {reps} runs, wall time of the whole process)")
    for s in skipped:
        print("skipped: " + s)

    print("\noptimum check (baseline cost vs select cost, relative, tolerance 1e-9):")
    ok = True
    for W, K, pname, what, cb, cs, e in checks:
        good = e <= REL_TOL
        ok &= good
        print(f"  {W:>7} x {K:<3} {pname:<18} {what:<17} {cb:.12g} vs {cs:.12g}  rel {e:.1e}  "
              f"{'ok' if good else 'MISMATCH'}")

    ok &= rung_pair(robot, args.pair_k or (1500 if args.quick else MAX_CANDIDATES), q_start, rng)

    Wt, Kt, lim = TARGET
    hit = [r for r in results if r[0] == Wt and r[1] == Kt]
    print()
    if hit:
        for r in hit:
            print(f"target {Wt:,} x {Kt} under {lim} s, {r[2]}: {r[3]:.3f} s -> {'MET' if r[3] < lim else 'NOT MET'}")
    else:
        print(f"target {Wt:,} x {Kt} under {lim} s: not run (--quick)")
    td, pd, sd = DESCARTES
    kd = sd / pd
    ed = n_edges(pd, round(kd))
    print(f"for scale (other machine, other run): Descartes {td} s for {pd:,} points x {kd:.0f} solutions "
          f"(~{ed:.3g} edges, {td / ed * 1e9:.0f} ns/edge)")
    kernel_rows(robot, rows, profiles, reps)
    return 0 if ok else 1


def kernel_rows(robot, rows, profiles, reps: int) -> None:
    """select with the compiled kernels (``kinematics.accel``: the min-plus step and the pairwise
    distances) against the numpy path in this run, alternating, on the same seeded ladders; the
    first call of each (the kernels loaded by ``enable()`` before it) and the answers compared
    (indices, cost and breakdown bit for bit). Skipped without numba."""
    from kinematics import accel
    if not accel.installed():
        print("\ncompiled kernels: skipped (numba is not installed: pip install 'sixr-planner[fast]')")
        return
    was = accel.active()
    t0 = time.perf_counter()
    accel.enable()
    t_enable = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    q_start = rng.uniform(robot.lower, robot.upper)
    print(f"\ncompiled kernels (kinematics.accel, numba; enable() {t_enable:.2f} s in this process), select best of "
          f"{reps} x 2 rounds, alternating:")
    print(f"{'waypoints':>9} {'K':>3} {'profile':<18} {'numpy s':>8} {'kernels s':>9} {'kernels/numpy':>13} "
          f"{'first s':>8} {'first/later':>11}  same answer")
    for W, K in rows:
        cands = make_ladder(robot, W, K, rng)
        fj = np.full(W, 100.0)
        for pname in profiles:
            p = get_profile(pname)
            call = functools.partial(select, robot, cands, p, q_start, fj)
            best: dict = {}
            sel: dict = {}
            first = math.nan
            for _ in range(2):
                for on in (False, True):
                    (accel.enable if on else accel.disable)()
                    if on and math.isnan(first):
                        first, _ = best_of(call, 1)
                    t, sel[on] = best_of(call, reps)
                    best[on] = min(best.get(on, math.inf), t)
            a, b = sel[False], sel[True]
            same = (np.array_equal(a.index, b.index) and a.cost == b.cost and a.breakdown == b.breakdown)
            print(f"{W:>9} {K:>3} {pname:<18} {best[False]:>8.3f} {best[True]:>9.3f} {best[True] / best[False]:>12.2f}x "
                  f"{first:>8.3f} {first / best[True]:>10.2f}x  {'yes' if same else 'NO'}", flush=True)
    (accel.enable if was else accel.disable)()


if __name__ == "__main__":
    sys.exit(main())
