"""Straight-line Python for one chain's constants: the single-pose paths' hot loops written out.

The single-pose IK, its FK guard and its 2*pi variants run one pose at a time, where Python's
cost per operation, per loop step and per call decides the time. For a given chain, the
branches those loops take depend only on constants (the D-H rows, the joint map, the limits),
so each is written out once as source with the constants as literals and compiled
(:func:`compiled`): the same operations on the same values in the same order, without the
loops, the tests of constants and the calls. The generated code is cached by the values it
depends on, not by the chain object: the service builds a new chain for every request that
names a robot, and compiling costs milliseconds.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable

_CACHE: dict = {}
#: Compiled functions kept (one per distinct set of constants and kind of code); beyond it the
#: cache starts again (a robot library has tens of robots).
MAX_COMPILED = 512


def lit(v: float) -> str:
    """A float as a source literal that reads back as the same float (negatives parenthesised)."""
    r = repr(float(v))
    return f"({r})" if r.startswith("-") else r


def compiled(key: Hashable, source: Callable[[], str], names: tuple[str, ...], env: dict, label: str):
    """The functions ``names`` defined by ``source()`` (compiled with the globals ``env``), once
    per ``key``: the values the source depends on. One function for one name, else a tuple."""
    out = _CACHE.get(key)
    if out is None:
        if len(_CACHE) >= MAX_COMPILED:
            _CACHE.clear()
        glb = dict(env)
        exec(compile(source(), f"<{label}>", "exec"), glb)
        out = glb[names[0]] if len(names) == 1 else tuple(glb[n] for n in names)
        _CACHE[key] = out
    return out


__all__ = ["compiled", "lit", "MAX_COMPILED"]
