"""What the batched solvers share: their poses and reference joints flattened for chunking,
the chunks solved one by one (on threads when asked), and their per-chain constants cached on
the frozen chain."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..codegen import by_value
from ..errors import KinematicsError
from ..joint_map import joint_map_of
from ..tolerances import ORTHONORMAL_TOL
from ..transforms import as_float_array, check_rotations


def for_chunks(n: int, chunk: int, workers: int, run: Callable[[int], None]) -> None:
    """``run(start)`` for every chunk start ``0, chunk, 2 chunk, ... < n``; on ``workers``
    threads when there is more than one chunk (numpy releases the GIL in its kernels), else in
    this thread. An exception in a chunk propagates."""
    starts = range(0, n, chunk)
    if workers > 1 and n > chunk:
        from concurrent.futures import ThreadPoolExecutor
        with ThreadPoolExecutor(max_workers=workers) as pool:
            for f in [pool.submit(run, s0) for s0 in starts]:
                f.result()
    else:
        for s0 in starts:
            run(s0)


def batch_inputs(chain, T_base_tcp, q_ref):
    """``(Tf (n, 4, 4), shape, n, theta_ref (6, 1 | n))``: the poses ``T_base_tcp`` (..., 4, 4)
    flattened, their batch shape, and the D-H angles of ``q_ref`` ((6,) or (..., 6) controller
    joints, broadcast to the poses; default the zero joints) as contiguous rows."""
    T = as_float_array(T_base_tcp, "T_base_tcp", (4, 4))
    shape = T.shape[:-2]
    n = int(np.prod(shape, dtype=np.int64))
    Tf = T.reshape(n, 4, 4)
    if q_ref is None:
        return Tf, shape, n, chain.theta_offset[:, None]
    ref = as_float_array(q_ref, "q_ref", (6,))
    if ref.ndim > 1:
        try:
            ref = np.broadcast_to(ref, shape + (6,)).reshape(n, 6)
        except ValueError:
            raise KinematicsError(f"q_ref: shape {ref.shape} does not match the poses' batch shape {shape}") from None
    return Tf, shape, n, np.ascontiguousarray(chain.to_dh(ref.reshape(-1, 6)).T)


def chunk_inputs(Tf: np.ndarray, theta_ref: np.ndarray, start: int, chunk: int, shape):
    """The chunk of poses from ``start``: ``(slice, theta_ref of its poses)``, after checking its
    rotations (an error names the pose by its index in the batch ``shape``)."""
    sl = slice(start, min(Tf.shape[0], start + chunk))
    check_rotations(Tf[sl], start, shape)
    return sl, (theta_ref if theta_ref.shape[1] == 1 else theta_ref[:, sl])


def chunk_rows(Tf: np.ndarray, theta_ref: np.ndarray, start: int, chunk: int, shape, out: np.ndarray | None = None):
    """The chunk of poses from ``start`` as batch-last rows: ``(slice, rows, theta_ref of its
    poses)``, ``rows`` (16, m) with row ``4 i + j`` = ``T[:, i, j]`` (one transposing copy; the
    solver then reads contiguous rows instead of columns 128 bytes apart), after the check of
    :func:`chunk_inputs`: :func:`rotations_ok` on the rows, and where it fails
    :func:`~kinematics.transforms.check_rotations` itself, which names the pose. ``out``: a
    (16, m) buffer for the rows (a fresh one costs its page faults)."""
    stop = min(Tf.shape[0], start + chunk)
    sl = slice(start, stop)
    rows = np.empty((16, stop - start)) if out is None else out
    src = Tf[sl].reshape(stop - start, 16)
    for b in range(0, stop - start, 256):   # blocks that stay in L1: 14 against 25 ns per pose in one copy
        np.copyto(rows[:, b:b + 256], src[b:b + 256].T)
    if not rotations_ok(rows):
        check_rotations(Tf[sl], start, shape)
    return sl, rows, (theta_ref if theta_ref.shape[1] == 1 else theta_ref[:, sl])


def rotations_ok(rows: np.ndarray) -> bool:
    """The fast path of :func:`~kinematics.transforms.check_rotations` on batch-last rows (16, m)
    (:func:`chunk_rows`): the same deviations, float for float (column dot products minus 1,
    their cross products, the determinant minus 1), the same last-row test and tolerance, so it
    accepts exactly the chunks ``check_rotations`` accepts; three columns at a time."""
    m = rows.shape[1]
    if np.any(rows[12:15]) or not np.all(rows[15] == 1.0):
        return False
    R = rows[:12].reshape(3, 4, m)                     # R[i, j] = T[:, i, j]; column j = R[:, j]
    dev = np.empty((7, m))
    sq = R[:, :3] * R[:, :3]                           # (3 rows i, 3 columns j, m)
    d = np.add(sq[0], sq[1], out=dev[0:3])
    d += sq[2]                                         # dot(c_j, c_j), j = 0, 1, 2
    d -= 1.0
    pr = R[:, 0:1] * R[:, 1:3]                         # c0 * c1, c0 * c2
    d = np.add(pr[0], pr[1], out=dev[3:5])
    d += pr[2]                                         # dot(c0, c1), dot(c0, c2)
    pr = R[:, 1] * R[:, 2]
    d = np.add(pr[0], pr[1], out=dev[5])
    d += pr[2]                                         # dot(c1, c2)
    # det = (c0 x c1) . c2: (c0[1] c1[2] - c0[2] c1[1]) c2[0] + (c0[2] c1[0] - c0[0] c1[2]) c2[1] + ...
    cr = R[[1, 2, 0], 0] * R[[2, 0, 1], 1]
    cr -= R[[2, 0, 1], 0] * R[[1, 2, 0], 1]
    cr *= R[:, 2]
    d = np.add(cr[0], cr[1], out=dev[6])
    d += cr[2]
    d -= 1.0
    np.abs(dev, out=dev)
    return bool(dev.max() <= ORTHONORMAL_TOL)


def single_refs(chain, JM, q_ref, joints: tuple[int, ...]) -> tuple[float, ...]:
    """The D-H angles of ``q_ref`` ((6,) controller joints; default the zero joints, i.e. the
    D-H offsets) at ``joints``: what a single-pose path holds a free joint at."""
    if q_ref is None:
        return tuple(JM.offset_list[j] for j in joints)
    ref = as_float_array(q_ref, "q_ref", (6,))
    if ref.shape != (6,):
        raise KinematicsError(f"q_ref: expected shape (6,) for one pose, got {ref.shape}")
    th = chain.to_dh(ref)
    return tuple(float(th[j]) for j in joints)


def solver_constants(chain, key: str, make: Callable):
    """``(make(chain), joint_map_of(chain))``, computed once per set of chain numbers
    (:func:`kinematics.codegen.by_value`: a chain with another tool object but the same numbers,
    as the service builds per request, reuses them) and kept on the frozen chain under ``key``
    (like a ``cached_property``): a solver's constants and joint map."""
    consts = chain.__dict__.get(key)
    if consts is None:
        consts = by_value(key, chain, lambda c: (make(c), joint_map_of(c)))
        object.__setattr__(chain, key, consts)
    return consts
