"""Time-temperature superposition: automatic horizontal shifting of isothermal segments.

The master curve at T_ref is E(t_r) (paper Sec. 2.1.1, Fig. 1a; shift function eq. 10,
Fig. 2). No shift factor is entered by hand; they follow from the data: the neighbour
pairs' shifts (pair mismatch and estimating equation:
:mod:`smpvisco.identification.shift.curves`) are summed along the chain and re-referenced
to T_ref (:mod:`smpvisco.identification.shift.pairs`), and the shift laws are fitted to
the factors (:mod:`smpvisco.identification.shift.laws`).

Start (bootstrap replicates).  Where a segment hardly relaxes (the glassy end), the
mismatch is nearly flat in d, and the grid scan's minimum of the mean squared residual
is decided by noise; at the smallest overlaps (``min_overlap_points`` of each) the mean of
a handful of residuals is small by chance.  A bootstrap replicate carries its data's noise
plus its own draw, twice the variance about the truth, and there the scan lands at the
edge of the overlap range where the data's does not (virtual acrylate, 40/45 degC pair:
the data's scan within 0.2 decades of the truth in 20 of 20 realisations, replicates 1.5
decades off in up to half of them).  ``start_log10_aT`` (the data's chain factors) lets a
replicate's pairs start Newton in the data's minimum instead.

Chain and reference.  log10 a of the segment nearest T_ref is 0; the others are sums of
the neighbour shifts d along the chain.  If T_ref is not a segment temperature (farther
than ``reference_tolerance_C``), the data are re-referenced: the local cubic through the
segments nearest T_ref is fitted to the chain, and its value at T_ref is subtracted from
all log10 aT, so that the refitted shift function is 0 at T_ref.

Global refinement (``refine=True``).  All pairs (i < j, not only neighbours) that overlap
by >= ``min_overlap_points`` on each side are solved at once, W^T r(A) = 0 over all log10
aT with the reference segment fixed (Newton from the chain, overlap sets updated until
stable).  With many segments this reduces the error accumulation of the chain.

Uncertainty.  Linear error propagation of the point noise through the estimate (a
"sandwich" estimate): for W^T r(p, y) = 0, dp/dy = G = -(W^T J)^-1 W^T dr/dy and
cov p = G diag(sigma^2) G^T chi2_red.  dr/dy includes the spline weights (f_j is linear in
the points of j), so it counts correctly that every point enters several residuals, as data
and through its neighbour's interpolant.  chi2_red = sum r^2 / (M - P) rescales the assumed
noise to the mismatch actually found (as ``curve_fit`` with ``absolute_sigma=False``).
The chain covariance propagates the neighbour-shift covariance through the chain sums, the
re-referencing through its linear map.  The reported log10_aT_std is relative to T_ref.
Not included: the model error of the re-referencing polynomial at an off-grid T_ref.

Flat overlaps.  The sandwich is a curvature sigma: where both curves of a pair are flat
(a plateau) the mismatch can have a sharp local minimum while hardly rising over decades.
Each neighbour pair's shift is therefore also profiled
(:mod:`smpvisco.identification.shift.pair_profile`): the mismatch scanned over the pair's
whole shift range, the interval where it stays within the 1-dof chi-square level (noise
scaled by the pair's Birge factor). Where its half-width exceeds the sandwich sigma, the
excess variance is added to the pair's (independently per pair), so the chain's factor std
carries it, and with refinement the same excess, summed along the chain, is added to the
all-pairs covariance. Pairs whose profile reaches the end of the overlap range, has another
minimum within the noise or is far wider than the curvature sigma are flagged
(``flat_overlap`` in ``diagnostics['pairwise']``, ``metrics()['flat_overlap_pairs']``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification.shift.all_pairs import refine_all_pairs, sigma_vector
from smpvisco.identification.shift.candidates import fit_shift_laws
from smpvisco.identification.shift.curves import (
    Curve,
    curves_from_frame,
    fit_pair,
    pair_eval,
    pair_profile,
    scan_pair,
)
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.shift.laws import (
    SELECTIONS,
    ShiftFit,
    fit_metrics,
    fits_record,
    select_law,
    shift_fit_content,
)
from smpvisco.identification.shift.pair_profile import flat_pair_names, profiled_covariance
from smpvisco.identification.shift.pairs import (
    REREFERENCE_POINTS,
    chain_sums,
    fit_sigma,
    rereference,
)


@dataclass(frozen=True)
class ShiftResult:
    """Shift factors, master curve and fitted shift functions (frames sorted by T)."""

    T_ref: float
    factors: pd.DataFrame  # segment, temperature_C, log10_aT, log10_aT_std (final)
    factors_chain: pd.DataFrame  # same columns, neighbour chain only
    master_curve: pd.DataFrame  # segment, temperature_C, log10_t_reduced, log10_E
    polynomial: ShiftFit
    wlf: ShiftFit | None  # None if the WLF fit was impossible (reason in diagnostics)
    selected: str  # a key of ``fits``
    diagnostics: dict = field(default_factory=dict)
    arrhenius: ShiftFit | None = None
    selected_fit: str = "polynomial"  # the configured rule
    other_laws: dict = field(default_factory=dict)  # the laws across T_g (shift.candidates)
    # the final factors' covariance (their std is its diagonal's root): neighbours share the
    # chain's sums, which the leave-one-isotherm-out noise of a law needs (law_crossval)
    covariance: np.ndarray | None = None

    @property
    def fits(self) -> dict:
        named = {"polynomial": self.polynomial, "wlf": self.wlf, "arrhenius": self.arrhenius}
        return {**named, **self.other_laws}

    @property
    def shift_function(self) -> ShiftFunction:
        return self.fits[self.selected].function

    def shift_fit_dict(self) -> dict:
        """The ``results/mastercurve/shift_fit.json`` content (CONTRIBUTING.md)."""
        return shift_fit_content(self.fits, self.selected, self.T_ref, self.selected_fit)

    def metrics(self) -> dict:
        d = self.diagnostics
        out = {
            "n_segments": int(len(self.factors)),
            "T_ref": self.T_ref,
            **fit_metrics(self.shift_fit_dict()),
            "log10_aT_std_max": float(self.factors["log10_aT_std"].max()),
            "chain_chi2_reduced": d["chain"]["chi2_reduced"],
            "reference_on_grid": d["reference"]["on_grid"],
            "reference_offset": d["reference"]["offset"],
            "flat_overlap_pairs": flat_pair_names(d["pairwise"]),
        }
        for k, c in enumerate(self.polynomial.function.coefficients[::-1]):
            out[f"polynomial_c{k}"] = c
        if d.get("global"):
            out["global_chi2_reduced"] = d["global"]["chi2_reduced"]
            out["global_n_pairs"] = d["global"]["n_pairs"]
            out["max_abs_global_minus_chain"] = d["global"]["max_abs_minus_chain"]
        return out


def _pairwise(curves, min_points, step, source, start=None):
    """Neighbour shifts d_k = log10 a_k - log10 a_{k+1} and the rows of dd/dy; each pair's
    Newton starts from the grid scan, or from ``start`` (label -> log10 aT) when given."""
    n_data = sum(c.x.size for c in curves)
    d = np.empty(len(curves) - 1)
    G = np.zeros((d.size, n_data))
    chi2, n_res, info = 0.0, 0, []
    for k in range(d.size):
        ci, cj = curves[k], curves[k + 1]
        if not max(ci.y.min(), cj.y.min()) < min(ci.y.max(), cj.y.max()):
            raise InputError(
                source,
                f"segments {ci.label!r} ({ci.temperature:.2f} degC) and {cj.label!r} "
                f"({cj.temperature:.2f} degC) have no modulus in common: horizontal shifting "
                "between them is impossible",
            )
        if start is None:
            d0 = scan_pair(ci, cj, min_points, step, source)
        else:
            d0 = float(start[ci.label]) - float(start[cj.label])
        d[k], masks = fit_pair(ci, cj, d0, step)
        r, jac, smooth, dy, _ = pair_eval(ci, cj, d[k], masks, data_jacobian=True)
        slope = float(smooth @ jac)
        g = -(smooth @ dy) / slope if slope > 0 else np.full(dy.shape[1], np.inf)
        G[k, ci.offset : ci.offset + ci.x.size] = g[: ci.x.size]
        G[k, cj.offset : cj.offset + cj.x.size] = g[ci.x.size :]
        chi2 += float(r @ r)
        n_res += r.size
        s = math.hypot(ci.sigma, cj.sigma)
        info.append(
            {
                "cold_segment": ci.label,
                "hot_segment": cj.label,
                "cold_temperature_C": ci.temperature,
                "hot_temperature_C": cj.temperature,
                "log10_shift": float(d[k]),
                "n_points_cold": int(np.count_nonzero(masks[0])),
                "n_points_hot": int(np.count_nonzero(masks[1])),
                "overlap_decades": float(
                    min(ci.x[-1] - d[k], cj.x[-1]) - max(ci.x[0] - d[k], cj.x[0])
                ),
                "rms_residual_log10E": float(s * math.sqrt(r @ r / max(r.size, 1))),
            }
        )
    chi2_red = chi2 / max(n_res - d.size, 1)
    sig2 = sigma_vector(curves) ** 2
    with np.errstate(invalid="ignore"):
        cov_d = (G * sig2) @ G.T * chi2_red
    cov_d, extra = _profiled(
        curves, d, cov_d, info, min_points=min_points, step=step, chi2_red=chi2_red
    )
    return d, cov_d, chi2_red, info, extra


def _profiled(curves, d, cov_d, info, *, min_points, step, chi2_red):
    """Each pair's profile interval (:mod:`smpvisco.identification.shift.pair_profile`, its
    noise scaled by at least the chain's ``chi2_red``) recorded in ``info``; returns the
    pairs' covariance with the profiles' variance and the variance each pair's profile
    added."""
    profiles = [
        pair_profile(
            curves[k],
            curves[k + 1],
            float(d[k]),
            min_points=min_points,
            step=step,
            sigma=float(math.sqrt(cov_d[k, k])),
            noise_scale2=chi2_red,
        )
        for k in range(d.size)
    ]
    widened, extra = profiled_covariance(cov_d, profiles)
    for k, (entry, profile) in enumerate(zip(info, profiles, strict=True)):
        entry["log10_shift_curvature_std"] = float(math.sqrt(cov_d[k, k]))
        entry["log10_shift_std"] = float(math.sqrt(widened[k, k]))
        entry.update(profile.record())
    return widened, extra


@dataclass
class _Estimate:
    """Shift factors relative to the reference segment (and, off the grid, re-referenced)."""

    A: np.ndarray  # final log10 aT
    cov: np.ndarray
    A_chain: np.ndarray  # neighbour chain only
    cov_chain: np.ndarray
    sigma_fit: np.ndarray  # fit weights: std relative to the reference segment, floored
    chain_chi2: float
    pair_info: list
    global_info: dict | None
    offset: float = 0.0
    chain_offset: float = 0.0


def shift_segments(
    df: pd.DataFrame,
    T_ref: float,
    *,
    refine: bool = True,
    polynomial_order: int = 3,
    selected_fit: str = "polynomial",
    min_overlap_points: int = 2,
    grid_step_decades: float = 0.01,
    reference_tolerance_C: float = 0.5,
    noise=None,
    source: str = "segments",
    start_log10_aT=None,
    T_g=None,
) -> ShiftResult:
    """Shift the segments of ``df`` (``segment, temperature_C, time_s, modulus_MPa``) to T_ref.

    ``selected_fit``: ``polynomial`` | ``wlf`` | ``arrhenius`` | ``best`` (lowest AICc).
    The keyword names match the ``mastercurve`` config section, so
    ``shift_segments(df, **section)`` works.
    ``noise``: optional mapping segment -> noise of log10 E per point (default: estimated,
    see module docstring).  ``source`` names the input in error messages.
    ``start_log10_aT``: optional mapping segment -> log10 aT (any common offset) that the
    neighbour pairs start from instead of the grid scan (module docstring, "Start").
    """
    _check_options(T_ref, selected_fit, min_overlap_points, grid_step_decades)
    T_ref = float(T_ref)
    curves = curves_from_frame(df, source, noise)
    T = np.array([c.temperature for c in curves])
    ref, on_grid = _reference_segment(
        T, T_ref, order=polynomial_order, tolerance_C=reference_tolerance_C, source=source
    )
    est = _estimate_shifts(
        curves,
        ref,
        refine=refine,
        min_points=int(min_overlap_points),
        step=float(grid_step_decades),
        source=source,
        start=_start_shifts(start_log10_aT, curves, source),
    )
    if not on_grid:
        _rereference_estimate(est, T, T_ref)
    weights = 1.0 / est.sigma_fit
    laws, problems = fit_shift_laws(T, est.A, weights, T_ref=T_ref, order=polynomial_order, T_g=T_g)
    choice = select_law(laws, selected_fit)
    if laws[choice] is None:
        raise InputError(
            source,
            f"the {choice} shift function was selected but cannot be fitted: {problems[choice]}",
        )
    factors, factors_chain, master = _tables(curves, T, est)
    if est.global_info is not None:
        est.global_info["max_abs_minus_chain"] = float(np.max(np.abs(est.A - est.A_chain)))
    reference = {
        "T_ref": T_ref,
        "reference_segment": curves[ref].label,
        "reference_segment_temperature_C": float(T[ref]),
        "on_grid": bool(on_grid),
        "offset": est.offset,
        "chain_offset": est.chain_offset,
        "how": _reference_note(curves[ref], T_ref, on_grid=on_grid, offset=est.offset, n=T.size),
    }
    diagnostics = _diagnostics(
        curves, est, reference, fits_record(laws, problems, choice, selected_fit)
    )
    return ShiftResult(
        T_ref,
        factors,
        factors_chain,
        master,
        laws["polynomial"],
        laws["wlf"],
        choice,
        diagnostics,
        arrhenius=laws["arrhenius"],
        selected_fit=selected_fit,
        other_laws={k: v for k, v in laws.items() if k not in ("polynomial", "wlf", "arrhenius")},
        covariance=est.cov,
    )


def _start_shifts(start, curves, source: str) -> dict | None:
    """``start_log10_aT`` keyed by the curves' labels (as strings in the mapping too)."""
    if start is None:
        return None
    given = {str(k): float(v) for k, v in dict(start).items()}
    missing = [c.label for c in curves if str(c.label) not in given]
    if missing:
        raise InputError(source, f"no start shift for segments {missing}", "start_log10_aT")
    return {c.label: given[str(c.label)] for c in curves}


def _check_options(T_ref, selected_fit, min_overlap_points, grid_step_decades) -> None:
    if selected_fit not in SELECTIONS:
        raise InputError(
            "mastercurve options", f"unknown selection {selected_fit!r}", "selected_fit"
        )
    if not math.isfinite(float(T_ref)):
        raise InputError("mastercurve options", f"T_ref = {T_ref!r} is not finite", "T_ref")
    if int(min_overlap_points) < 1 or not grid_step_decades > 0:
        raise InputError(
            "mastercurve options",
            "min_overlap_points >= 1 and a positive grid_step_decades are required",
        )


def _reference_segment(T, T_ref: float, *, order: int, tolerance_C: float, source: str):
    """(index of the segment nearest T_ref, whether T_ref is on the segment grid)."""
    n = T.size
    if n < order + 1:
        raise InputError(
            source,
            f"{n} segments cannot determine a polynomial shift function of order {order}",
        )
    ref = int(np.argmin(np.abs(T - T_ref)))
    on_grid = abs(T[ref] - T_ref) <= tolerance_C
    if not on_grid and not (T.min() <= T_ref <= T.max()):
        raise InputError(
            "mastercurve options",
            f"T_ref = {T_ref} degC lies outside the "
            f"segment temperatures {T.min():.2f}..{T.max():.2f} degC",
            "T_ref",
        )
    return ref, on_grid


def _std(cov: np.ndarray) -> np.ndarray:
    return np.sqrt(np.clip(np.diag(cov), 0.0, None))


def _estimate_shifts(
    curves, ref: int, *, refine: bool, min_points: int, step: float, source, start=None
):
    """Neighbour chain, then (``refine``, more than two segments) the global solution."""
    d, cov_d, chain_chi2, pair_info, extra = _pairwise(curves, min_points, step, source, start)
    A_chain, cov_chain = chain_sums(d, cov_d, ref)
    A, cov, global_info = A_chain, cov_chain, None
    if refine and len(curves) > 2:
        A, cov, global_info = refine_all_pairs(curves, A_chain, ref, min_points, step)
        # the all-pairs sandwich is a curvature sigma too: the neighbour profiles' excess
        # variance, summed along the chain, is added to it (module docstring)
        cov = cov + chain_sums(np.zeros_like(d), np.diag(extra), ref)[1]
    return _Estimate(
        A=A,
        cov=cov,
        A_chain=A_chain,
        cov_chain=cov_chain,
        # Fit weights from the std relative to the reference segment (module docstring).
        sigma_fit=fit_sigma(_std(cov)),
        chain_chi2=chain_chi2,
        pair_info=pair_info,
        global_info=global_info,
    )


def _rereference_estimate(est: _Estimate, T, T_ref: float) -> None:
    """Move the chain and the final shift factors to an off-grid T_ref."""
    sigma_chain = fit_sigma(_std(est.cov_chain))
    est.A_chain, est.cov_chain, est.chain_offset = rereference(
        T, est.A_chain, est.cov_chain, T_ref=T_ref, sigma=sigma_chain
    )
    if est.global_info is None:
        est.A, est.cov, est.offset = est.A_chain, est.cov_chain, est.chain_offset
    else:
        est.A, est.cov, est.offset = rereference(
            T, est.A, est.cov, T_ref=T_ref, sigma=est.sigma_fit
        )


def _reference_note(curve: Curve, T_ref: float, *, on_grid: bool, offset: float, n: int):
    if on_grid:
        return (
            f"segment {curve.label!r} at {curve.temperature:.3f} degC is the reference "
            "(log10 aT = 0)"
        )
    return (
        f"referenced to the nearest segment {curve.label!r} at {curve.temperature:.3f} degC, "
        f"then shifted by {-offset:+.6g} decades so that the cubic through the "
        f"{min(REREFERENCE_POINTS, n)} segments nearest to T_ref = {T_ref} degC is 0 there"
    )


def _tables(curves, T, est: _Estimate):
    """(final factors, chain factors, master curve) frames."""
    labels = [c.label for c in curves]
    factors = pd.DataFrame(
        {"segment": labels, "temperature_C": T, "log10_aT": est.A, "log10_aT_std": _std(est.cov)}
    )
    factors_chain = pd.DataFrame(
        {
            "segment": labels,
            "temperature_C": T,
            "log10_aT": est.A_chain,
            "log10_aT_std": _std(est.cov_chain),
        }
    )
    master = pd.DataFrame(
        {
            "segment": np.concatenate([[c.label] * c.x.size for c in curves]),
            "temperature_C": np.concatenate([np.full(c.x.size, c.temperature) for c in curves]),
            "log10_t_reduced": np.concatenate(
                [c.x - a for c, a in zip(curves, est.A, strict=True)]
            ),
            "log10_E": np.concatenate([c.y for c in curves]),
        }
    )
    return factors, factors_chain, master


def _diagnostics(curves, est: _Estimate, reference: dict, fits: dict) -> dict:
    return {
        "method": {
            "pair_mismatch": "vertical log10 E distance of each segment's points from the "
            "other's cubic spline, weighted by 1/sqrt(sigma_i^2 + sigma_j^2)",
            "uncertainty": "linear propagation of the point noise through the least-squares "
            "estimate (sandwich), scaled by the reduced chi^2",
            "refined": est.global_info is not None,
        },
        "reference": reference,
        "noise_log10E": {str(c.label): c.sigma for c in curves},
        "pairwise": est.pair_info,
        "chain": {"chi2_reduced": est.chain_chi2},
        "global": est.global_info,
        "fits": fits,
    }
