"""Tests of benchmarks/coverage_bound_anatomy.py: the coverage of a total band under other
widenings, on hand-built records whose answers are counted by hand."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _records(errors, widening, noise_margin, halfwidth):
    """One record per row: a curve ``q`` with the given per-point values."""
    return [
        {
            "point_error": {"q": list(e)},
            "total_error": {"q": list(w)},
            "margin": {"q": {"noise_90": list(m), "total_90": list(np.add(m, w))}},
            "band_halfwidth_90": {"q": list(h)},
        }
        for e, w, m, h in zip(errors, widening, noise_margin, halfwidth, strict=True)
    ]


def test_anatomy_counts_each_widening_and_the_bound_columns():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from coverage_bound_anatomy import anatomy

    # point 0: a bias of 1.0 with errors 0.9 / 1.1 / 1.0 / 1.0 (SD 0.0816: bias-dominated);
    # point 1: errors of either sign about 0 (noise-dominated)
    errors = [[0.9, 0.1], [1.1, -0.1], [1.0, 0.2], [1.0, -0.2]]
    widening = [[0.5, 0.0], [1.2, 0.0], [2.0, 0.3], [1.0, 0.3]]
    noise = [[-0.8, 0.05], [-1.1, -0.05], [-0.9, 0.1], [-1.05, -0.02]]
    half = [[0.1, 0.2], [0.1, 0.2], [0.1, 0.2], [0.1, 0.2]]
    a = anatomy(_records(errors, widening, noise, half), "q")
    # noise band: covered where the noise margin >= 0: 2 of 8
    assert a["noise"] == pytest.approx(2 / 8)
    # exact deterministic error |mean error| = 1.0 at point 0 (margins 0.2, -0.1, 0.1,
    # -0.05 -> 2), 0.0 at point 1 (as the noise band: 2): 4 of 8
    assert a["exact_bias"] == pytest.approx(4 / 8)
    # as judged: point 0 -0.3, 0.1, 1.1, -0.05 -> 2; point 1 0.05, -0.05, 0.4, 0.28 -> 3
    assert a["recorded"] == pytest.approx(5 / 8)
    assert (a["bias_dominated"], a["points"]) == (1, 2)
    # tightness at point 0: 0.9 / 0.5, 1.1 / 1.2, 1.0 / 2.0, 1.0 / 1.0 -> median of
    # (0.5, 0.9167, 1.0, 1.8) = 0.9583
    assert a["tightness"] == pytest.approx((1.1 / 1.2 + 1.0) / 2)
    sd0 = np.std([0.9, 1.1, 1.0, 1.0], ddof=1)
    assert a["h_over_sd"] == pytest.approx(0.1 / sd0)
    assert a["w_over_sd"] == pytest.approx(np.mean([0.5, 1.2, 2.0, 1.0]) / sd0)
