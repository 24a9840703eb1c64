"""decay(x) is np.exp(-x) to the last bit, underflowing arguments included."""

from __future__ import annotations

import numpy as np
import pytest

from smpvisco.identification.decay import decay


@pytest.mark.parametrize("seed", range(4))
def test_prony_designs_are_numpys_exp_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    t = 10.0 ** rng.uniform(-6.0, 12.0, 300)
    tau = 10.0 ** np.linspace(11.0, -5.0, 1 + 10 * (seed + 1))
    ratio = t[:, None] / tau[None, :]  # most entries far beyond the underflow
    np.testing.assert_array_equal(decay(ratio), np.exp(-t[:, None] / tau[None, :]))


def test_edges_of_the_underflow_and_special_values():
    x = np.concatenate(
        [
            np.linspace(700.0, 760.0, 6001),  # subnormal results and the switch at 750
            [0.0, -0.0, 1e-300, -5.0, np.inf, -np.inf, np.nan, 745.13, 745.14, 750.0],
        ]
    )
    with np.errstate(over="ignore", under="ignore"):
        np.testing.assert_array_equal(decay(x), np.exp(-x))
    assert decay(np.empty((0, 3))).shape == (0, 3)
    assert decay(3.0).shape == ()
