"""Batched forward kinematics over a frozen :class:`~kinematics.chain.Chain`.

Implements paper eq. (1)-(4): ``T_base_tcp = T_base_0 A_1(theta_1) ... A_6(theta_6) T_flange_tcp``
with ``theta = theta_offset + M q``. Instead of 4x4 matrix products the frame axes are
propagated directly, batch-last (each axis a (3, n) array, so every numpy loop runs over the
poses): for ``A = Trans(0,0,b) Rz(theta) Trans(a,0,0) Rx(alpha)`` applied to a
frame with axes ``x, y, z`` and origin ``p``,

.. math::
    x' = c x + s y,\\quad y' = \\cos\\alpha (-s x + c y) + \\sin\\alpha\\, z,\\quad
    z' = -\\sin\\alpha (-s x + c y) + \\cos\\alpha\\, z,\\quad p' = p + b z + a x'

which is elementwise over the batch (no per-pose matmul). :func:`fk_single` is the same
recursion in plain floats for one joint vector (numpy costs more than the arithmetic on six
numbers), and :func:`fk_check` the FK guard of ``kinematics.ik(..., check=True)``.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Literal, overload

import numpy as np

from .chain import Chain
from .codegen import by_value, compiled, lit
from .tolerances import CHECK_POS_TOL_M, CHECK_ROT_TOL_RAD, TWIST_SNAP_TOL
from .transforms import as_float_array


def chain_of(robot) -> Chain:
    """Accept a :class:`Chain` or anything with a ``.chain`` (a ``robots.RobotSpec``)."""
    chain = getattr(robot, "chain", robot)
    if not isinstance(chain, Chain):
        raise TypeError(f"robot: expected a robots.RobotSpec or kinematics.Chain, got {type(robot).__name__}")
    return chain


def _clean(v: float) -> float:
    """cos/sin of a twist: snap round-off of exact multiples of 90 deg to 0 / +-1."""
    return float(np.round(v)) if abs(v - np.round(v)) < TWIST_SNAP_TOL else float(v)


#: Poses per chunk of the batched FK (cache-sized temporaries).
CHUNK = 8192


#: A frame, batch-last: its x, y, z axes and origin p, each (3, n).
_Axes = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


@overload
def _propagate(chain: Chain, thetaT: np.ndarray, want_frames: Literal[True]
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[_Axes]]: ...
@overload
def _propagate(chain: Chain, thetaT: np.ndarray, want_frames: Literal[False]
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, None]: ...
def _propagate(chain: Chain, thetaT: np.ndarray, want_frames: bool
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[_Axes] | None]:
    """Frame axes after each row, batch-last: ``thetaT`` (6, n) -> x, y, z, p each (3, n)."""
    T0 = chain.T_base_0
    x, y, z, p = (T0[:3, k:k + 1] for k in range(4))
    frames: list[_Axes] | None = [(x, y, z, p)] if want_frames else None
    c_all, s_all = np.cos(thetaT), np.sin(thetaT)
    consts = scalar_constants(chain)          # the twists' cos/sin, cleaned once per chain
    for i in range(6):
        x, y, z, p = _step(consts, i, x, y, z, p, c_all[i], s_all[i])
        if want_frames:
            frames.append((x, y, z, p))  # type: ignore[union-attr]  # a list exactly when want_frames: mypy cannot tie the two
    return x, y, z, p, frames


def _step(consts: tuple, i: int, x, y, z, p, c, s) -> _Axes:
    """The frame after D-H row ``i`` (the module docstring's recursion) with ``c, s`` the cosine
    and sine of its angle, anything that broadcasts against the axes (3, ...)."""
    b, a, ca, sa = consts[1][i], consts[3][i], consts[4][i], consts[5][i]
    if b:
        p = p + b * z
    xn = c * x + s * y
    yr = c * y - s * x
    if ca == 0.0:
        yn, zn = sa * z, -sa * yr
    elif sa == 0.0:
        yn, zn = ca * yr, ca * z
    else:
        yn, zn = ca * yr + sa * z, ca * z - sa * yr
    if a:
        p = p + a * xn
    return xn, yn, zn, p


def _times(x: np.ndarray, y: np.ndarray, z: np.ndarray, p: np.ndarray, T: np.ndarray) -> _Axes:
    """Axes and origin of ``frame @ T`` for a constant 4x4 ``T``, batch-last."""
    def comb(k):
        acc = None
        for axis, coef in ((x, T[0, k]), (y, T[1, k]), (z, T[2, k])):
            if coef:
                term = axis * coef if coef != 1.0 else axis
                acc = term if acc is None else acc + term
        return np.zeros_like(x) if acc is None else acc
    cols = [comb(k) for k in range(3)]
    t = comb(3)
    return cols[0], cols[1], cols[2], p + t


def _write(out, x, y, z, p) -> None:
    """Batch-last axes (3, n) into ``out`` (n, 4, 4)."""
    out[:, :3, 0], out[:, :3, 1], out[:, :3, 2], out[:, :3, 3] = x.T, y.T, z.T, p.T
    out[:, 3, :3] = 0.0
    out[:, 3, 3] = 1.0


def _fk_batch(chain: Chain, q: np.ndarray, tool: bool) -> np.ndarray:
    shape = q.shape[:-1]
    qf = q.reshape(-1, 6)
    n = qf.shape[0]
    out = np.empty((n, 4, 4))
    for start in range(0, n, CHUNK):
        sl = slice(start, min(n, start + CHUNK))
        thetaT = chain.to_dh(qf[sl]).T
        x, y, z, p, _ = _propagate(chain, thetaT, False)
        if tool:
            x, y, z, p = _times(x, y, z, p, chain.T_flange_tcp)
        _write(out[sl], np.broadcast_to(x, (3, sl.stop - start)), np.broadcast_to(y, (3, sl.stop - start)),
               np.broadcast_to(z, (3, sl.stop - start)), np.broadcast_to(p, (3, sl.stop - start)))
    return out.reshape(shape + (4, 4))


def fk_single(chain_lists, q) -> list[list[float]]:
    """Scalar twin of :func:`fk` for one joint vector, in plain floats: 4x4 nested list.

    ``chain_lists`` is :func:`scalar_constants` of the chain; ``q`` six floats (rad).
    """
    (T0, b, off, a, ca_l, sa_l, sign, couple, Tt) = chain_lists
    th = [off[j] + sign[j] * q[j] for j in range(6)]
    for (j, i, f) in couple:
        th[j] += f * q[i]
    x = [T0[0][0], T0[1][0], T0[2][0]]
    y = [T0[0][1], T0[1][1], T0[2][1]]
    z = [T0[0][2], T0[1][2], T0[2][2]]
    p = [T0[0][3], T0[1][3], T0[2][3]]
    cos, sin = math.cos, math.sin
    for i in range(6):
        c, s = cos(th[i]), sin(th[i])
        ca, sa = ca_l[i], sa_l[i]
        bi, ai = b[i], a[i]
        p = [p[0] + bi * z[0], p[1] + bi * z[1], p[2] + bi * z[2]]
        xn = [c * x[0] + s * y[0], c * x[1] + s * y[1], c * x[2] + s * y[2]]
        yr = [c * y[0] - s * x[0], c * y[1] - s * x[1], c * y[2] - s * x[2]]
        y = [ca * yr[0] + sa * z[0], ca * yr[1] + sa * z[1], ca * yr[2] + sa * z[2]]
        z = [ca * z[0] - sa * yr[0], ca * z[1] - sa * yr[1], ca * z[2] - sa * yr[2]]
        x = xn
        p = [p[0] + ai * x[0], p[1] + ai * x[1], p[2] + ai * x[2]]
    R = [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]]
    out = []
    for r in range(3):
        row = [sum(R[r][k] * Tt[k][c] for k in range(3)) for c in range(3)]
        row.append(sum(R[r][k] * Tt[k][3] for k in range(3)) + p[r])
        out.append(row)
    out.append([0.0, 0.0, 0.0, 1.0])
    return out


@lru_cache(maxsize=128)
def scalar_constants(chain: Chain) -> tuple:
    """The chain as plain floats for :func:`fk_single` (once per set of chain numbers,
    :func:`kinematics.codegen.by_value`)."""
    return by_value("scalar_constants", chain, _scalar_constants)


def _scalar_constants(chain: Chain) -> tuple:
    M = chain.joint_map
    couple = tuple((j, i, float(M[j, i])) for j in range(6) for i in range(j) if M[j, i] != 0)
    ca = [_clean(np.cos(x)) for x in chain.alpha]
    sa = [_clean(np.sin(x)) for x in chain.alpha]
    return (chain.T_base_0.tolist(), chain.b.tolist(), chain.theta_offset.tolist(), chain.a.tolist(), ca, sa,
            np.diag(M).tolist(), couple, chain.T_flange_tcp.tolist())


def fk_check_single(chain: Chain, q, valid, T) -> list[bool]:
    """Scalar twin of :func:`fk_check` for the branches of one pose, in plain floats.

    ``q`` is the flat list of the ``K x 6`` controller joints (rad), ``valid`` the K flags of
    the branches to check (the others get True: nothing to check), ``T`` the target
    ``T_base_tcp`` as a 4x4 nested list. The same recursion as :func:`fk_single`; branches that
    share their first three D-H angles (the two wrists of one arm) share the frame after J3.
    Returns, per branch, ``|dp|^2 <= CHECK_POS_TOL_M^2`` and every rotation entry within
    ``CHECK_ROT_TOL_RAD``, the tests of :func:`fk_check`.

    Runs the chain's own straight-line code (:func:`_fk_check_code`, compiled once per set of
    constants): the D-H recursion of the loop it replaced (kept in
    ``tests/kinematics/_single_reference.py``) with the chain's constants as literals and the
    loops unrolled, the same operations on the same values in the same order but for terms
    that are exactly zero, so the same flags (``tests/kinematics/test_single_reference.py``
    holds it to the loop, also on both sides of the tolerances).
    """
    fn, tool = _fk_check_fn(chain)
    return fn(q, valid, T, tool)


@lru_cache(maxsize=128)
def _fk_check_fn(chain: Chain):
    """``(check, tool)``: :func:`fk_check_single`'s function for ``chain`` and the tool's entries
    it takes as arguments. Compiled once per set of constants, not per chain object
    (:func:`kinematics.codegen.compiled`)."""
    (T0, b, off, a, ca_l, sa_l, sign, couple, Tt) = scalar_constants(chain)
    # the tool's entries that are 0 or +-1 are constants of the code; the others (a tool's length)
    # are arguments, so that one code serves every tool of that shape
    pattern = tuple(v if v in (0.0, 1.0, -1.0) else None for row in Tt[:3] for v in row)
    tool = tuple(v for row in Tt[:3] for v in row if v not in (0.0, 1.0, -1.0))
    key = (tuple(map(tuple, T0)), tuple(b), tuple(off), tuple(a), tuple(ca_l), tuple(sa_l), tuple(sign), couple, pattern)
    fn = compiled(("fk_check_single",) + key, lambda: _fk_check_code(*key), ("check",),
                  {"cos": math.cos, "sin": math.sin}, "fk_check_single")
    return fn, tool


def _lin(terms) -> float | str:
    """The source of ``t1 + t2 + ...`` (left to right), each term ``(sign, a, b)`` the product
    ``sign * a * b`` of two operands, each a float (a constant of the chain or the target) or the
    name of a local: constant products are folded (the same float the run would compute), a
    product by a constant 0.0 is dropped and one by +-1.0 is the other operand, possibly negated
    (``x + (-y)`` written ``x - y``). Dropping a zero term changes at most the sign of a zero
    result; every other value is the float of the full expression. A float when the whole sum is
    a constant."""
    acc: float | str | None = None
    for sign, a, b in terms:
        if isinstance(a, str) and a[0] == "-":   # a negated local (:func:`_fk_check_code`'s val)
            sign, a = -sign, a[1:]
        if isinstance(b, str) and b[0] == "-":
            sign, b = -sign, b[1:]
        if isinstance(a, float) and isinstance(b, float):
            v: float | str = sign * (a * b)
        elif isinstance(a, float) or isinstance(b, float):
            k, x = (a, b) if isinstance(a, float) else (b, a)
            k = sign * k
            if k == 0.0:
                continue
            v = x if k == 1.0 else (("-", x) if k == -1.0 else f"{lit(k)} * {x}")   # type: ignore[assignment]
        else:
            v = f"{a} * {b}" if sign > 0 else ("-", f"{a} * {b}")   # type: ignore[assignment]
        if isinstance(v, float) and v == 0.0:
            continue
        neg = isinstance(v, tuple)
        body = v[1] if neg else v   # type: ignore[index]
        if acc is None:
            acc = ("-" + body if neg else body) if isinstance(body, str) else body
        elif isinstance(acc, float) and isinstance(body, float):
            acc = acc + body
        else:
            lhs = lit(acc) if isinstance(acc, float) else acc
            if isinstance(body, float):
                acc = f"{lhs} + {lit(body)}"
            else:
                acc = f"{lhs} {'-' if neg else '+'} {body}"
    return 0.0 if acc is None else acc


def _fk_check_code(T0, b, off, a, ca_l, sa_l, sign, couple, pattern) -> str:
    """The source of ``check(q, valid, T, tool) -> list[bool]``: :func:`fk_check_single`
    written out for one chain. Each value is the one the loop's D-H step (or its residual and
    tests) computes, with the chain's constants as literals and every sum through :func:`_lin`:
    constants folded, terms with a constant factor 0 dropped (which can change only the sign of
    a zero, and the tests take absolute values and squares), products by +-1 left out, a
    negation carried as the sign of the terms that use it (``x + s * (-y)`` is ``x - s * y``
    exactly); the remaining operations in the loop's order, so the same flags. Locals are
    versioned per joint (``x0_3``: x0 after joint 3), as the loop's tuple assignments read the
    values before the step. The arguments are :func:`scalar_constants` as tuples, the tool's
    ``T_flange_tcp`` but for ``pattern`` (its 12 upper entries row by row, 0.0 or +-1.0 where the
    code has that constant, None where it reads the next of ``tool``, an argument)."""
    L = lit
    tool_ids = iter(range(12))
    Tt = [[v if v is not None else f"tl{next(tool_ids)}" for v in pattern[4 * r:4 * r + 4]] for r in range(3)]
    n_tool = sum(v is None for v in pattern)
    lines: list[str] = []

    def val(name: str, expr, indent: str):
        """``expr`` as the value of ``name``: a float stays a constant, a local or a negated
        local (``-x``: its sign is carried into the products that use it, which negates them
        exactly) stays as it is, an expression is assigned."""
        if isinstance(expr, float) or expr.isidentifier() or (expr[0] == "-" and expr[1:].isidentifier()):
            return expr
        lines.append(f"{indent}{name} = {expr}")
        return name

    head = ["def check(q, valid, T, tool, cos=cos, sin=sin):",
            "    (g00, g01, g02, g03), (g10, g11, g12, g13), (g20, g21, g22, g23) = T[0], T[1], T[2]",
            "    arms = {}",
            "    out = [True] * len(valid)",
            "    for k in range(len(valid)):",
            "        if not valid[k]:",
            "            continue",
            "        q0, q1, q2, q3, q4, q5 = q[6 * k:6 * k + 6]"]
    if n_tool:
        head.insert(2, f"    {''.join(f'tl{i}, ' for i in range(n_tool))}= tool")
    lines += head
    I8 = " " * 8
    th = []
    for j in range(6):
        th.append(val(f"th{j}", _lin([(1.0, float(off[j]), 1.0), (1.0, float(sign[j]), f"q{j}")]), I8))
    for (j, i, f) in couple:   # th_j += f q_i
        th[j] = val(f"th{j}c", _lin([(1.0, th[j], 1.0), (1.0, float(f), f"q{i}")]), I8)

    def steps(F, j0, j1, indent):
        x0, x1, x2, y0, y1, y2, z0, z1, z2, p0, p1, p2 = F
        for i in range(j0, j1):
            ca, sa, bi, ai = float(ca_l[i]), float(sa_l[i]), float(b[i]), float(a[i])
            lines.append(f"{indent}c{i} = cos({th[i]}); s{i} = sin({th[i]})")
            c, s = f"c{i}", f"s{i}"
            if bi:
                p0, p1, p2 = (val(f"p{r}_{i}b", _lin([(1.0, pv, 1.0), (1.0, bi, zv)]), indent)
                              for r, pv, zv in ((0, p0, z0), (1, p1, z1), (2, p2, z2)))
            xn = [val(f"x{r}_{i}", _lin([(1.0, c, xv), (1.0, s, yv)]), indent)
                  for r, xv, yv in ((0, x0, y0), (1, x1, y1), (2, x2, y2))]
            rr = [val(f"r{r}_{i}", _lin([(1.0, c, yv), (-1.0, s, xv)]), indent)
                  for r, xv, yv in ((0, x0, y0), (1, x1, y1), (2, x2, y2))]
            zs = (z0, z1, z2)
            if not ca:
                yn = [val(f"y{r}_{i}", _lin([(1.0, sa, zs[r])]), indent) for r in range(3)]
                zn = [val(f"z{r}_{i}", _lin([(1.0, -sa, rr[r])]), indent) for r in range(3)]
            elif not sa:
                yn = [val(f"y{r}_{i}", _lin([(1.0, ca, rr[r])]), indent) for r in range(3)]
                zn = [val(f"z{r}_{i}", _lin([(1.0, ca, zs[r])]), indent) for r in range(3)]
            else:
                yn = [val(f"y{r}_{i}", _lin([(1.0, ca, rr[r]), (1.0, sa, zs[r])]), indent) for r in range(3)]
                zn = [val(f"z{r}_{i}", _lin([(1.0, ca, zs[r]), (-1.0, sa, rr[r])]), indent) for r in range(3)]
            x0, x1, x2 = xn
            y0, y1, y2 = yn
            z0, z1, z2 = zn
            if ai:
                p0, p1, p2 = (val(f"p{r}_{i}a", _lin([(1.0, pv, 1.0), (1.0, ai, xv)]), indent)
                              for r, pv, xv in ((0, p0, x0), (1, p1, x1), (2, p2, x2)))
        return [x0, x1, x2, y0, y1, y2, z0, z1, z2, p0, p1, p2]

    F0 = [float(T0[r][col]) for col in range(4) for r in range(3)]
    lines.append(f"{I8}key = ({th[0]}, {th[1]}, {th[2]})")
    lines.append(f"{I8}frame = arms.get(key)")
    lines.append(f"{I8}if frame is None:")
    F3 = steps(F0, 0, 3, I8 + "    ")
    names = [f"f{n}" for n in range(12)]
    var = [n for n, v in zip(names, F3) if isinstance(v, str)]
    for n, v in zip(names, F3):
        if isinstance(v, str):
            lines.append(f"{I8}    {n} = {v}")
    tup = "(" + ", ".join(var) + ("," if len(var) == 1 else "") + ")"
    lines.append(f"{I8}    arms[key] = {tup}")
    lines.append(f"{I8}else:")
    lines.append(f"{I8}    {tup} = frame")
    F3 = [n if isinstance(v, str) else v for n, v in zip(names, F3)]
    x0, x1, x2, y0, y1, y2, z0, z1, z2, p0, p1, p2 = steps(F3, 3, 6, I8)
    X, Y, Z, P = (x0, x1, x2), (y0, y1, y2), (z0, z1, z2), (p0, p1, p2)
    t = [[v if isinstance(v, str) else float(v) for v in Tt[r]] for r in range(3)]
    # frame @ T_flange_tcp minus the target, entry by entry, as the loop
    e = [val(f"e{r}", _lin([(1.0, X[r], t[0][3]), (1.0, Y[r], t[1][3]), (1.0, Z[r], t[2][3]), (1.0, P[r], 1.0),
                            (-1.0, f"g{r}3", 1.0)]), I8) for r in range(3)]
    rot = [_lin([(1.0, X[r], t[0][col]), (1.0, Y[r], t[1][col]), (1.0, Z[r], t[2][col]), (-1.0, f"g{r}{col}", 1.0)])
           for col in range(3) for r in range(3)]
    tests = [f"{e[0]} * {e[0]} + {e[1]} * {e[1]} + {e[2]} * {e[2]} > {L(CHECK_POS_TOL_M * CHECK_POS_TOL_M)}"]
    tests += [f"abs({d}) > {L(CHECK_ROT_TOL_RAD)}" for d in rot]
    lines.append(f"{I8}if " + " or ".join(tests) + ":")
    lines.append(f"{I8}    out[k] = False")
    lines.append("    return out")
    return "\n".join(lines) + "\n"


def fk(robot, q) -> np.ndarray:
    """Forward kinematics.

    Parameters
    ----------
    robot : robots.RobotSpec or Chain
    q : array_like, (..., 6)
        Controller joint values, rad.

    Returns
    -------
    T_base_tcp : (..., 4, 4)
        Pose of the TCP in the robot base frame, metres.
    """
    chain = chain_of(robot)
    q = as_float_array(q, "q", (6,))
    if q.shape == (6,):   # one pose: plain floats are ~10x faster than numpy on 6 numbers
        return np.array(fk_single(scalar_constants(chain), q.tolist()))
    return _fk_batch(chain, q, True)


def fk_flange(robot, q) -> np.ndarray:
    """``T_base_flange`` (frame 6) for controller joints ``q`` (..., 6)."""
    chain = chain_of(robot)
    return _fk_batch(chain, as_float_array(q, "q", (6,)), False)


#: Names of the frames :func:`fk_frames` returns, in order.
FRAME_NAMES = ("link0", "link1", "link2", "link3", "link4", "link5", "flange", "tcp")


def fk_frames(robot, q) -> np.ndarray:
    """Every link frame: ``(..., 8, 4, 4)``, poses in the base frame, in :data:`FRAME_NAMES` order.

    ``link0`` is D-H frame 0 (after the base offset), ``link1..link5`` the D-H frames after rows
    1..5, ``flange`` frame 6 and ``tcp`` the tool centre point.
    """
    chain = chain_of(robot)
    q = as_float_array(q, "q", (6,))
    shape = q.shape[:-1]
    qf = q.reshape(-1, 6)
    n = qf.shape[0]
    out = np.empty((n, 8, 4, 4))
    *_, frames = _propagate(chain, chain.to_dh(qf).T, True)
    frames.append(_times(*frames[-1], chain.T_flange_tcp))
    for k, (x, y, z, p) in enumerate(frames):
        _write(out[:, k], *(np.broadcast_to(a, (3, n)) for a in (x, y, z, p)))
    return out.reshape(shape + (8, 4, 4))


def _check_shared(chain: Chain, q: np.ndarray, valid: np.ndarray, T: np.ndarray) -> np.ndarray | None:
    """:func:`fk_check` of one chunk of m poses with 8 branches each (branch k = 4 elbow +
    2 shoulder + wrist, the closed-form classes' order), batch-last (6, 8, m), with each frame
    computed once for the branches that share the angles it depends on: the two wrists of one arm
    share J1-J3, the two elbows of one shoulder J1 (34 cosines and sines per pose instead of 48).
    The same floats as the general path (the same D-H angles, the same recursion :func:`_step`
    on them, the same tests); None when the wrists' J1-J3 angles are not equal bit for bit."""
    m = q.shape[0]
    Q = np.where(valid.T, q.transpose(2, 1, 0), 0.0)          # (6, 8, m)
    if chain.is_diagonal_map:   # chain.to_dh's theta_offset + q * diag, per joint
        th = np.multiply(Q, np.diag(chain.joint_map)[:, None, None], out=Q)
        th = np.add(chain.theta_offset[:, None, None], th, out=th)
    else:                       # the matmul on the same (8 m, 6) rows as the general path
        th = chain.to_dh(np.ascontiguousarray(Q.transpose(2, 1, 0)).reshape(8 * m, 6)).reshape(m, 8, 6).transpose(2, 1, 0)
    t = th.reshape(6, 2, 2, 2, m)                               # (joint, elbow, shoulder, wrist, pose)
    bits = t.view(np.int64)
    if not np.array_equal(bits[:3, :, :, 0], bits[:3, :, :, 1]):
        return None
    per_shoulder = np.array_equal(bits[0, 0, :, 0], bits[0, 1, :, 0])
    T0 = chain.T_base_0
    x, y, z, p = (T0[:3, k].reshape(3, 1, 1, 1, 1) for k in range(4))
    consts = scalar_constants(chain)
    for i in range(6):
        if i == 0 and per_shoulder:
            ti = t[0, 0:1, :, 0:1]                              # (1, 2, 1, m)
        elif i < 3:
            ti = t[i, :, :, 0:1]                                # (2, 2, 1, m)
        else:
            ti = t[i]                                           # (2, 2, 2, m)
        x, y, z, p = _step(consts, i, x, y, z, p, np.cos(ti), np.sin(ti))
    x, y, z, p = (np.broadcast_to(v, (3, 2, 2, 2, m)).reshape(3, 8, m) for v in (x, y, z, p))
    x, y, z, p = _times(x, y, z, p, chain.T_flange_tcp)
    bad = np.zeros((8, m), dtype=bool)
    for axis, col in ((x, 0), (y, 1), (z, 2)):
        d = axis - T[:, :3, col].T[:, None, :]
        bad |= np.abs(d).max(axis=0) > CHECK_ROT_TOL_RAD
    dp = p - T[:, :3, 3].T[:, None, :]
    bad |= (dp * dp).sum(axis=0) > CHECK_POS_TOL_M ** 2
    return ~bad.T


def fk_check(chain: Chain, q: np.ndarray, valid: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Which IK solutions reach their targets, by FK of every branch, batch-last and chunked.

    Parameters
    ----------
    chain : Chain
    q : (n, K, 6)
        Controller joints of the K branches of each pose (rad).
    valid : (n, K) bool
        The branches to check; the others are evaluated at zero joints, and their entries of
        ``ok`` mean nothing.
    T : (n, 4, 4)
        The targets, ``T_base_tcp``.

    Returns
    -------
    ok : (n, K) bool
        ``|dp| <= CHECK_POS_TOL_M`` and every rotation entry within ``CHECK_ROT_TOL_RAD`` (an
        entry error e of an orthonormal matrix bounds the angle by about e).
    """
    n, K = q.shape[0], q.shape[1]
    ok = np.empty((n, K), dtype=bool)
    step = max(1, CHUNK // K)
    for start in range(0, n, step):
        sl = slice(start, min(n, start + step))
        m = sl.stop - start
        shared = _check_shared(chain, q[sl], valid[sl], T[sl]) if K == 8 else None
        if shared is not None:
            ok[sl] = shared
            continue
        qq = np.where(valid[sl, :, None], q[sl], 0.0).reshape(m * K, 6)
        x, y, z, p, _ = _propagate(chain, chain.to_dh(qq).T, False)
        x, y, z, p = _times(x, y, z, p, chain.T_flange_tcp)
        Tt = T[sl]
        bad = np.zeros((m, K), dtype=bool)
        for axis, col in ((x, 0), (y, 1), (z, 2)):
            d = axis.reshape(3, m, K) - Tt[:, :3, col].T[:, :, None]
            bad |= np.abs(d).max(axis=0) > CHECK_ROT_TOL_RAD
        dp = p.reshape(3, m, K) - Tt[:, :3, 3].T[:, :, None]
        bad |= (dp * dp).sum(axis=0) > CHECK_POS_TOL_M ** 2
        ok[sl] = ~bad
    return ok
