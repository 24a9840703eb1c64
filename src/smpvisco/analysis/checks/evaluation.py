"""Recovered against truth: how well the identification chain recovers a virtual specimen.

This is an *evaluation* step, not analysis: it is the only place besides the tests and the
report that reads a truth file (``data/reference/*.yaml``), and nothing downstream of the
identification reads its output.

Conventions. The recovered shift factors are referenced to T_ref (log10 a(T_ref) = 0 by
construction of the shifting), whereas a truth shift may not vanish there (the paper's
eq. 10 gives -0.09 at 160 degC). The recovered master curve is therefore the truth modulus
*at T_ref*, ``E_truth(t, T=T_ref)``, and the recovered log10 a(T) estimates
``log10 a_truth(T) - log10 a_truth(T_ref)``. Both the offset-removed ("relative") and the
raw ("absolute") differences are reported.
"""

from __future__ import annotations

import numpy as np

from smpvisco.identification.dma import tan_delta_peak, transition_metrics
from smpvisco.synthetic import truth_response


def _rms(x) -> float:
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x**2)))


# what a complex truth lacks for the checks that compare against its one law
NO_SINGLE_LAW = (
    "it has no single log10 a(T) or spectrum at T_ref to recover; judge its E(t), E' and "
    "tan d instead (benchmarks/coverage_complex.py)"
)


def shift_vs_truth(spec, factors, shift_function, T_ref: float) -> dict:
    law = spec.single_shift("shift_vs_truth", NO_SINGLE_LAW)
    T = factors["temperature_C"].to_numpy()
    recovered = factors["log10_aT"].to_numpy()
    truth = law.log10a(T)
    offset = float(law.log10a(T_ref))
    relative = recovered - (truth - offset)
    absolute = recovered - truth
    T_line = np.linspace(T.min(), T.max(), 200)
    fit_gap = shift_function.log10a(T_line) - (law.log10a(T_line) - offset)
    sigma = factors["log10_aT_std"].to_numpy()
    z = np.divide(relative, sigma, out=np.zeros_like(relative), where=sigma > 0)
    return {
        "T_ref_C": float(T_ref),
        "truth_log10a_at_T_ref": offset,
        "rms_relative": _rms(relative),
        "max_abs_relative": float(np.max(np.abs(relative))),
        "rms_absolute": _rms(absolute),
        "max_abs_absolute": float(np.max(np.abs(absolute))),
        "fit_max_abs_relative": float(np.max(np.abs(fit_gap))),
        "z_rms": _rms(z[sigma > 0]),
    }


def modulus_vs_truth(spec, series, log10_t_span) -> dict:
    """The discrete model's E(t) against the truth at T_ref over the master-curve span."""
    t = np.logspace(*log10_t_span, 400)
    truth = truth_response.relaxation_modulus(spec, t, T=series.T_ref)
    d = np.log10(series.relaxation_modulus(t)) - np.log10(truth)
    t_max = 10.0 ** log10_t_span[1]
    return {
        "prony_rms_log10E": _rms(d),
        "prony_max_log10E": float(np.max(np.abs(d))),
        "E_eq": series.E_eq,
        "truth_E_inf": spec.E_inf,
        "truth_E_at_t_max": float(truth_response.relaxation_modulus(spec, t_max, T=series.T_ref)),
        "E_eq_rel_to_E_at_t_max": series.E_eq
        / float(truth_response.relaxation_modulus(spec, t_max, T=series.T_ref))
        - 1.0,
        "kappa": series.kappa,
        "truth_kappa": spec.kappa,
        "kappa_rel": series.kappa / spec.kappa - 1.0,
        "truth_G_eq_of_E_inf": spec.E_inf / (2.0 * (1.0 + spec.nu_r)),
    }


def spectrum_vs_truth(spec, spectrum_frame, T_ref: float, interior_margin_decades=1.0) -> dict:
    """Cumulative spectrum H of each route against the truth H at T_ref (interior of the grid).

    At T_ref the truth relaxation times are tau * a_truth(T_ref), so H_truth is evaluated at
    tau / a_truth(T_ref).
    """
    a_ref = float(spec.single_shift("spectrum_vs_truth", NO_SINGLE_LAW).a(T_ref))
    out = {}
    for route, part in spectrum_frame.groupby("route"):
        tau = part["tau_s"].to_numpy()
        lo, hi = (
            np.log10(tau.min()) + interior_margin_decades,
            np.log10(tau.max()) - (interior_margin_decades),
        )
        inside = (np.log10(tau) >= lo) & (np.log10(tau) <= hi)
        truth = truth_response.cumulative_spectrum(spec, tau[inside] / a_ref)
        d = np.log10(part["H_MPa"].to_numpy()[inside]) - np.log10(truth)
        out[route] = {"max_abs_log10H": float(np.max(np.abs(d))), "rms_log10H": _rms(d)}
    return out


def sweep_vs_truth(spec, sweep_frame, frequency_hz: float, column_suffix: str = "") -> dict:
    T = sweep_frame["temperature_C"].to_numpy()
    E1, E2 = truth_response.dynamic_moduli(spec, 2.0 * np.pi * frequency_hz, T)
    rel = sweep_frame[f"storage_MPa{column_suffix}"].to_numpy() / E1 - 1.0
    truth_frame = sweep_frame[["temperature_C"]].assign(tan_delta=E2 / E1)
    predicted = sweep_frame[["temperature_C"]].assign(
        tan_delta=sweep_frame[f"tan_delta{column_suffix}"].to_numpy()
    )
    return {
        "storage_max_rel_error": float(np.max(np.abs(rel))),
        "storage_rms_rel_error": _rms(rel),
        "truth_tan_delta_peak_C": tan_delta_peak(truth_frame, source="truth")[0],
        # no distinct peak in the range: the maximum is at an edge (a monotone tan d)
        "truth_tan_delta_peak_at_sweep_edge": bool(
            transition_metrics(truth_frame, source="truth")["peak_at_sweep_edge"]
        ),
        "predicted_tan_delta_peak_C": tan_delta_peak(predicted, source="prediction")[0],
    }
