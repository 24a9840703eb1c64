"""Shifting isothermal frequency sweeps: E' and E'' jointly, on the chain of the time domain.

With a(T) as in the time domain (tau -> tau a(T)), E*(omega, T) = E*_ref(omega a(T)); on
x = log10(1/omega) the convention of :mod:`smpvisco.identification.shift.curves` holds
unchanged: x_r = x - log10 aT. E' and E'' are shifted *jointly*: the pair mismatch of
sweeps i, j at d = log10 a_i - log10 a_j stacks, for both channels c, the vertical log-log
distances of each sweep's points from the other sweep's not-a-knot cubic spline,
r = (y_ic - f_jc(x_i - d)) / s_c (and the mirror term), s_c = sqrt(sigma_ic^2 +
sigma_jc^2), sigma the per-sweep, per-channel noise from the residual of a smooth
polynomial (as for segments). Neighbour pairs: grid scan (every shift with at least
``min_overlap_points`` points of each sweep in the overlap), then Gauss-Newton on the fixed
overlap set until the set is stable: on each channel alone, then on both with each
channel's variance scaled by its own lack of fit where the two agree, on E' alone where
they do not (:func:`_channel_shift`; ``metrics['pairs_shifted_on_storage_alone']``).
Uncertainty as in the time domain: linear propagation
of the point noise through the estimating equation W^T r = 0, W the residual derivative
taken from each channel's smooth polynomial model (degree <= 5) (sandwich; the splines are
linear in the points, so each point counts as data and through its neighbour's
interpolant), scaled by the reduced chi^2, then through the chain sums and, for an
off-grid T_ref, through the local cubic re-referencing
(:mod:`smpvisco.identification.shift.pairs`). No global all-pairs refinement (the time
domain's ``refine``) is done: over neighbour pairs alone each pair's mismatch depends on
its own shift only, so a joint solve over them returns the chain's shifts.
Each pair's shift is also profiled on the objective it was fitted with (its channels and
variance factors; :mod:`smpvisco.identification.shift.pair_profile`): where the profile
interval is wider than the sandwich sigma (flat overlaps, the glassy plateau), its excess
variance is added to the pair's, and flagged pairs are listed in
``metrics['flat_overlap_pairs']`` with the reason in ``metrics['flat_overlap_reasons']``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.sweeps import SWEEP_COLUMNS
from smpvisco.identification.shift.given import fit_given_factors
from smpvisco.identification.shift.laws import SELECTIONS, fit_metrics
from smpvisco.identification.shift.pair_profile import profile_interval, profiled_covariance
from smpvisco.identification.shift.pairs import (
    PairTerms,
    chain_sums,
    fit_sigma,
    rereference,
    solve_on_overlap,
)
from smpvisco.identification.shift.polynomial_eval import PolynomialEvaluator
from smpvisco.identification.shift.spline_eval import SplineEvaluator
from smpvisco.identification.shift.sweep_scan import pair_mismatch, scan_shift, shift_range
from smpvisco.identification.sweep_noise import (
    measured_channels,
    polynomial_noise,
    smooth_polynomial,
)

# Two channels' shifts of one pair that differ by more than this many combined standard
# errors do not come from one shift (the conventional 3-sigma bound; see _channel_shift).
AGREEMENT_SIGMAS = 3.0


@dataclass(frozen=True, eq=False)
class _Sweep:
    label: str
    temperature: float
    x: np.ndarray  # log10(1/omega), increasing
    y: np.ndarray  # (2, n): log10 E', log10 E''
    sigma: np.ndarray  # (2,) noise per channel
    offset: int  # first index in the stacked data vector (channel-major within a sweep)
    splines: tuple
    bases: tuple
    slopes: tuple  # derivative of each channel's smooth polynomial: weights W
    curvatures: tuple  # its second derivative: how W moves with the shift


def _sweeps(frame: pd.DataFrame, source) -> list[_Sweep]:
    for name in SWEEP_COLUMNS:
        if name not in frame.columns:
            raise InputError(source, "missing column", where=f"column {name!r}")
    channels = measured_channels(frame)
    # the columns as arrays once; each sweep's rows by index (pandas per group is slower)
    segment = frame["segment"].to_numpy()
    omega = frame["omega_rad_s"].to_numpy(float)
    temperature = frame["temperature_C"].to_numpy(float)
    moduli = np.vstack([frame[c].to_numpy(float) for c in channels])
    raw = []
    for label in pd.unique(segment):
        rows = np.flatnonzero(segment == label)
        rows = rows[np.argsort(-omega[rows], kind="stable")]  # x = -log10 omega increasing
        x = -np.log10(omega[rows])
        raw.append((str(label), float(np.nanmean(temperature[rows])), x, np.log10(moduli[:, rows])))
    if len(raw) < 2:
        raise InputError(
            source,
            "at least two isothermal sweeps are needed for shifting "
            "(one curve at T_ref is a master curve: dataset.format: master_curve)",
        )
    raw.sort(key=lambda r: r[1])
    smooth = [[smooth_polynomial(x, yc) for yc in y] for _, _, x, y in raw]
    sig = np.array(
        [
            [polynomial_noise(x, yc, fit) for yc, fit in zip(y, fits, strict=True)]
            for (_, _, x, y), fits in zip(raw, smooth, strict=True)
        ]
    )
    floor = 0.1 * np.median(sig, axis=0)
    sig = np.maximum(sig, np.maximum(floor, 1e-12))
    sweeps, offset = [], 0
    for (label, T, x, y), s, fits in zip(raw, sig, smooth, strict=True):
        # one spline of the channels and of the identity (the interpolation weights)
        joint = CubicSpline(x, np.column_stack([*y, np.eye(x.size)]))
        splines = tuple(SplineEvaluator(joint, c) for c in range(len(y)))
        bases = (SplineEvaluator(joint, slice(len(y), None)),) * len(y)
        slopes = tuple(PolynomialEvaluator(fit.deriv()) for fit in fits)
        curvatures = tuple(PolynomialEvaluator(fit.deriv(2)) for fit in fits)
        sweeps.append(_Sweep(label, T, x, y, s, offset, splines, bases, slopes, curvatures))
        offset += len(y) * x.size
    return sweeps


def _masks(a: _Sweep, b: _Sweep, d):
    u, v = a.x - d, b.x + d
    return (u >= b.x[0]) & (u <= b.x[-1]), (v >= a.x[0]) & (v <= a.x[-1])


def _pair(
    a: _Sweep,
    b: _Sweep,
    d,
    masks,
    *,
    with_data=False,
    channels=None,
    inflation=None,
    weight_slope=False,
):
    """:class:`~smpvisco.identification.shift.pairs.PairTerms`: residuals, dr/dd, the
    smoothed dr/dd (W), dr/dy (``with_data``) and dW/dd (``weight_slope``, for the pair
    solve's Newton slope).

    ``channels``: the channel indices that enter (default all); ``inflation``: per channel,
    the factor on its variance (default 1; see :func:`_channel_shift`)."""
    ma, mb = masks
    na, nb, C = a.x.size, b.x.size, len(a.splines)
    channels = range(C) if channels is None else channels
    r, J, W, dW, rows = [], [], [], [], []
    u, v = a.x[ma] - d, b.x[mb] + d
    for c in channels:
        s = math.hypot(a.sigma[c], b.sigma[c])
        s *= 1.0 if inflation is None else math.sqrt(inflation[c])
        r += [(a.y[c][ma] - b.splines[c](u)) / s, (b.y[c][mb] - a.splines[c](v)) / s]
        J += [b.splines[c](u, 1) / s, -a.splines[c](v, 1) / s]
        W += [b.slopes[c](u) / s, -a.slopes[c](v) / s]
        if weight_slope:  # du/dd = -1, dv/dd = +1
            dW += [-b.curvatures[c](u) / s, -a.curvatures[c](v) / s]
        if with_data:
            block = np.zeros((u.size + v.size, C * (na + nb)))
            ia, ib = c * na, C * na + c * nb
            block[np.arange(u.size), ia + np.flatnonzero(ma)] = 1.0 / s
            block[: u.size, ib : ib + b.x.size] = -b.bases[c](u) / s
            block[u.size + np.arange(v.size), ib + np.flatnonzero(mb)] = 1.0 / s
            block[u.size :, ia : ia + na] = -a.bases[c](v) / s
            rows.append(block)
    r, J, W = np.concatenate(r), np.concatenate(J), np.concatenate(W)
    dy = np.vstack(rows) if with_data else None
    return PairTerms(r, J, W, dy, np.concatenate(dW) if weight_slope else None)


def _scan(a: _Sweep, b: _Sweep, min_points, step, source) -> float:
    best_d = scan_shift(a, b, min_points, step)
    if best_d is None:
        raise InputError(
            source,
            f"sweeps {a.label!r} ({a.temperature:.2f} degC) and {b.label!r} "
            f"({b.temperature:.2f} degC) overlap by fewer than {min_points} points of each "
            "at every shift: shifting between them is impossible",
        )
    return best_d


def _solve_pair(a, b, d, step, channels=None, inflation=None):
    return solve_on_overlap(
        lambda d_: _masks(a, b, d_),
        lambda d_, m: _pair(a, b, d_, m, channels=channels, inflation=inflation, weight_slope=True),
        d,
        step,
    )


def _channel_shift(a, b, d_start, step):
    """The pair's shift, its overlap, the channels it rests on and their variance factors.

    Each channel is first solved alone from the joint scan's shift (the local optimum a
    channel alone has there; a scan of one channel alone may jump to another minimum where
    that channel is flat, as E' is on the glassy plateau): its shift d_c, its
    reduced chi^2 chi_c at d_c (its lack of fit: how far the two sweeps' curves differ
    beyond the point noise) and its standard error (the sandwich of the module docstring,
    each point through its own residual and its neighbour's interpolant). If the two shifts
    agree within ``AGREEMENT_SIGMAS`` combined standard errors, both channels shift the
    pair jointly, each channel's variance multiplied by its own chi_c: the noise the joint
    objective weights by then includes each channel's lack of fit, so a channel that
    superposes poorly no longer outweighs one that superposes well (weighted by the point
    noise alone, the joint shift of pyvisco's Eplexor sweeps sat 5 standard errors of E'
    away from E''s own). If they disagree, the pair is not thermorheologically simple in
    both channels (below T_g, E'' carries secondary relaxations of their own temperature
    dependence) and E' alone shifts it: E(t) follows E'(1/t) to first order, so E' is the
    channel the card's master curve rests on.
    """
    alone = []
    sig2 = np.concatenate([np.repeat(a.sigma, a.x.size), np.repeat(b.sigma, b.x.size)]) ** 2
    for c in range(len(a.splines)):
        # Newton steps of up to 10 grid steps: a channel's own optimum may lie a decade
        # from the joint scan's (E'' below T_g); 0.1 decade stays below the sweeps' point
        # spacing, so the walk ends at the same local optimum in a tenth of the steps
        d_c, masks = _solve_pair(a, b, d_start, 10 * step, channels=(c,))
        r, J, W, dy, _ = _pair(a, b, d_c, masks, with_data=True, channels=(c,))
        chi = float(r @ r) / max(r.size - 1, 1)
        slope = float(W @ J)
        g = -(W @ dy) / slope if slope > 0 else np.full(sig2.size, np.inf)
        alone.append((d_c, chi, math.sqrt(float(g**2 @ sig2) * chi)))
    if len(alone) == 1:
        return (*_solve_pair(a, b, d_start, step), None, None)
    (d0, chi0, se0), (d1, chi1, se1) = alone
    if abs(d0 - d1) <= AGREEMENT_SIGMAS * math.hypot(se0, se1):
        inflation = (max(chi0, 1.0), max(chi1, 1.0))
        w0, w1 = 1.0 / max(se0, 1e-12) ** 2, 1.0 / max(se1, 1e-12) ** 2
        start = (w0 * d0 + w1 * d1) / (w0 + w1)  # near the joint optimum: few Newton steps
        return (*_solve_pair(a, b, start, step, inflation=inflation), None, inflation)
    return (*_solve_pair(a, b, d0, step, channels=(0,)), (0,), None)


def _neighbour_shifts(sweeps, min_points, step, source):
    n_data = sum(s.y.size for s in sweeps)
    d = np.empty(len(sweeps) - 1)
    G = np.zeros((d.size, n_data))
    sig2 = np.concatenate([np.repeat(s.sigma, s.x.size) for s in sweeps]) ** 2
    chi2, n_res, storage_alone, objectives = 0.0, 0, [], []
    for k in range(d.size):
        a, b = sweeps[k], sweeps[k + 1]
        d0 = _scan(a, b, min_points, step, source)
        d[k], masks, channels, inflation = _channel_shift(a, b, d0, step)
        objectives.append(pair_mismatch(a, b, min_points, channels, inflation))
        if channels is not None:
            storage_alone.append(f"{a.label}/{b.label}")
        _, J, W, dy, _ = _pair(
            a, b, d[k], masks, with_data=True, channels=channels, inflation=inflation
        )
        r = _pair(a, b, d[k], masks, channels=channels).residual  # point noise only: chi^2 below
        g = -(W @ dy) / float(W @ J)
        na = a.y.size
        G[k, a.offset : a.offset + na] = g[:na]
        G[k, b.offset : b.offset + b.y.size] = g[na:]
        chi2 += float(r @ r)
        n_res += r.size
    chi2_red = chi2 / max(n_res - d.size, 1)
    cov_d = (G * sig2) @ G.T * chi2_red
    profiles = [
        profile_interval(
            objective,
            shift_range(sweeps[k], sweeps[k + 1]),
            float(d[k]),
            step=step,
            curvature_sigma=float(math.sqrt(cov_d[k, k])),
        )
        for k, objective in enumerate(objectives)
    ]
    flat = {
        f"{sweeps[k].label}/{sweeps[k + 1].label}": p.reason
        for k, p in enumerate(profiles)
        if p.flat
    }
    cov_d = profiled_covariance(cov_d, profiles)[0]
    return d, cov_d, chi2_red, {"storage_alone": storage_alone, "flat_overlap": flat}


def shift_sweeps(
    frame,
    T_ref,
    *,
    polynomial_order=3,
    selected_fit="best",
    min_overlap_points=2,
    grid_step_decades=0.01,
    reference_tolerance_C=0.5,
    source="frequency sweeps",
    T_g=None,
    **_ignored,
) -> dict:
    """Shift isothermal sweeps jointly on E' and E'' to T_ref (module docstring).

    Parameters
    ----------
    frame : pandas.DataFrame
        ``segment, temperature_C, omega_rad_s, storage_MPa, loss_MPa``.
    T_ref : float
        Reference temperature (degC), inside the sweep temperatures.
    polynomial_order, selected_fit
        As for the time domain (``mastercurve`` config).
    min_overlap_points, grid_step_decades, reference_tolerance_C
        As for :func:`smpvisco.identification.shift.time_domain.shift_segments`.
    source : str
        Names the input in error messages.

    Returns
    -------
    dict
        ``factors`` (segment, temperature_C, log10_aT, log10_aT_std),
        ``factor_covariance`` (theirs, std its diagonal's root), ``shift_fit`` dict,
        ``master_frequency`` (segment, temperature_C, log10_omega_reduced, log10_storage,
        log10_loss) and ``metrics``.
    """

    if selected_fit not in SELECTIONS:
        raise InputError("mastercurve options", f"unknown selection {selected_fit!r}")
    sweeps = _sweeps(frame, source)
    T = np.array([s.temperature for s in sweeps])
    _check_reference(T, T_ref, reference_tolerance_C)
    d, cov_d, chi2_red, pairs = _neighbour_shifts(
        sweeps, int(min_overlap_points), float(grid_step_decades), source
    )
    factors, on_grid, covariance = _chained_factors(
        sweeps, T, d, cov_d, T_ref, reference_tolerance_C
    )
    A, std = factors["log10_aT"].to_numpy(), factors["log10_aT_std"].to_numpy()
    shift_fit = fit_given_factors(factors, T_ref, polynomial_order, selected_fit, T_g=T_g)
    channels = measured_channels(frame)
    shift_fit["source"] = _source(channels)
    metrics, master = _sweep_outputs(sweeps, A, shift_fit, T_ref=T_ref, channels=channels)
    metrics.update(
        log10_aT_std_max=float(std.max()),
        chain_chi2_reduced=chi2_red,
        reference_on_grid=bool(on_grid),
        pairs_shifted_on_storage_alone=pairs["storage_alone"],
        flat_overlap_pairs=list(pairs["flat_overlap"]),
        flat_overlap_reasons=pairs["flat_overlap"],
    )
    return {
        "factors": factors,
        "factor_covariance": covariance,
        "shift_fit": shift_fit,
        "master_frequency": master,
        "metrics": metrics,
    }


def _check_reference(T, T_ref, tolerance_C) -> None:
    if not (T.min() - tolerance_C <= T_ref <= T.max() + tolerance_C):
        raise InputError(
            "mastercurve options",
            f"T_ref = {T_ref} degC lies outside the sweep "
            f"temperatures {T.min():.2f}..{T.max():.2f} degC",
            "T_ref",
        )


def _chained_factors(sweeps, T, d, cov_d, T_ref, tolerance_C):
    """The factors at T_ref from the neighbour shifts (chain sums; re-referenced by a local
    cubic when T_ref is off the sweep temperatures), whether T_ref is on the grid, and the
    factors' covariance."""
    ref = int(np.argmin(np.abs(T - T_ref)))
    A, cov = chain_sums(d, cov_d, ref)
    on_grid = abs(T[ref] - T_ref) <= tolerance_C
    if not on_grid:
        sigma = fit_sigma(np.sqrt(np.clip(np.diag(cov), 0, None)))
        A, cov, _ = rereference(T, A, cov, T_ref=T_ref, sigma=sigma)
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    factors = pd.DataFrame(
        {
            "segment": [s.label for s in sweeps],
            "temperature_C": T,
            "log10_aT": A,
            "log10_aT_std": std,
        }
    )
    return factors, on_grid, cov


def _sweep_outputs(sweeps, A, shift_fit, *, T_ref, channels=("storage_MPa", "loss_MPa")):
    """Metrics of the shift fits and the shifted sweeps frame of :func:`shift_sweeps`."""
    metrics = {
        "input": "frequency",
        "n_segments": len(sweeps),
        "T_ref": float(T_ref),
        **fit_metrics(shift_fit),
    }
    sizes = [s.x.size for s in sweeps]
    master = pd.DataFrame(  # one frame from the stacked sweeps (one frame each is slower)
        {
            "segment": [s.label for s, n in zip(sweeps, sizes, strict=True) for _ in range(n)],
            "temperature_C": np.repeat([s.temperature for s in sweeps], sizes),
            "log10_omega_reduced": np.concatenate(
                [-(s.x - a) for s, a in zip(sweeps, A, strict=True)]
            ),
            **_channel_columns(np.hstack([s.y for s in sweeps]), channels),
        }
    )
    return metrics, master


def _source(channels) -> str:
    if len(channels) == 2:
        return "frequency sweeps, E' and E'' shifted jointly"
    return f"frequency sweeps, shifted on {channels[0].removesuffix('_MPa')} alone"


def _channel_columns(y, channels) -> dict:
    """log10 E' and log10 E'' of a shifted sweep (NaN for one not measured), and
    log10 |E*| when that is what was measured."""
    out = {"log10_storage": np.full(y.shape[1], np.nan), "log10_loss": np.full(y.shape[1], np.nan)}
    for values, c in zip(y, channels, strict=True):
        out["log10_" + c.removesuffix("_MPa")] = values
    return out
