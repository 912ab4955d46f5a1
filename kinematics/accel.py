"""Compiled kernels (numba), optional, for long-lived processes: the choice and its policy.

Issue 17 asks for compiled kernels where numpy's per-call overhead dominates, installed from
wheels only (no compiler), adding at most 0.1 s to a cold ``sixr plan``, with a tested pure
numpy fallback. What decided the technology (measured on the project's 2-core box, CPython
3.11.7, numpy 2.4.6, numba 0.68.1 from its PyPI wheel):

* **numba**: ``import numba`` costs 0.26-0.35 s of a fresh process beyond numpy, and the
  first call of a kernel loaded from numba's on-disk cache (``cache=True``) another 0.25-0.36 s
  (numba builds its LLVM target on first use); compiling a kernel the first time costs ~4.5 s.
  A call costs 1.3-2.7 us of dispatch with four array arguments. So numba cannot serve a
  cold ``sixr plan`` (0.5-0.7 s against the 0.1 s budget), but a process that lives long
  (the service's workers, a user's own script planning many jobs) pays it once.
* **A C extension** would need a compiler at install on a machine without prebuilt wheels for
  it; we ship no wheels, so it fails the README's install on a fresh machine.
* **Restructured numpy** (the previous stops) reached the targets where whole arrays are the
  unit of work, not where a Python loop makes a few numpy calls per waypoint (the DP's
  min-plus step: four calls per rung, ~4.5 us, 1.1 of 1.6 s of a 100,000 x 16 selection).

The policy, therefore: the kernels are an extra (``pip install 'sixr-planner[fast]'``), off
unless asked for, and every kernel has the numpy path it replaces beside it, the same result
bit for bit (tested on random inputs, ties included), with one exception: where numpy computes
``arctan2``, ``arccos`` and ``arcsin`` with its own SIMD code instead of the C library's (numpy
2 on x86-64 CPUs with AVX-512: its SVML-derived loops, an ulp off libm's in 8-10% of the
values, :func:`numpy_trig_is_libm`), the compiled IK, which calls libm, gives angles within a
few ulp of the numpy solver's (at most 1.8e-15 rad measured on every spherical library robot;
every other field the same bytes; the tests' ``NUMPY_TRIG_IS_LIBM`` and ``IK_KERNEL_ATOL``),
and a plan what follows from them: the same selected candidates and program text on the tests'
jobs, its samples within 1e-12. There numpy's SIMD loops are also 3-4x faster than the kernel
over a batch, so batches of ``kinematics.solvers.spherical.COMPILED_MAX_POSES`` poses or more
stay on numpy (its figures) and give numpy's angles exactly; single poses and small batches,
where numpy's per-call cost dominates, are the kernel's:

* ``SIXR_ACCEL=1`` in the environment: on in any process (a missing numba is then an error
  at the first use, naming the extra); ``SIXR_ACCEL=0``: off, the service's workers too.
* :func:`enable` turns them on from code (whatever the variable says); the service's workers
  call ``enable(required=False)`` while they warm up (on when numba is installed and
  ``SIXR_ACCEL`` is not 0), so that the import and the cache load are paid before the worker
  says it is ready.
* Without either, nothing here imports numba: the CLI's cold path is unchanged.

The kernels (each beside the numpy or plain-float path it replaces, which stays the reference):

* ``minplus`` and ``pairwise``: the selection DP's min-plus step over a batch of rungs and its
  joint-distance matrices (:mod:`planner.selection.select`, :mod:`planner.selection.costs`);
* ``spherical_ik``: the spherical-wrist solver, batches (:mod:`kinematics.solvers._spherical_jit`,
  on threads: it releases the GIL) and one pose, with the FK guard for ``check=True``;
* ``variants``: one pose's 2 pi equivalents (:mod:`kinematics._variants_jit`);
* ``sample``: the ptp time law's sampler (:mod:`planner.timing._sample_jit`, registered by
  :mod:`planner.timing.trajectory` with :func:`register`: the planner's own kernel);
* ``verify``: the verifier's sample checks and constant-jerk extremes
  (:mod:`planner.timing._verify_jit`, registered by :mod:`planner.timing.verify`).

Measured, same runs, alternating (``experiments/bench_kinematics.py``, ``bench_select.py``):
one pose's ``ik`` 30.6 -> 8.3 us; the ``/v1/ik`` computation (``ik(T, check=True)`` and
``variants``) 116 -> 20 us; a batch 0.82 -> 0.79 us a pose on one thread (libm's ``atan2``, 18 a
pose at ~32 ns, is most of either) and 0.53 -> 0.41 us on two; selection 10,000 x 64 0.36 ->
0.24 s and 100,000 x 16 0.76 -> 0.34 s (uniform profile), the first call as fast as the later
ones; ``time_ptp`` of 200 moves against a plain ruckig loop 4.3x -> 4.0x (pl = 0) and 5.1x ->
4.8x (blended, ``bench_timing.py``). Costs: a service worker starts in 1.13 s instead of 0.47
and holds ~127 MB more (numba and LLVM; part of it shared library pages), and the first process
after an install compiles the kernels, ~13 s, into numba's cache.

Why here: the kernels serve the kinematics (IK) and the planner (the DP), so the switch lives in
the lower package. DESIGN.md keeps ``kinematics/`` free of global state; this switch is the one
exception, on purpose: it is process-wide (a service worker turns it on once), and it changes no
result, only which code computes it (every kernel is held to its numpy path bit for bit, the
IK's angles to a few ulp where numpy's trigonometry is not libm's, above).

Kernels are compiled with ``cache=True`` (numba's own on-disk cache, beside the module or in
the user's cache directory when that is not writable), ``nogil=True`` and IEEE arithmetic (no
``fastmath``), so that they do the same float operations in the same order as the numpy code.
"""

from __future__ import annotations

import functools
import os
import threading
from typing import Any, Callable

from .errors import UserError

#: The environment variable: "1" (or on/yes/true) turns the kernels on, "0" (off/no/false) off.
ENV = "SIXR_ACCEL"
_ON, _OFF = {"1", "on", "yes", "true"}, {"0", "off", "no", "false"}

_lock = threading.Lock()
_state: dict[str, Any] = {"on": None, "kernels": {}}   # on: None = not decided yet


class AccelError(UserError):
    """The compiled kernels were asked for and cannot be had (numba is not installed), or
    ``SIXR_ACCEL`` has a value that is neither on nor off: the user's setting, so a user error
    (the CLI's exit status 2)."""


def setting() -> bool | None:
    """``SIXR_ACCEL`` read: True (on), False (off) or None (not set); an :class:`AccelError`
    naming the variable and the values it takes for anything else."""
    raw = os.environ.get(ENV)
    if raw is None or raw.strip() == "":
        return None
    v = raw.strip().lower()
    if v in _ON:
        return True
    if v in _OFF:
        return False
    raise AccelError(f"{ENV}={raw!r}: expected 1 or 0 (on/off, yes/no, true/false)")


def _numba_or_error():
    try:
        import numba
    except ImportError as e:
        raise AccelError(f"compiled kernels asked for ({ENV}=1 or kinematics.accel.enable()) but numba is "
                         f"not installed ({e}): pip install 'sixr-planner[fast]', or unset {ENV}") from None
    return numba


def enable(required: bool = True) -> bool:
    """Turn the compiled kernels on and load every one of them (from numba's cache, compiling
    the first time), so that no later call pays for it. ``required=False``: stay off, without
    an error, when numba is missing, ``SIXR_ACCEL`` says 0, or a kernel fails to build (numba or
    LLVM refusing something on this machine: the numpy paths serve, the reason is kept in
    :func:`why_off`). Returns whether they are on."""
    env = setting()
    if env is False and not required:
        return False
    with _lock:
        try:
            _numba_or_error()
        except AccelError as exc:
            if required:
                raise
            _state["on"], _state["why_off"] = False, str(exc)
            return False
        _state["on"] = True
    try:
        for name in KERNELS:
            warm = _WARM.get(name)
            k = kernel(name)
            if warm is not None:
                warm(k)
    except Exception as exc:   # the accelerator is optional: a service must start without it
        why = str(exc) if isinstance(exc, AccelError) else f"a compiled kernel failed to build: {type(exc).__name__}: {exc}"
        with _lock:
            _state["on"], _state["why_off"] = False, why
        if required:
            raise AccelError(why) from exc
        return False
    return True


def why_off() -> str | None:
    """Why the last :func:`enable` left the kernels off (numba missing, a kernel that failed to
    build), or None."""
    return _state.get("why_off")


def installed() -> bool:
    """Whether numba can be imported here, found without importing it."""
    import importlib.util
    return importlib.util.find_spec("numba") is not None


def describe() -> str:
    """What :func:`enable` with ``required=False`` will do in a new process, in words, without
    importing numba (``sixr serve`` prints it): an :class:`AccelError` when ``SIXR_ACCEL`` is
    malformed."""
    if setting() is False:
        return f"numpy (compiled kernels off: {ENV}=0)"
    if not installed():
        return "numpy (compiled kernels off: numba is not installed; pip install 'sixr-planner[fast]')"
    return "compiled (numba; kinematics.accel)"


def disable() -> None:
    """Back to the numpy paths (the kernels already compiled stay loaded)."""
    with _lock:
        _state["on"] = False


def active() -> bool:
    """Whether the compiled kernels are on in this process (decided on the first call from
    ``SIXR_ACCEL`` when neither :func:`enable` nor :func:`disable` was called)."""
    on = _state["on"]
    if on is None:
        with _lock:
            if _state["on"] is None:
                _state["on"] = bool(setting())
            on = _state["on"]
    return bool(on)


@functools.lru_cache(maxsize=None)
def numpy_trig_is_libm() -> bool:
    """Whether numpy's ``arctan2``, ``arccos`` and ``arcsin`` of float64 arrays give the C
    library's results in this process (probed once on 4,096 values). numpy 2 computes them with
    its own SIMD code on x86-64 CPUs with AVX-512 (its SVML-derived loops): an ulp off libm's in
    8-10% of the values, and 3-4x faster than libm over a batch (a compiled kernel calls libm).
    ``NPY_DISABLE_CPU_FEATURES`` can turn those loops off (numpy's dispatch)."""
    import math

    import numpy as np
    x = np.random.default_rng(0).uniform(-1.0, 1.0, 4096)
    y = x[::-1].copy()
    return (np.arctan2(y, x).tolist() == [math.atan2(a, b) for a, b in zip(y.tolist(), x.tolist())]
            and np.arccos(x).tolist() == [math.acos(a) for a in x.tolist()]
            and np.arcsin(x).tolist() == [math.asin(a) for a in x.tolist()])


def kernel(name: str) -> Any:
    """The compiled kernel ``name`` (a key of :data:`KERNELS`; what its builder returns, a
    function or a tuple of them) when the kernels are on, else None (the caller then runs its
    numpy path)."""
    if not active():
        return None
    k = _state["kernels"].get(name)
    if k is None:
        with _lock:
            k = _state["kernels"].get(name)
            if k is None:
                numba = _numba_or_error()
                try:
                    k = KERNELS[name](numba)
                except Exception as exc:
                    raise AccelError(f"the compiled kernel {name!r} failed to build ({type(exc).__name__}: {exc}); "
                                     f"unset {ENV} to plan on the numpy paths") from exc
                _state["kernels"][name] = k
    return k


# ----------------------------------------------------------------------------- the kernels
def _minplus(numba):
    """The DP's min-plus step over a batch of rungs (:func:`planner.selection.select._recursion`,
    its hot loop), one call per batch instead of four numpy calls per rung.

    ``minplus(E, acc, nodes, has_nodes, arg, accs)``: for each rung ``k`` of ``E`` (n, Kp, Kp),
    row ``j``: ``v_i = E[k, j, i] + acc[i]``, ``arg[k, j]`` the first ``i`` of the minimum
    (``np.argmin``'s: the first NaN when there is one), ``accs[k, j] = v_arg`` (plus
    ``nodes[k, j]`` when ``has_nodes``); ``acc`` is then ``accs[k]``. The same additions as
    ``Ek += acc`` and ``out += nk`` of the numpy loop, so the same bits. ``acc`` is not written.

    Each row's sums are written to a scratch row first, with a NaN noted as they are (a loop
    LLVM vectorises), then searched: 0.30-0.48x the time of the search fused with the sums
    (10,000 rungs of 8 x 8 and 16 x 16, 1,000 of 64 x 64, random costs, same run; the same bits,
    NaN rows included)."""

    import numpy as np

    @numba.njit(cache=True, nogil=True)
    def minplus(E, acc, nodes, has_nodes, arg, accs):   # pragma: no cover - runs compiled
        n, kb, ka = E.shape
        row = np.empty(ka)
        for k in range(n):
            prev = acc if k == 0 else accs[k - 1]
            for j in range(kb):
                e = E[k, j]
                nan = False
                for i in range(ka):         # the sums (vectorised), a NaN noted without a branch per entry
                    v = e[i] + prev[i]
                    row[i] = v
                    nan |= v != v
                bi = 0
                if nan:                     # np.argmin: the first NaN
                    while row[bi] == row[bi]:
                        bi += 1
                else:                       # the first minimum
                    best = row[0]
                    for i in range(1, ka):
                        if row[i] < best:
                            best = row[i]
                            bi = i
                best = row[bi]
                arg[k, j] = bi
                if has_nodes:
                    best = best + nodes[k, j]
                accs[k, j] = best
        return 0

    return minplus


def _pairwise(numba):
    """:func:`planner.selection.costs.pairwise` of (B, Kb, n) and (B or 1, Ka, n) into ``out``
    (B, Kb, Ka): ``pairwise(xb, xa, use_max, out)``, per entry the differences
    ``xb[., j] - xa[., j]`` (one rounding each), their absolute values reduced in the order
    j = 0, 1, ...: summed (cityblock) or by ``np.maximum`` (chebyshev, NaN propagating), as the
    numpy code does coordinate by coordinate over whole blocks. The same bits.

    Each rung's ``xa`` is first copied coordinate-major, (n, Ka), so that the innermost loop runs
    over one row ``out[k, j]`` and one contiguous coordinate of every earlier candidate, which
    LLVM vectorises: 0.36x the time of the entry-by-entry loop (34 rungs of 38 x 38, same run);
    each entry still receives its coordinates in order, so the same sums."""
    import numpy as np

    @numba.njit(cache=True, nogil=True)
    def pairwise(xb, xa, use_max, out):   # pragma: no cover - runs compiled
        B, kb, n = xb.shape
        one = xa.shape[0] == 1
        ka = xa.shape[1]
        ta = np.empty((n, ka))
        for k in range(B):
            if k == 0 or not one:
                for i in range(ka):
                    for c in range(n):
                        ta[c, i] = xa[0 if one else k, i, c]
            for j in range(kb):
                o = out[k, j]
                x = xb[k, j, 0]
                t0 = ta[0]
                for i in range(ka):
                    o[i] = abs(x - t0[i])
                for c in range(1, n):
                    x = xb[k, j, c]
                    tc = ta[c]
                    if use_max:
                        for i in range(ka):
                            d = abs(x - tc[i])
                            r = o[i]
                            o[i] = d if (d > r or d != d) else r     # np.maximum: a NaN propagates
                    else:
                        for i in range(ka):
                            o[i] = o[i] + abs(x - tc[i])
        return 0

    return pairwise


def _warm_pairwise(pairwise) -> None:
    import numpy as np
    x = np.zeros((1, 2, 6))
    pairwise(x, x, False, np.zeros((1, 2, 2)))


# The warm-up calls give each kernel the argument types and layouts its callers pass (all
# C-contiguous but where noted), so that the first real call finds its compiled version loaded:
# a new layout would compile (~1 s) or load from the cache inside that call.
def _warm_minplus(minplus) -> None:
    import numpy as np
    minplus(np.zeros((1, 2, 2)), np.zeros(2), np.zeros((1, 2)), False, np.zeros((1, 2), np.intp), np.zeros((1, 2)))


def _spherical_ik(numba):
    """The spherical-wrist solver compiled (:mod:`kinematics.solvers._spherical_jit`; the layout
    of its arguments in :mod:`kinematics.solvers.spherical_kernel`): ``(solve_rows, solve_one,
    solve_one_checked)``.

    ``solve_rows(cf, ci, T, ref, tol, fo, bo, st)``: the poses ``T`` (m, 4, 4) with the D-H
    reference angles ``ref`` (6, 1 or m) into the rows of ``fo`` (m, NF) and ``bo`` (m, NB),
    their statuses into ``st`` (m,); returns how many fail the rotation check with ``tol``.
    ``solve_one(cf, ci, T, ref1, ref4, tol, fo, bo)``: one pose (4, 4) into ``fo`` (14, 6) and
    ``bo`` (3, 8), the row's values in order, then the branches' measures; returns its status,
    -1 for a pose that fails the
    check of :func:`kinematics.transforms.check_rotations` with ``tol``.
    ``solve_one_checked(cf, ci, gc, T, ref1, ref4, tol, fo, bo)``: the same with ``bo`` (4, 8),
    the FK guard's flags of the branches in ``bo[3]``."""
    from .solvers import _spherical_jit as jit
    return jit.solve_rows, jit.solve_one, jit.solve_one_checked


def _warm_spherical_ik(kern) -> None:
    import numpy as np
    from .solvers.spherical_kernel import NB, NCF, NCI, NF, NGC
    solve_rows, solve_one, solve_one_checked = kern
    cf, ci = np.zeros(NCF), np.zeros(NCI, dtype=np.int64)
    cf[1] = cf[2] = 1.0
    T = np.eye(4)
    solve_one(cf, ci, T, 0.0, 0.0, 1e-9, np.empty((14, 6)), np.empty((3, 8), dtype=bool))
    solve_one_checked(cf, ci, np.zeros(NGC), T, 0.0, 0.0, 1e-9, np.empty((14, 6)), np.empty((4, 8), dtype=bool))
    for ref in (np.zeros((6, 1)), np.zeros((6, 2))[:, :1]):    # one reference, and a chunk's view of per-pose ones
        solve_rows(cf, ci, T[None], ref, 1e-9, np.empty((1, NF)), np.empty((1, NB), dtype=bool),
                   np.empty(1, dtype=np.int64))


def _variants(numba):
    """One pose's 2 pi variants (:mod:`kinematics._variants_jit`): ``variants_one(q, ok, lo, hi,
    same, meas) -> (buf, branch)``."""
    from ._variants_jit import variants_one
    return variants_one


def _warm_variants(variants_one) -> None:
    import numpy as np
    for ok in (np.ones(8, dtype=bool), np.ones((2, 8), dtype=bool)[1]):   # an array, a row of the solver's flags
        variants_one(np.zeros((8, 6)), ok, np.full(6, -1.0), np.ones(6), 1e-9, np.zeros((14, 6))[10:].reshape(8, 3))
        variants_one(np.zeros((14, 6))[:8], ok, np.full(6, -1.0), np.ones(6), 1e-9, np.zeros((8, 3)))


#: name -> builder(numba) of each kernel; :data:`_WARM`: name -> a first call on a tiny input
KERNELS: dict[str, Callable] = {"minplus": _minplus, "pairwise": _pairwise, "spherical_ik": _spherical_ik,
                                 "variants": _variants}
_WARM: dict[str, Callable] = {"minplus": _warm_minplus, "pairwise": _warm_pairwise, "spherical_ik": _warm_spherical_ik,
                              "variants": _warm_variants}


def register(name: str, builder: Callable, warm: Callable | None = None) -> None:
    """Add a kernel of a package above this one (the planner's time-law sampler): ``builder(numba)``
    builds it, ``warm(kernel)`` calls it once on the layouts its callers pass. :func:`enable`
    loads every kernel registered by then (the service's workers import the time laws first)."""
    KERNELS[name] = builder
    if warm is not None:
        _WARM[name] = warm

__all__ = ["ENV", "AccelError", "setting", "describe", "installed", "enable", "why_off", "disable", "active", "kernel", "register", "KERNELS"]
