"""Per-chain work cached by value, and straight-line Python for one chain's constants.

:func:`by_value`: what is derived from a chain (solver constants, its plain-float lists) kept by
the chain's numbers (:func:`chain_key`), not by the chain object: the service builds a new
chain for every request that gives a tool (``RobotSpec.with_tool``), and deriving a spherical
chain's constants took ~0.4 ms, four times its single-pose IK.

:func:`compiled`: the single-pose paths' hot loops written out.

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


_VALUES: dict = {}
#: Derived values kept by :func:`by_value` (one per kind and distinct chain); beyond it the
#: cache starts again.
MAX_VALUES = 512

#: The fields of a :class:`~kinematics.chain.Chain` that its derived values may depend on (all
#: of its numbers; not its name or joint names, which only messages use).
_KEY_FIELDS = ("b", "theta_offset", "a", "alpha", "T_base_0", "T_flange_tcp", "joint_map", "lower", "upper")


def chain_key(chain) -> tuple:
    """The chain's numbers as a hashable value (their bytes), kept on the frozen chain: equal
    for two chains exactly when every number is equal bit for bit."""
    key = chain.__dict__.get("_value_key")
    if key is None:
        key = tuple(getattr(chain, f).tobytes() for f in _KEY_FIELDS)
        object.__setattr__(chain, "_value_key", key)   # a cache on the frozen chain, like cached_property
    return key


def by_value(kind: str, chain, make: Callable):
    """``make(chain)``, once per ``kind`` and set of chain numbers (:func:`chain_key`): a
    deterministic function of those numbers gives the same value for every chain that has them.
    An exception (a chain ``make`` refuses, its message naming this chain) is not kept."""
    key = (kind, chain_key(chain))
    out = _VALUES.get(key)
    if out is None:
        out = make(chain)
        if len(_VALUES) >= MAX_VALUES:
            _VALUES.clear()
        _VALUES[key] = out
    return out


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


__all__ = ["by_value", "chain_key", "compiled", "lit", "MAX_COMPILED", "MAX_VALUES"]
