"""``mechanics.lane_math``'s exp, expm1 and log against long-double references.

The material kernel and its one-point reference loop both take these functions, so the
lane tests stay bitwise; this is where their accuracy is checked: at most 2 ulp from the
exact value (the long double's result, 11 more bits than a double, stands in for it) over
dense samples of the ranges the update uses and far beyond, and numpy's values for the special
arguments (zeros, infinities, NaN, negative numbers for log, beyond the range for exp).
"""

import numpy as np
import pytest
from numba import njit

from smpvisco.mechanics import lane_math

ULP_BOUND = 2.0


@njit(error_model="numpy")
def _apply(which, x):
    out = np.empty_like(x)
    for i in range(x.size):
        if which == 0:
            out[i] = lane_math.exp(x[i])
        elif which == 1:
            out[i] = lane_math.expm1(x[i])
        else:
            out[i] = lane_math.log(x[i])
    return out


FUNCTIONS = {"exp": (0, np.exp), "expm1": (1, np.expm1), "log": (2, np.log)}


def _samples(name):
    rng = np.random.default_rng(5)
    if name == "log":
        return np.concatenate(
            [
                10.0 ** rng.uniform(-320, 308, 20000),
                rng.uniform(0.5, 2.0, 20000),
                1.0 + rng.uniform(-1e-6, 1e-6, 5000),
                np.nextafter(np.sqrt([0.5, 2.0]), [0.0, 0.0]),
                np.sqrt([0.5, 2.0]),
                [5e-324, 2.2250738585072014e-308, 1.0, np.finfo(float).max],
            ]
        )
    low = -707.0 if name == "exp" else -40.0
    return np.concatenate(
        [
            rng.uniform(low, 709.0, 20000),
            rng.uniform(-2.0, 2.0, 20000),
            rng.uniform(-1e-6, 1e-6, 5000),
            10.0 ** rng.uniform(-300, -1, 5000) * rng.choice([-1.0, 1.0], 5000),
            np.log(2.0) / 2.0 * np.array([-1.0, 1.0]),
            np.nextafter(np.log(2.0) / 2.0 * np.array([-1.0, 1.0]), 0.0),
            [-707.0, 709.0, 1e-300, -1e-300],
        ]
    )


@pytest.mark.parametrize("name", FUNCTIONS)
def test_within_two_ulp_of_the_long_double_value(name):
    which, reference = FUNCTIONS[name]
    x = _samples(name)
    exact = reference(x.astype(np.longdouble))
    got = _apply(which, x)
    ulp = np.spacing(np.abs(exact.astype(float)))
    err = np.abs((got.astype(np.longdouble) - exact).astype(float)) / ulp
    assert err.max() <= ULP_BOUND, (name, x[np.argmax(err)], err.max())


@pytest.mark.parametrize("name", FUNCTIONS)
def test_special_arguments_as_numpy(name):
    which, reference = FUNCTIONS[name]
    x = np.array([0.0, -0.0, np.inf, -np.inf, np.nan])
    x = np.concatenate([x, [-1.0, -5e-324] if name == "log" else [-800.0, 800.0]])
    with np.errstate(all="ignore"):
        expected = reference(x)
    got = _apply(which, x)
    assert np.array_equal(got, expected, equal_nan=True)
    assert np.array_equal(np.signbit(got), np.signbit(expected))
