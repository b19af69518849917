"""A capillary law that is not the project's, to check that every consumer of the law
registry sees a new law or refuses it (tests/test_law_registry.py).

F(S) = F_c / (1 + S / l), F_c = 2 pi R gamma cos(theta), l = sqrt(V / R): plain
arithmetic, slope -F_c / (l (1 + S/l)^2). compiles=False: the fast engine, whose kernel
was built from the registry before, must refuse it.
"""
import math

import numpy as np

import capillary

NAME = "dummy-hyperbolic"


def contact(V, R, theta, gamma):
    return 2 * math.pi * R * gamma * math.cos(theta)


def length(V, R):
    return math.sqrt(V / R)


def expected_force(S, V, R, theta, gamma):
    """The law, written here independently of the record below."""
    return contact(V, R, theta, gamma) / (1.0 + np.asarray(S, float) / length(V, R))


def _prepare(V, R, theta, gamma, _table):
    c = np.zeros(capillary.N_COEFFS)
    c[:2] = contact(V, R, theta, gamma), length(V, R)
    return c, c[0]


def _force(S, c, table):
    return c[0] / (1.0 + S / c[1])


def _slope(S, c, table, V, R, theta, gamma):
    d = 1.0 + S / c[1]
    return -c[0] / (c[1] * d * d)


def law(compiles=False):
    return capillary.Law(NAME, "a hyperbolic test law", "tab:olive", _prepare, _force, _slope,
                         bitwise=True, compiles=compiles)


def register(compiles=False):
    """Register the law (once per process); returns its code."""
    if NAME in capillary.names():
        return capillary.code(NAME)
    return capillary.register(law(compiles))
