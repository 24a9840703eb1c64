"""Time-temperature superposition: automatic horizontal shifting of isothermal segments.

Convention (:mod:`smpvisco.identification.shift`): reduced time t_r = t / a(T), so on the
log-log plane a segment measured at T is moved left by log10 a(T):
log10 t_r = log10 t - log10 aT. The master curve at T_ref is E(t_r) (paper Sec. 2.1.1,
Fig. 1a; shift function eq. 10, Fig. 2).
No shift factor is entered by hand; they follow from the data as below.

Segment model.  Segment i has resampled points x = log10 t, y = log10 E (from
:mod:`smpvisco.identification.ingest`) and is represented between its first and last point by the
not-a-knot cubic spline f_i through them.  Interpolation keeps noiseless data exact (error
O(h^4) for point spacing h); the noise was already reduced by the log-binning of ingest.
A least-squares polynomial p_i of degree <= 5 in x is the segment's smooth model: its RMS
residual (dof-corrected) is the noise level sigma_i (log10 E per point; floored at 0.1 x
the median over the segments so that one unusually smooth segment cannot dominate; or
given by the caller), and its slope p_i' weights the residuals (below).

Pair mismatch.  For segments i, j and d = log10 a_i - log10 a_j, the residuals are the
vertical distances in the log-log plane of each segment's points from the other's spline::

    r = (y_ik - f_j(x_ik - d)) / s_ij   for the points of i inside the range of j,
    r = (y_jk - f_i(x_jk + d)) / s_ij   for the points of j inside the range of i,

with s_ij = sqrt(sigma_i^2 + sigma_j^2).  A vertical distance weighs flat stretches of the
curves (which carry little information about a horizontal shift) automatically low,
where a horizontal distance (log t as a function of log E) would blow up; it stays well
defined with noise at the low-modulus end, where E is nearly flat.
Neighbour pairs (sorted by temperature): a grid scan of the mean squared residual over all
shifts with >= ``min_overlap_points`` points of each segment in the overlap (robust start,
no local minimum trap), then Newton on the fixed overlap set, repeated until the set no
longer changes.

Estimating equation.  The least-squares condition J^T r = 0 with J = dr/dd would use the
derivative of a spline through noisy points, whose noise (sigma / h for spacing h) can
exceed the true slope in flat stretches; it inflates the apparent curvature J^T J, so the
error of the shift is larger than J^T J suggests (by 1.45 x in the Monte-Carlo test of
tests/test_tts.py).  The shift therefore solves W^T r(d) = 0 with W the same residual
derivative taken from the smooth models (W = p_j'(x_ik - d) / s_ij, -p_i'(x_jk + d) /
s_ij): Gauss-Newton with a smoothed Jacobian.  At noise-free data r = 0 at the true shift
whatever W is, so the recovery stays exact.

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
than ``reference_tolerance_C``), the data are re-referenced: a weighted polynomial of
``polynomial_order`` is fitted to the chain, and its value at T_ref is subtracted from all
log10 aT, so that the refitted polynomial shift function is exactly 0 at T_ref.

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

Shift-function fits.  log10 a(T) = sum_k c_k T^k (eq. 10 form, T in degC, order from
config) by weighted linear least squares, and WLF log10 a = -C1 (T - T_ref) /
(C2 + T - T_ref) by ``least_squares`` with C2 >= T_ref - T_min + margin, so the
denominator stays positive on the data range.  Weights 1/sigma, sigma^2 = std^2 +
(0.1 median std)^2 (the floor keeps the zero-std reference point finite; the weights use
the std relative to the reference segment, so the re-referencing offset, common to all,
does not enter them).  Arrhenius log10 a = Ea / (R ln 10) (1/T - 1/T_ref) (T in K) is
linear in Ea: weighted linear least squares, exactly 0 at T_ref like WLF.

Choosing the law (``selected_fit='best'``).  Each candidate (polynomial, WLF, Arrhenius)
is scored by the small-sample corrected Akaike criterion on the weighted residuals,
AICc = n ln(WRSS / n) + 2 K + 2 K (K + 1) / (n - K - 1), K = p + 1 (the p parameters of
the law and the common scale of the sigma_i, which ln(WRSS / n) estimates: the reported
sigma are themselves rescaled by a reduced chi^2 and hold no model error of a wrong law),
and among the laws within ``PARSIMONY_AICC`` = 2 of the lowest AICc (equally supported,
Burnham & Anderson's rule of thumb) the one with fewest parameters is selected, the lowest
AICc among those.  Arrhenius is WLF with C2 = T_ref + 273.15 K, so on Arrhenius data WLF
fits as well plus noise; without this rule WLF won by 0.02 AICc on the virtual acrylate
(C2 = 356.8 K for 358.15), and the rule was adopted on seeing that.  AICc rather than
AIC: with n = 10-30 factors and K up to 5, n / K is far below the ~40 above which the
two agree, and plain AIC lets the four-coefficient cubic, which can bend to follow almost
any smooth law, win on noise alone far more often.  Plain AIC = n ln(WRSS / n) + 2 p is
reported beside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline
from scipy.optimize import least_squares

from smpvisco.core.errors import InputError
from smpvisco.identification.shift import GAS_CONSTANT, KELVIN_OFFSET, ShiftFunction

REQUIRED_COLUMNS = ("segment", "temperature_C", "time_s", "modulus_MPa")
LAWS = ("polynomial", "wlf", "arrhenius")
# Laws within this AICc of the lowest are taken as equally supported by the data
# (Burnham & Anderson's rule of thumb); among them the one with fewest parameters is used.
PARSIMONY_AICC = 2.0
SELECTIONS = (*LAWS, "best")
# Degree of the smooth polynomial model of a segment (noise estimate and slope weights).
_SMOOTH_DEGREE = 5
# Floors, as fractions of the median over segments (see docstring).
_NOISE_FLOOR = 0.1
_WEIGHT_FLOOR = 0.1
# Segments used to interpolate log10 aT at an off-grid T_ref (see _rereference).
REREFERENCE_POINTS = 4


@dataclass(frozen=True)
class ShiftFit:
    """A fitted shift function with its goodness of fit (residuals in decades)."""

    function: ShiftFunction
    rms_log10a: float  # unweighted RMS residual
    weighted_rms: float  # sqrt(WRSS / n)
    aic: float  # n ln(WRSS / n) + 2 p
    n_points: int
    n_parameters: int
    aicc: float = float("nan")  # the selection criterion (module docstring)

    def summary(self) -> dict:
        return {
            "function": self.function.to_dict(),
            "rms_log10a": self.rms_log10a,
            "weighted_rms": self.weighted_rms,
            "aic": self.aic,
            "aicc": self.aicc,
            "n_points": self.n_points,
            "n_parameters": self.n_parameters,
        }


def select_law(fits: dict, selected_fit: str) -> str:
    """The law used: ``selected_fit`` itself, or for ``best`` the fitted law of lowest AICc.

    Parameters
    ----------
    fits : dict
        Law name -> :class:`ShiftFit` or None (the law could not be fitted).
    selected_fit : str
        ``polynomial`` | ``wlf`` | ``arrhenius`` | ``best``.

    Returns
    -------
    str
        The law's name (it may be one that could not be fitted when named explicitly; the
        caller refuses that with the reason).
    """
    if selected_fit != "best":
        return selected_fit
    scored = {name: fit for name, fit in fits.items() if fit is not None}
    finite = {name: fit for name, fit in scored.items() if math.isfinite(fit.aicc)} or scored
    lowest = min(fit.aicc for fit in finite.values())
    supported = [n for n, fit in finite.items() if fit.aicc - lowest < PARSIMONY_AICC]
    return min(supported, key=lambda n: (finite[n].n_parameters, finite[n].aicc))


def selection_record(fits: dict, selected_fit: str, chosen: str) -> dict:
    """The ``selection`` block of ``shift_fit.json``: rule, choice and every candidate.

    Parameters
    ----------
    fits : dict
        Law name -> :class:`ShiftFit` or None.
    selected_fit : str
        The configured rule.
    chosen : str
        The law selected.

    Returns
    -------
    dict
        ``rule``, ``criterion``, ``selected`` and per law its ``aicc``, ``aic``,
        ``delta_aicc`` (to the lowest) and ``parameters`` (None: not fitted).
    """
    scores = [f.aicc for f in fits.values() if f is not None and math.isfinite(f.aicc)]
    best = min(scores) if scores else float("nan")
    candidates = {
        name: None
        if fit is None
        else {
            "aicc": fit.aicc,
            "aic": fit.aic,
            "delta_aicc": fit.aicc - best,
            "rms_log10a": fit.rms_log10a,
            "parameters": fit.function.to_dict(),
        }
        for name, fit in fits.items()
    }
    return {
        "rule": selected_fit,
        "criterion": "AICc on the residuals weighted by 1/sigma of each factor",
        "selected": chosen,
        "candidates": candidates,
    }


@dataclass(frozen=True)
class ShiftResult:
    """Shift factors, master curve and fitted shift functions (frames sorted by T)."""

    T_ref: float
    factors: pd.DataFrame  # segment, temperature_C, log10_aT, log10_aT_std (final)
    factors_chain: pd.DataFrame  # same columns, neighbour chain only
    master_curve: pd.DataFrame  # segment, temperature_C, log10_t_reduced, log10_E
    polynomial: ShiftFit
    wlf: ShiftFit | None  # None if the WLF fit was impossible (reason in diagnostics)
    selected: str  # "polynomial", "wlf" or "arrhenius"
    diagnostics: dict = field(default_factory=dict)
    arrhenius: ShiftFit | None = None
    selected_fit: str = "polynomial"  # the configured rule

    @property
    def fits(self) -> dict:
        return {"polynomial": self.polynomial, "wlf": self.wlf, "arrhenius": self.arrhenius}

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
        }
        for k, c in enumerate(self.polynomial.function.coefficients[::-1]):
            out[f"polynomial_c{k}"] = c
        if d.get("global"):
            out["global_chi2_reduced"] = d["global"]["chi2_reduced"]
            out["global_n_pairs"] = d["global"]["n_pairs"]
            out["max_abs_global_minus_chain"] = d["global"]["max_abs_minus_chain"]
        return out


def shift_fit_content(fits: dict, chosen: str, T_ref: float, selected_fit: str) -> dict:
    """``shift_fit.json``: each law's function (None: not fitted), the choice, the fits.

    Parameters
    ----------
    fits : dict
        Law name -> :class:`ShiftFit` or None.
    chosen : str
        The law selected (:func:`select_law`).
    T_ref : float
        Reference temperature (degC).
    selected_fit : str
        The configured rule.

    Returns
    -------
    dict
    """
    return {
        **{name: None if fit is None else fit.function.to_dict() for name, fit in fits.items()},
        "selected": chosen,
        "T_ref": float(T_ref),
        "fits": {name: None if fit is None else fit.summary() for name, fit in fits.items()},
        "selection": selection_record(fits, selected_fit, chosen),
    }


def fit_metrics(shift_fit: dict) -> dict:
    """Flat metrics of the shift-law fits: the choice, RMS, AIC, AICc and parameters of
    each law (None: not fitted).

    Parameters
    ----------
    shift_fit : dict
        ``shift_fit.json`` content (:func:`shift_fit_content`).

    Returns
    -------
    dict
    """
    out = {"selected": shift_fit["selected"]}
    fits = shift_fit.get("fits") or {}
    for name in LAWS:
        for key in ("rms_log10a", "aic", "aicc"):
            out[f"{name}_{key}"] = (fits.get(name) or {}).get(key)
    wlf, arrhenius = shift_fit.get("wlf") or {}, shift_fit.get("arrhenius") or {}
    out["wlf_C1"], out["wlf_C2"] = wlf.get("C1"), wlf.get("C2")
    out["arrhenius_Ea_kJ_per_mol"] = arrhenius["Ea"] / 1e3 if arrhenius else None
    return out


@dataclass(frozen=True)
class _Curve:
    label: object
    temperature: float
    x: np.ndarray  # log10 t, increasing
    y: np.ndarray  # log10 E
    sigma: float  # noise of y per point
    offset: int  # index of the first point in the stacked data vector
    spline: CubicSpline
    basis: CubicSpline  # spline of the identity: basis(u) @ y == spline(u)
    slope: np.polynomial.Polynomial  # smooth d(log E)/d(log t), weights the residuals


# --------------------------------------------------------------------------- inputs


def _curves_from_frame(df: pd.DataFrame, source: str, noise) -> list[_Curve]:
    values = _checked_columns(df, source)
    raw = _segment_points(df, values, source)
    smooth = [_smooth_fit(x, y) for _, _, x, y in raw]
    sig = _noise_levels(raw, smooth, noise, source)
    curves, offset = [], 0
    for (label, T, x, y), s, fit in zip(raw, sig, smooth, strict=True):
        curves.append(
            _Curve(
                label,
                T,
                x,
                y,
                float(s),
                offset,
                CubicSpline(x, y),
                CubicSpline(x, np.eye(x.size)),
                fit.deriv(),
            )
        )
        offset += x.size
    return curves


def _checked_columns(df: pd.DataFrame, source: str) -> dict:
    """The numeric columns of ``df`` as float arrays, after checking they are valid."""
    if not isinstance(df, pd.DataFrame):
        raise InputError(source, "segments must be a pandas DataFrame")
    for name in REQUIRED_COLUMNS:
        if name not in df.columns:
            raise InputError(source, "missing column", where=f"column {name!r}")
    if len(df) == 0:
        raise InputError(source, "no rows")
    values = {}
    for name in REQUIRED_COLUMNS[1:]:
        v = pd.to_numeric(df[name], errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(v) | ((v <= 0) if name != "temperature_C" else False))
        if bad.size:
            # +2: the header is line 1 of the CSV this frame usually comes from.
            raise InputError(
                source,
                f"invalid value {df[name].iloc[bad[0]]!r} (needs a finite"
                f"{'' if name == 'temperature_C' else ', positive'} number)",
                where=f"row {bad[0] + 2}, column {name!r}",
            )
        values[name] = v
    return values


def _segment_points(df: pd.DataFrame, values: dict, source: str) -> list[tuple]:
    """(label, mean temperature, log10 t, log10 E) per segment, sorted by temperature."""
    codes, labels = pd.factorize(df["segment"])
    if labels.size < 2:
        raise InputError(source, "at least two segments are needed for shifting")
    raw = []
    for code, label in enumerate(labels):
        take = np.flatnonzero(codes == code)
        order = take[np.argsort(values["time_s"][take], kind="stable")]
        x = np.log10(values["time_s"][order])
        if np.any(np.diff(x) <= 0):
            raise InputError(source, f"segment {label!r}: repeated time", where="column 'time_s'")
        if x.size < 4:
            raise InputError(source, f"segment {label!r}: {x.size} points, at least 4 needed")
        raw.append(
            (
                label,
                float(np.mean(values["temperature_C"][take])),
                x,
                np.log10(values["modulus_MPa"][order]),
            )
        )
    raw.sort(key=lambda item: item[1])
    temps = np.array([r[1] for r in raw])
    close = np.flatnonzero(np.diff(temps) <= 1e-9 * max(1.0, np.max(np.abs(temps))))
    if close.size:
        a, b = raw[close[0]], raw[close[0] + 1]
        raise InputError(source, f"segments {a[0]!r} and {b[0]!r} are both at {a[1]:.6g} degC")
    return raw


def _noise_levels(raw, smooth, noise, source: str) -> np.ndarray:
    """Noise of log10 E per point and segment: given by ``noise`` or estimated (floored)."""
    if noise is None:
        sig = np.array(
            [_noise_estimate(x, y, fit) for (_, _, x, y), fit in zip(raw, smooth, strict=True)]
        )
        positive = sig[sig > 0]
        floor = _NOISE_FLOOR * np.median(positive) if positive.size else 1.0
        return np.maximum(sig, max(floor, 1e-12))
    try:
        sig = np.array([float(noise[label]) for label, *_ in raw])
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(source, f"noise level missing or invalid for a segment: {exc}") from None
    if not np.all(np.isfinite(sig) & (sig > 0)):
        raise InputError(source, "noise levels must be finite and positive")
    return sig


def _smooth_fit(x, y) -> np.polynomial.Polynomial:
    return np.polynomial.Polynomial.fit(x, y, min(_SMOOTH_DEGREE, x.size - 2))


def _noise_estimate(x, y, fit) -> float:
    ssr = float(np.sum((y - fit(x)) ** 2))
    return math.sqrt(ssr / (x.size - fit.degree() - 1))


# --------------------------------------------------------------------------- pair mismatch


def _overlap(ci: _Curve, cj: _Curve, d: float):
    xi, xj = ci.x - d, cj.x + d
    return (xi >= cj.x[0]) & (xi <= cj.x[-1]), (xj >= ci.x[0]) & (xj <= ci.x[-1])


def _pair_eval(ci: _Curve, cj: _Curve, d: float, masks, data_jacobian: bool = False):
    """Weighted residuals r, dr/dd, the smoothed dr/dd (W, module docstring) and dr/dy."""
    mi, mj = masks
    s = math.hypot(ci.sigma, cj.sigma)
    ui, uj = ci.x[mi] - d, cj.x[mj] + d
    r = np.concatenate([ci.y[mi] - cj.spline(ui), cj.y[mj] - ci.spline(uj)]) / s
    jac = np.concatenate([cj.spline(ui, 1), -ci.spline(uj, 1)]) / s
    smooth = np.concatenate([cj.slope(ui), -ci.slope(uj)]) / s
    if not data_jacobian:
        return r, jac, smooth, None
    ni, na = ci.x.size, ui.size
    dy = np.zeros((r.size, ni + cj.x.size))
    dy[np.arange(na), np.flatnonzero(mi)] = 1.0 / s
    dy[:na, ni:] = -cj.basis(ui) / s
    dy[na + np.arange(uj.size), ni + np.flatnonzero(mj)] = 1.0 / s
    dy[na:, :ni] = -ci.basis(uj) / s
    return r, jac, smooth, dy


def _scan_pair(ci: _Curve, cj: _Curve, min_points: int, step: float, source: str) -> float:
    """Shift d with the smallest mean squared residual on a grid (vectorised over the grid)."""
    lo, hi = ci.x[0] - cj.x[-1], ci.x[-1] - cj.x[0]
    grid = np.arange(lo, hi + 0.5 * step, step)
    s = math.hypot(ci.sigma, cj.sigma)

    def side(a, b, sign):
        u = a.x[None, :] - sign * grid[:, None]
        inside = (u >= b.x[0]) & (u <= b.x[-1])
        res = np.where(inside, a.y[None, :] - b.spline(np.clip(u, b.x[0], b.x[-1])), 0.0)
        return np.sum(res**2, axis=1) / s**2, np.count_nonzero(inside, axis=1)

    ss_i, n_i = side(ci, cj, 1.0)
    ss_j, n_j = side(cj, ci, -1.0)
    ok = (n_i >= min_points) & (n_j >= min_points)
    if not np.any(ok):
        raise InputError(
            source,
            f"segments {ci.label!r} ({ci.temperature:.2f} degC) and {cj.label!r} "
            f"({cj.temperature:.2f} degC) overlap by fewer than {min_points} points of each at "
            "every shift: horizontal shifting between them is impossible",
        )
    objective = np.where(ok, (ss_i + ss_j) / np.maximum(n_i + n_j, 1), np.inf)
    return float(grid[np.argmin(objective)])


def _fit_pair(ci: _Curve, cj: _Curve, d: float, step: float):
    """Solve w . r(d) = 0 by Newton on a fixed overlap set, repeated until the set is stable."""
    return solve_on_overlap(
        lambda d_: _overlap(ci, cj, d_), lambda d_, m: _pair_eval(ci, cj, d_, m), d, step
    )


def solve_on_overlap(overlap, evaluate, d: float, step: float):
    """Newton on w . r(d) = 0 for one pair of curves, the overlap held fixed within a solve
    and recomputed until it is stable.

    Parameters
    ----------
    overlap : callable
        d -> the masks of the overlapping points.
    evaluate : callable
        (d, masks) -> (r, jacobian, weights, ...) of the pair's residuals.
    d, step : float
        Start shift (decades) and the largest Newton step.

    Returns
    -------
    (float, masks)
    """
    masks = overlap(d)
    for _ in range(10):
        for _ in range(50):
            r, jac, smooth, _ = evaluate(d, masks)
            slope = float(smooth @ jac)
            if not slope > 0:
                break
            delta = float(np.clip(-(smooth @ r) / slope, -step, step))
            d += delta
            if abs(delta) < 1e-13:
                break
        new = overlap(d)
        if all(np.array_equal(a, b) for a, b in zip(new, masks, strict=True)):
            break
        masks = new
    return d, masks


# --------------------------------------------------------------------------- chain / global


def _sigma_vector(curves) -> np.ndarray:
    return np.concatenate([np.full(c.x.size, c.sigma) for c in curves])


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
            d0 = _scan_pair(ci, cj, min_points, step, source)
        else:
            d0 = float(start[ci.label]) - float(start[cj.label])
        d[k], masks = _fit_pair(ci, cj, d0, step)
        r, jac, smooth, dy = _pair_eval(ci, cj, d[k], masks, data_jacobian=True)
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
    sig2 = _sigma_vector(curves) ** 2
    with np.errstate(invalid="ignore"):
        cov_d = (G * sig2) @ G.T * chi2_red
    for k, entry in enumerate(info):
        entry["log10_shift_std"] = float(math.sqrt(cov_d[k, k]))
    return d, cov_d, chi2_red, info


def _chain(d, cov_d, ref):
    """log10 aT along the chain with the reference segment at 0, and its covariance."""
    n = d.size + 1
    L = np.zeros((n, d.size))
    for k in range(n):
        if k < ref:
            L[k, k:ref] = 1.0
        elif k > ref:
            L[k, ref:k] = -1.0
    return L @ d, L @ cov_d @ L.T


def _global(curves, A0, ref, min_points, step):
    """All overlapping pairs at once; returns (A, cov, diagnostics)."""
    n = len(curves)
    free = np.array([k for k in range(n) if k != ref])
    n_data = sum(c.x.size for c in curves)

    def pair_set(A):
        out = []
        for i in range(n):
            for j in range(i + 1, n):
                masks = _overlap(curves[i], curves[j], A[i] - A[j])
                if min(np.count_nonzero(masks[0]), np.count_nonzero(masks[1])) >= min_points:
                    out.append((i, j, masks))
        return out

    def normal_equations(A, pairs, data_jacobian=False):
        """K = W^T J, F = W^T r over the free parameters (and B = W^T dr/dy)."""
        K = np.zeros((free.size, free.size))
        F = np.zeros(free.size)
        B = np.zeros((free.size, n_data)) if data_jacobian else None
        chi2, n_res = 0.0, 0
        for i, j, masks in pairs:
            ci, cj = curves[i], curves[j]
            r, jac, smooth, dy = _pair_eval(ci, cj, A[i] - A[j], masks, data_jacobian)
            # d = A_i - A_j: d r / d A_i = jac, d r / d A_j = -jac (same for the weights).
            J = np.zeros((r.size, n))
            Wt = np.zeros((r.size, n))
            J[:, i], J[:, j], Wt[:, i], Wt[:, j] = jac, -jac, smooth, -smooth
            J, Wt = J[:, free], Wt[:, free]
            K += Wt.T @ J
            F += Wt.T @ r
            if data_jacobian:
                cols = np.r_[ci.offset : ci.offset + ci.x.size, cj.offset : cj.offset + cj.x.size]
                B[:, cols] += Wt.T @ dy
            chi2 += float(r @ r)
            n_res += r.size
        return K, F, B, chi2, n_res

    A = A0.copy()
    pairs = pair_set(A)
    iterations = 0
    for _ in range(5):
        for _ in range(100):
            K, F, _, _, _ = normal_equations(A, pairs)
            delta = np.clip(-np.linalg.lstsq(K, F, rcond=None)[0], -step, step)
            A[free] += delta
            iterations += 1
            if np.max(np.abs(delta)) < 1e-13:
                break
        new = pair_set(A)
        same = len(new) == len(pairs) and all(
            a[:2] == b[:2] and np.array_equal(a[2][0], b[2][0]) and np.array_equal(a[2][1], b[2][1])
            for a, b in zip(new, pairs, strict=True)
        )
        pairs = new
        if same:
            break

    K, F, B, chi2, n_res = normal_equations(A, pairs, data_jacobian=True)
    chi2_red = chi2 / max(n_res - free.size, 1)
    Kinv = np.linalg.pinv(K)
    G = -Kinv @ B  # d(free log10 aT) / d(points)
    cov = np.zeros((n, n))
    cov[np.ix_(free, free)] = (G * _sigma_vector(curves) ** 2) @ G.T * chi2_red
    info = {
        "n_pairs": len(pairs),
        "n_residuals": n_res,
        "chi2_reduced": chi2_red,
        "iterations": iterations,
        "max_abs_last_step": float(np.max(np.abs(delta))),
    }
    return A, cov, info


# --------------------------------------------------------------------------- reference


def _fit_sigma(std: np.ndarray) -> np.ndarray:
    positive = std[np.isfinite(std) & (std > 0)]
    floor = _WEIGHT_FLOOR * np.median(positive) if positive.size else 1.0
    return np.sqrt(np.where(np.isfinite(std), std, 0.0) ** 2 + max(floor, 1e-12) ** 2)


def _rereference(T, A, cov, *, T_ref, sigma, n_local=None, order=3):
    """Subtract a local cubic interpolation of log10 aT at T_ref.

    Only the ``n_local`` segments nearest to T_ref enter: a global low-order polynomial
    (the first version) carries its shape error into every shift factor as a common offset
    (0.03 decades on a WLF-shaped shift, ten times the reported uncertainty), whereas the
    cubic through the four neighbours around T_ref (Lagrange weights of order one, so the
    noise is not amplified) has an error of order h^4 times the fourth derivative.
    The covariance is propagated through the linear map.
    """
    n_local = REREFERENCE_POINTS if n_local is None else n_local
    idx = np.argsort(np.abs(T - T_ref))[: min(n_local, T.size)]
    order = min(order, idx.size - 1)
    scale = max(0.5 * np.ptp(T[idx]), 1e-12)
    V = np.vander((T[idx] - T_ref) / scale, order + 1)
    W = 1.0 / sigma[idx] ** 2
    coef_map = np.linalg.solve(V.T @ (W[:, None] * V), V.T * W)  # coefficients = map @ A
    c = np.zeros(T.size)
    c[idx] = coef_map[-1]  # the constant term is the value at T_ref
    offset = float(c @ A)
    M = np.eye(T.size) - np.outer(np.ones(T.size), c)
    return A - offset, M @ cov @ M.T, offset


# --------------------------------------------------------------------------- fits


def _shift_fit(function, T, y, w, k) -> ShiftFit:
    """The fit's RMS, weighted RMS, AIC and AICc (module docstring); k law parameters."""
    resid = y - function.log10a(T)
    wrss = float(np.sum((w * resid) ** 2))
    n = T.size
    log_likelihood_term = n * math.log(max(wrss / n, 1e-300))
    aic = log_likelihood_term + 2 * k
    K = k + 1  # with the common scale of sigma
    aicc = log_likelihood_term + 2 * K + (2 * K * (K + 1) / (n - K - 1) if n > K + 1 else math.inf)
    rms = float(np.sqrt(np.mean(resid**2)))
    return ShiftFit(function, rms, math.sqrt(wrss / n), aic, int(n), int(k), aicc)


def _fit_inputs(T, log10a, weights):
    T = np.asarray(T, dtype=float)
    y = np.asarray(log10a, dtype=float)
    w = np.ones_like(T) if weights is None else np.asarray(weights, dtype=float)
    if not (T.shape == y.shape == w.shape and T.ndim == 1):
        raise ValueError("T, log10a and weights must be 1-D arrays of the same length")
    if not (np.all(np.isfinite(T)) and np.all(np.isfinite(y))):
        raise ValueError("T and log10a must be finite")
    if not np.all(np.isfinite(w) & (w > 0)):
        raise ValueError("weights must be finite and positive (they are 1/sigma)")
    return T, y, w


def fit_polynomial_shift(T, log10a, weights=None, order: int = 3) -> ShiftFit:
    """Weighted least-squares polynomial log10 a(T) = sum_k c_k T^k, T in degC (eq. 10).

    ``weights`` are 1/sigma per point (multiplying the residuals, as numpy's ``polyfit``).
    """
    T, y, w = _fit_inputs(T, log10a, weights)
    order = int(order)
    if order < 0 or T.size < order + 1:
        raise ValueError(f"a polynomial of order {order} needs at least {order + 1} points")
    # Fitting on a scaled T keeps the normal equations well conditioned; convert() maps the
    # coefficients back to plain T in degC.
    poly = np.polynomial.Polynomial.fit(T, y, order, w=w).convert()
    coef = np.zeros(order + 1)
    coef[: poly.coef.size] = poly.coef
    return _shift_fit(ShiftFunction.polynomial(coef[::-1]), T, y, w, order + 1)


def fit_wlf_shift(T, log10a, weights=None, T_ref: float = float("nan")) -> ShiftFit:
    """WLF log10 a = -C1 (T - T_ref) / (C2 + T - T_ref) by bounded least squares.

    C2 is kept above T_ref - min(T) (plus a small margin), so the denominator is positive
    on the whole data range; C1 is free.  ``weights`` are 1/sigma per point.
    """
    T, y, w = _fit_inputs(T, log10a, weights)
    if not math.isfinite(T_ref):
        raise ValueError("fit_wlf_shift needs a finite T_ref")
    dT = T - T_ref
    informative = np.abs(dT) > 0
    if np.count_nonzero(informative) < 2:
        raise ValueError("a WLF fit needs at least two points away from T_ref")
    margin = 1e-3 * max(np.ptp(T), 1.0)
    lower = max(T_ref - T.min(), 0.0) + margin

    # Start from the linearised form -(T - T_ref) / log10 a = C2 / C1 + (T - T_ref) / C1.
    use = informative & (dT * y < 0)
    C1 = C2 = float("nan")
    if np.count_nonzero(use) >= 2:
        slope, intercept = np.polyfit(dT[use], -dT[use] / y[use], 1)
        if slope > 0:
            C1, C2 = 1.0 / slope, intercept / slope
    if not (math.isfinite(C1) and C2 > lower):
        C2 = max(2.0 * lower, np.ptp(T))
        g = dT / (C2 + dT)
        C1 = -float(np.sum(w**2 * y * g) / np.sum(w**2 * g * g))

    def residual(p):
        return w * (y + p[0] * dT / (p[1] + dT))

    def jacobian(p):
        denom = p[1] + dT
        return np.column_stack([w * dT / denom, -w * p[0] * dT / denom**2])

    sol = least_squares(
        residual,
        [C1, C2],
        jac=jacobian,
        bounds=([-np.inf, lower], np.inf),
        x_scale="jac",
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
        max_nfev=10000,
    )
    return _shift_fit(ShiftFunction.wlf(sol.x[0], sol.x[1], T_ref), T, y, w, 2)


def fit_arrhenius_shift(T, log10a, weights=None, T_ref: float = float("nan")) -> ShiftFit:
    """Arrhenius log10 a = Ea / (R ln 10) (1/T - 1/T_ref), T in K, by weighted least squares.

    Linear in Ea, so the estimate is closed-form: Ea = sum w^2 y g / sum w^2 g^2 with
    g = (1/T - 1/T_ref) / (R ln 10).  ``weights`` are 1/sigma per point.

    Parameters
    ----------
    T, log10a : array_like
        Temperatures (degC) and shift factors (decades).
    weights : array_like, optional
        1/sigma per point (default 1).
    T_ref : float
        Reference temperature (degC), where log10 a = 0.

    Returns
    -------
    ShiftFit
    """
    T, y, w = _fit_inputs(T, log10a, weights)
    if not (math.isfinite(T_ref) and T_ref > -KELVIN_OFFSET and np.all(T > -KELVIN_OFFSET)):
        raise ValueError("an Arrhenius fit needs a finite T_ref and temperatures above 0 K")
    g = (1.0 / (T + KELVIN_OFFSET) - 1.0 / (T_ref + KELVIN_OFFSET)) / (GAS_CONSTANT * math.log(10))
    if np.count_nonzero(g) < 1:
        raise ValueError("an Arrhenius fit needs a point away from T_ref")
    Ea = float(np.sum(w**2 * y * g) / np.sum(w**2 * g * g))
    return _shift_fit(ShiftFunction.arrhenius(Ea, T_ref), T, y, w, 1)


def fit_shift_laws(T, log10a, weights, *, T_ref: float, order: int = 3):
    """Every shift law fitted to the same factors: ``({law: ShiftFit or None}, {law: why})``.

    Parameters
    ----------
    T, log10a, weights : array_like
        Temperatures (degC), shift factors, 1/sigma per factor.
    T_ref : float
        Reference temperature (degC).
    order : int
        Order of the polynomial.

    Returns
    -------
    (dict, dict)
        The fits (None where a law cannot be fitted) and the reason for each None.
    """
    fits = {"polynomial": fit_polynomial_shift(T, log10a, weights, order)}
    problems = {}
    for name, fitter in (("wlf", fit_wlf_shift), ("arrhenius", fit_arrhenius_shift)):
        try:
            fits[name] = fitter(T, log10a, weights, T_ref)
        except ValueError as exc:
            fits[name], problems[name] = None, str(exc)
    return fits, problems


# --------------------------------------------------------------------------- driver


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
    curves = _curves_from_frame(df, source, noise)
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
    laws, problems = fit_shift_laws(
        T, est.A, 1.0 / est.sigma_fit, T_ref=T_ref, order=polynomial_order
    )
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
        curves, est, reference, _fits_record(laws, problems, choice, selected_fit)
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
    )


def _fits_record(laws: dict, problems: dict, choice: str, selected_fit: str) -> dict:
    """The ``fits`` block of the shift diagnostics: every law's summary and the choice."""
    return {
        **{name: None if fit is None else fit.summary() for name, fit in laws.items()},
        **{f"{name}_problem": why for name, why in problems.items()},
        "selected": choice,
        "selection_rule": selected_fit,
    }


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
    d, cov_d, chain_chi2, pair_info = _pairwise(curves, min_points, step, source, start)
    A_chain, cov_chain = _chain(d, cov_d, ref)
    A, cov, global_info = A_chain, cov_chain, None
    if refine and len(curves) > 2:
        A, cov, global_info = _global(curves, A_chain, ref, min_points, step)
    return _Estimate(
        A=A,
        cov=cov,
        A_chain=A_chain,
        cov_chain=cov_chain,
        # Fit weights from the std relative to the reference segment (module docstring).
        sigma_fit=_fit_sigma(_std(cov)),
        chain_chi2=chain_chi2,
        pair_info=pair_info,
        global_info=global_info,
    )


def _rereference_estimate(est: _Estimate, T, T_ref: float) -> None:
    """Move the chain and the final shift factors to an off-grid T_ref."""
    sigma_chain = _fit_sigma(_std(est.cov_chain))
    est.A_chain, est.cov_chain, est.chain_offset = _rereference(
        T, est.A_chain, est.cov_chain, T_ref=T_ref, sigma=sigma_chain
    )
    if est.global_info is None:
        est.A, est.cov, est.offset = est.A_chain, est.cov_chain, est.chain_offset
    else:
        est.A, est.cov, est.offset = _rereference(
            T, est.A, est.cov, T_ref=T_ref, sigma=est.sigma_fit
        )


def _reference_note(curve: _Curve, T_ref: float, *, on_grid: bool, offset: float, n: int):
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
