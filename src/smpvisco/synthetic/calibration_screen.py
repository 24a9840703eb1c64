"""Stage 1 of the calibration: a screen of candidate spectra on the truth's own numbers.

The chain of :func:`smpvisco.synthetic.dma_numbers.measure` costs about 2 s of CPU per
candidate; the screen ranks thousands of shapes drawn around a first guess by a proxy that
costs about 10 ms: G_eq and kappa by the paper's rules at the instrument's extremes and the
transition by the report's rule on the truth's exact sweep, without identification. The
proxy is a few degC off the measured transition (the identified card smooths the spectrum),
so the least squares of :mod:`smpvisco.synthetic.calibration` measures the best few and
starts from the best measured one.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification import dma
from smpvisco.synthetic import truth_response
from smpvisco.synthetic.dma_numbers import (
    RESIDUAL_SCALES,
    Targets,
    from_coordinates,
    kappa_constraint,
    to_coordinates,
)

# The screen draws shapes around the first guess: each centre within +-5 decades, each width
# times 0.2-2 (log-uniform), each weight ratio to the first process times e^-2.5..e^+1.5;
# wide enough to hold the shipped truth's neighbours that put the transition at 50-140 degC
# (found by trying), narrow enough that every draw is still one glass transition plus a
# slower process inside the 25-decade window of the relaxation segments.
SCREEN_CENTRE_DECADES = 5.0
SCREEN_WIDTH_FACTORS = (0.2, 2.0)
SCREEN_LOG_WEIGHT = (-2.5, 1.5)
# the screen's quadrature step (decades of tau): coarser than the generator's 0.05, as a
# screen only ranks candidates; the least squares after it uses the generator's own step
SCREEN_QUAD_STEP = 0.1


def truth_numbers(spec, cfg: dict) -> dict:
    """Claims 1 and 3 read off the truth itself, without identification: G_eq and kappa by
    the paper's rules at the instrument's extremes (E at the end of the hottest segment, E
    at the first kept time of the coldest; kappa from their difference, E_neq, and its
    error against the truth's), the transition by ``dma.transition_metrics``
    on the truth's exact 1 Hz sweep. A proxy of :func:`measure` (a few degC off it)."""
    p, d, ing = spec.protocol, cfg["dma"], cfg["ingest"]
    t_first = max(ing["trim_rise_times"] * p.rise_time, ing["min_time_s"])
    E_min = float(
        truth_response.relaxation_modulus(spec, [p.record_length], max(p.temperatures))[0]
    )
    E_max = float(truth_response.relaxation_modulus(spec, [t_first], min(p.temperatures))[0])
    T_min = d["T_min"] if d.get("T_min") is not None else min(p.temperatures)
    T_max = d["T_max"] if d.get("T_max") is not None else max(p.temperatures)
    T = dma.temperature_grid(T_min, T_max, d["dT"])
    E1, E2 = truth_response.dynamic_moduli(
        spec, 2.0 * math.pi * d["frequency_hz"], T, SCREEN_QUAD_STEP
    )
    tr = dma.transition_metrics(
        _frame(T, E2 / E1),
        fraction=d["transition_fraction"],
        min_prominence=d["min_prominence"],
    )
    return {
        "G_eq": E_min / (2.0 * (1.0 + spec.nu_r)),
        "kappa": (E_max - E_min) / (3.0 * (1.0 - 2.0 * spec.nu_g)),
        "onset_C": float(tr["onset_C"]),
        "end_C": float(tr["end_C"]),
        "kappa_vs_truth": (E_max - E_min) / spec.E_neq_total - 1.0,
    }


def _frame(T, tan):
    return pd.DataFrame({"temperature_C": T, "tan_delta": tan})


def screen(template, cfg: dict, targets: Targets, draws: int, seed: int = 0, keep: int = 1):
    """The ``keep`` draws (module constants ``SCREEN_*``) whose truth numbers come closest
    to the targets in the residual norm of claims 1 and 3 and the kappa constraint
    (``dma_numbers.kappa_constraint``), best first, as (norm, truth)
    pairs; E_inf and E_neq_total are scaled in each draw so that the truth's G_eq and kappa
    are the paper's (both are linear in them)."""
    rng = np.random.default_rng(seed)
    x0 = to_coordinates(template)
    k = len(template.processes)
    keys = ("G_eq", "kappa", "onset_C", "end_C")
    scales = np.array([RESIDUAL_SCALES[key] for key in keys])
    ranked = []
    for _ in range(int(draws)):
        x = x0.copy()
        x[2 : 2 + 2 * k : 2] += rng.uniform(-SCREEN_CENTRE_DECADES, SCREEN_CENTRE_DECADES, k)
        x[3 : 3 + 2 * k : 2] += rng.uniform(*np.log10(SCREEN_WIDTH_FACTORS), k)
        x[2 + 2 * k :] += rng.uniform(*SCREEN_LOG_WEIGHT, k - 1)
        spec = scaled_moduli(from_coordinates(x, template), targets, cfg)
        if spec is None:
            continue
        try:
            got = truth_numbers(spec, cfg)
        except (InputError, ValueError):
            continue
        gaps = [
            got[key] / getattr(targets, key) - 1.0
            if key in ("G_eq", "kappa")
            else got[key] - getattr(targets, key)
            for key in keys
        ]
        norm = float(np.sum((np.asarray(gaps) / scales) ** 2))
        norm += kappa_constraint(got["kappa_vs_truth"]) ** 2
        if math.isfinite(norm):
            ranked.append((norm, len(ranked), spec))
    return [(norm, spec) for norm, _, spec in sorted(ranked)[: int(keep)]]


def scaled_moduli(spec, targets: Targets, cfg: dict):
    """``spec`` with E_inf and E_neq_total solving the two linear equations "truth G_eq and
    kappa by the paper's rules = the targets" (None if E_inf would not be positive)."""
    unit = replace(spec, E_inf=0.0, E_neq_total=1.0)
    p, ing = spec.protocol, cfg["ingest"]
    t_first = max(ing["trim_rise_times"] * p.rise_time, ing["min_time_s"])
    relaxed = float(
        truth_response.relaxation_modulus(unit, [p.record_length], max(p.temperatures))[0]
    )
    glassy = float(truth_response.relaxation_modulus(unit, [t_first], min(p.temperatures))[0])
    E_min = targets.G_eq * 2.0 * (1.0 + spec.nu_r)
    E_max = E_min + targets.kappa * 3.0 * (1.0 - 2.0 * spec.nu_g)
    # E_min = E_inf + E_neq relaxed, E_max = E_inf + E_neq glassy
    E_neq = (E_max - E_min) / (glassy - relaxed)
    E_inf = E_min - E_neq * relaxed
    if not (E_inf > 0 and E_neq > 0):
        return None
    return replace(spec, E_inf=float(E_inf), E_neq_total=float(E_neq))
