"""The compiled variants (kinematics._variants_jit, on with kinematics.accel) against the plain
float path they replace and the old code kept verbatim: the same joint vectors, branches,
measures and labels, byte for byte, for every solvable library robot (their limits: J1/J6 of
720 deg, UR's +-360 deg on every joint), on random, singular, limit and stretched poses, from
the compiled solver's answers and from the numpy paths' ones."""

from __future__ import annotations

import numpy as np
import pytest

import _single_reference as ref
import kinematics
from conftest import SOLVABLE, SPHERICAL, load
from test_single_reference import assert_same_variants, cases, tooled



@pytest.mark.parametrize("name", SOLVABLE)
def test_compiled_variants_are_the_old_variants(kernels, name):
    robot = load(name)
    if name in SPHERICAL:
        cs = cases(robot, 120, 71)
    else:                        # (cases() needs the spherical class's singular poses)
        rng = np.random.default_rng(71)
        qs = rng.uniform(robot.lower - 0.3, robot.upper + 0.3, (40, 6))
        cs = [(robot.chain, T, None if i % 2 else qs[-1 - i]) for i, T in enumerate(kinematics.fk(robot, qs))]
    for chain, T, q_ref in cs:
        kernels(False)
        sol_numpy = kinematics.ik(chain, T, q_ref=q_ref, check=True)
        want = ref.variants_one(chain, ref.ik_one(chain, T, q_ref=q_ref, check=True)) if name in SPHERICAL else \
            kinematics.variants(chain, sol_numpy)
        kernels(True)
        sol = kinematics.ik(chain, T, q_ref=q_ref, check=True)
        assert_same_variants(kinematics.variants(chain, sol), want)          # from the compiled solver's answer
        assert_same_variants(kinematics.variants(chain, sol_numpy), want)    # from the numpy path's answer


@pytest.mark.parametrize("tool", [137.5, "tilted"])
def test_compiled_variants_with_tools(kernels, tool):
    robot = tooled(load("lai6r"), tool)
    for chain, T, q_ref in cases(robot, 60, 73):
        kernels(False)
        want = kinematics.variants(chain, kinematics.ik(chain, T, q_ref=q_ref, check=True))
        kernels(True)
        assert_same_variants(kinematics.variants(chain, kinematics.ik(chain, T, q_ref=q_ref, check=True)), want)
