"""Perturbed truths: an ensemble of virtual specimens drawn around one truth file.

The coverage study's ensemble mode (``uncertainty.coverage.truths: ensemble``) judges its
bands over materials rather than over noise on one material: :func:`perturbed_truth` draws
member k of the ensemble, :func:`truth_parameters` reports what was drawn.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd

from smpvisco.identification.dma import transition_metrics
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.synthetic.truth_file import VirtualSpecimen, sweep_temperatures
from smpvisco.synthetic.truth_response import centres_widths_weights, dynamic_moduli


def _scaled_shift(shift, factor: float, T_ref: float):
    """log10 a -> factor (log10 a - log10 a(T_ref)) + log10 a(T_ref), exactly, for every
    kind a truth file may hold (truth.schema.yaml): the cubic's constant keeps a(T_ref);
    WLF's C1 and Arrhenius' Ea scale about the law's own reference, where log10 a = 0,
    which is the same relative to T_ref; the piecewise law (Arrhenius below T_g, WLF
    above, each branch 0 at T_g: ``function_tg.PiecewiseLaw``) is linear in Ea below T_g
    and in C1 above, so Ea and C1 scale together, T_g, C2 and its T_ref kept: the law stays
    continuous at T_g, its kink where it was, and the slope ratio across T_g the same.
    Any other kind raises rather than be replaced by another law."""
    if shift.kind == "polynomial":
        c = factor * np.asarray(shift.coefficients, dtype=float)
        c[-1] += (1.0 - factor) * float(shift.log10a(T_ref))
        return ShiftFunction.polynomial(c)
    if shift.kind == "wlf":
        return ShiftFunction.wlf(factor * shift.C1, shift.C2, shift.T_ref)
    if shift.kind == "arrhenius":
        return ShiftFunction.arrhenius(factor * shift.Ea, shift.T_ref)
    if shift.kind == "piecewise":
        return replace(shift, Ea=factor * shift.Ea, C1=factor * shift.C1)
    raise ValueError(f"perturbed_truth: cannot scale a {shift.kind!r} shift law")


def visited_temperatures(spec: VirtualSpecimen) -> np.ndarray:
    """Every temperature the virtual instrument visits, 1 degC apart or finer."""
    T = [*spec.protocol.temperatures, spec.sweep.T_start, spec.sweep.T_end]
    lo, hi = min(T), max(T)
    return np.linspace(lo, hi, max(int(hi - lo), 1) + 1)


def perturbed_truth(
    spec: VirtualSpecimen, perturbation: dict, index: int, *, max_draws: int = 100
) -> VirtualSpecimen:
    """A truth drawn around ``spec``: one member of an ensemble of virtual specimens.

    The coverage study's ensemble mode (``uncertainty.coverage.truths: ensemble``) judges
    its bands over materials rather than over noise on one material. Draws come from
    ``numpy.random.default_rng([perturbation["seed"], index])``, in this order per
    attempt: one standard normal per process for the centres, one per process for the
    widths, one per process for the weights, one for E_inf and one for the shift:

    * centre_k + centre_sd_decades z (decades of tau);
    * width_k exp(width_log_sd z);
    * weight_k exp(weight_log_sd z), renormalised to add up to 1 (a single process keeps
      weight 1);
    * E_inf exp(E_inf_log_sd z) (E_neq_total, hence E_glassy - E_inf and kappa, kept);
    * log10 a(T) - log10 a(T_ref) scaled by 1 + shift_relative_sd z (a piecewise law:
      its Ea and C1 by that factor, T_g and C2 kept, :func:`_scaled_shift`); in a
      thermorheologically complex truth every process's own law by the same factor.

    Widths, weights and E_inf stay positive by construction (so the spectrum's mass does).
    A draw is rejected, and the next one from the same generator taken (so the result
    depends on the seed and index only), when its shift is not strictly decreasing over
    the temperatures the instrument visits (a factor 1 + s z <= 0, or a WLF singularity),
    or when its temperature sweep shows no distinct tan d peak of the glass transition
    (``peak_at_sweep_edge`` of ``smpvisco.identification.dma.transition_metrics``): a
    specimen whose transition merges into the flow's rise is not the material whose
    transition the study identifies (docs/uncertainty.md: how often that happens).

    Parameters
    ----------
    spec : VirtualSpecimen
        The shipped truth (:func:`load_truth`).
    perturbation : dict
        ``seed``, ``centre_sd_decades``, ``width_log_sd``, ``weight_log_sd``,
        ``E_inf_log_sd``, ``shift_relative_sd`` (``uncertainty.coverage.truth_perturbation``).
    index : int
        Member of the ensemble (the coverage realisation).
    max_draws : int
        Attempts before giving up (a spread so large that the shift's slope changes sign).

    Returns
    -------
    VirtualSpecimen
        The drawn truth; protocol, noise, seed and Poisson's ratios those of ``spec``.
    """
    rng = np.random.default_rng([int(perturbation["seed"]), int(index)])
    visited = visited_temperatures(spec)
    for _ in range(int(max_draws)):
        drawn = _draw_truth(spec, perturbation, rng)
        if drawn is None or not all(_decreasing(law, visited) for law, _ in drawn.shift_groups()):
            continue
        if _distinct_transition(drawn):
            return drawn
    raise ValueError(
        f"perturbed_truth: no draw in {max_draws} with a shift decreasing over "
        f"{visited[0]:g}-{visited[-1]:g} degC and a distinct tan d peak in the sweep"
    )


def _distinct_transition(spec: VirtualSpecimen) -> bool:
    """Does the truth's temperature sweep show its glass transition as a distinct tan d peak
    (``smpvisco.identification.dma.transition_metrics``), not only the flow's rise?"""
    T = sweep_temperatures(spec.sweep)
    storage, loss = dynamic_moduli(spec, 2.0 * math.pi * spec.sweep.frequency, T)
    frame = pd.DataFrame({"temperature_C": T, "tan_delta": np.asarray(loss) / storage})
    return not transition_metrics(frame)["peak_at_sweep_edge"]


def _draw_truth(spec: VirtualSpecimen, p: dict, rng) -> VirtualSpecimen | None:
    """One attempt of :func:`perturbed_truth` (None: the shift's scale factor is <= 0)."""
    c, w, m = centres_widths_weights(spec)
    centres = c + float(p["centre_sd_decades"]) * rng.standard_normal(c.size)
    widths = w * np.exp(float(p["width_log_sd"]) * rng.standard_normal(w.size))
    weights = m * np.exp(float(p["weight_log_sd"]) * rng.standard_normal(m.size))
    E_inf = spec.E_inf * math.exp(float(p["E_inf_log_sd"]) * rng.standard_normal())
    factor = 1.0 + float(p["shift_relative_sd"]) * rng.standard_normal()
    if factor <= 0:
        return None
    weights = weights / weights.sum()
    processes = tuple(
        replace(
            proc,
            center_log10_tau=float(ci),
            width_decades=float(wi),
            weight=float(mi),
            shift=None if proc.shift is None else _scaled_shift(proc.shift, factor, spec.T_ref),
        )
        for proc, ci, wi, mi in zip(spec.processes, centres, widths, weights, strict=True)
    )
    shift = None if spec.shift is None else _scaled_shift(spec.shift, factor, spec.T_ref)
    return replace(spec, shift=shift, E_inf=float(E_inf), processes=processes)


def _decreasing(shift: ShiftFunction, temperatures) -> bool:
    """Is log10 a finite and strictly decreasing at every one of ``temperatures``?"""
    try:
        slope = np.asarray(shift.dlog10a_dT(temperatures), dtype=float)
        values = np.asarray(shift.log10a(temperatures), dtype=float)  # WLF: raises below
    except ValueError:  # its singularity
        return False
    return bool(np.all(slope < 0) and np.all(np.isfinite(values)))


def truth_parameters(spec: VirtualSpecimen) -> dict:
    """The drawn parameters of a truth, JSON-ready (what :func:`perturbed_truth` changes).

    Parameters
    ----------
    spec : VirtualSpecimen

    Returns
    -------
    dict
        ``E_inf_MPa``, ``shift`` (ShiftFunction dict; None for a thermorheologically
        complex truth) and per process its ``name``, ``center_log10_tau``,
        ``width_decades``, ``weight`` and, in a complex truth, its own ``shift``.
    """
    return {
        "E_inf_MPa": spec.E_inf,
        "shift": None if spec.shift is None else spec.shift.to_dict(),
        "processes": [
            {
                "name": p.name,
                "center_log10_tau": p.center_log10_tau,
                "width_decades": p.width_decades,
                "weight": p.weight,
                **({} if p.shift is None else {"shift": p.shift.to_dict()}),
            }
            for p in spec.processes
        ],
    }
