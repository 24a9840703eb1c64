"""Frequency-domain input: isothermal frequency sweeps -> shift factors -> master curve.

Reading (``dataset.format: frequency``). Each file (CSV, ``.xlsx``, ``.xls``; see
:mod:`smpvisco.identification.tables`) holds one isothermal sweep or many (a long table
with a ``segment`` or ``temperature`` column). Columns by role: ``frequency`` (Hz or
rad/s), ``storage`` and ``loss``, or ``complex`` (|E*|) and ``tan_delta``, or ``storage``
and ``tan_delta``; ``temperature`` as a column or as ``# temperature [degC]: ...``
metadata. Rows are grouped into sweeps by ``segment`` if present, else by temperature
(readings within ``temperature_tolerance_C`` of each other form one sweep).

Shifting. With a(T) as in the time domain (tau -> tau a(T)), E*(omega, T) =
E*_ref(omega a(T)); on x = log10(1/omega) the convention of
:mod:`smpvisco.identification.tts` holds unchanged: x_r = x - log10 aT. E' and E'' are
shifted *jointly*: the pair mismatch of sweeps i, j at d = log10 a_i - log10 a_j stacks,
for both channels c, the vertical log-log distances of each sweep's points from the other
sweep's not-a-knot cubic spline, r = (y_ic - f_jc(x_i - d)) / s_c (and the mirror term),
s_c = sqrt(sigma_ic^2 + sigma_jc^2), sigma the per-sweep, per-channel noise from the
residual of a smooth polynomial (as in tts). Neighbour pairs: grid scan (every shift with
at least ``min_overlap_points`` points of each sweep in the overlap), then Gauss-Newton on
the fixed overlap set until the set is stable. Uncertainty as in the time domain: linear
propagation of the point noise through the estimating equation W^T r = 0, W the residual
derivative taken from each channel's smooth polynomial model (degree <= 5), as tts does
(sandwich; the splines are linear in the points, so each point counts as data and through
its neighbour's interpolant), scaled by the reduced chi^2, then through the chain sums
and, for an off-grid T_ref, through the local cubic re-referencing of tts. No global
all-pairs refinement (tts ``refine``) is done.

Prony series. E'(omega) = E_eq + sum E_i x_i^2/(1 + x_i^2), E'' = sum E_i x_i/(1 + x_i^2),
x_i = omega tau_i: non-negative moduli fitted to log10 E' and log10 E'' jointly on a
fixed log-uniform tau grid, by the same Gauss-Newton NNLS steps as
:mod:`smpvisco.identification.prony_fit`. The time-domain master curve the rest of the
chain reads (spectrum, staircase, figures) is E(t) of a dense such fit (``dense_per_decade``
terms per decade) on t = 1/omega over the span of the shifted data.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline
from scipy.optimize import nnls

from smpvisco.core.errors import InputError
from smpvisco.identification import tables
from smpvisco.identification.tts import SELECTIONS, fit_metrics, solve_on_overlap

LN10 = math.log(10.0)
SWEEP_COLUMNS = ("segment", "temperature_C", "omega_rad_s", "storage_MPa", "loss_MPa")
REREFERENCE_POINTS = 4
_MAX_GAUSS_NEWTON = 30


# --------------------------------------------------------------------------- reading


def storage_and_loss(table, columns=None, units=None) -> tuple[np.ndarray, np.ndarray]:
    """E' and E'' (MPa) from storage + loss, complex + tan d, or storage + tan d columns.

    Parameters
    ----------
    table : tables.Table
        The table read.
    columns, units : mapping, optional
        ``dataset.columns`` / ``dataset.units``.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
    """
    found = {
        r: tables.find_column(table, r, columns)
        for r in ("storage", "loss", "complex", "tan_delta")
    }

    def get(role):
        return tables.numeric(table, found[role], role, units)

    if found["storage"] and found["loss"]:
        storage, loss = get("storage"), get("loss")
    elif found["complex"] and found["tan_delta"]:
        delta = np.arctan(get("tan_delta"))
        storage, loss = get("complex") * np.cos(delta), get("complex") * np.sin(delta)
    elif found["storage"] and found["tan_delta"]:
        storage = get("storage")
        loss = storage * get("tan_delta")
    else:
        raise InputError(
            table.source,
            "need storage and loss moduli, or complex modulus and tan delta, or storage "
            f"modulus and tan delta (columns: {sorted(table.columns)}; map them in "
            "dataset.columns)",
        )
    for values, role in ((storage, "storage"), (loss, "loss")):
        bad = np.flatnonzero(values <= 0)
        if bad.size:
            name = found[role] or found["tan_delta"]
            raise InputError(
                table.source,
                f"{role} modulus must be positive",
                where=f"row {table.rows[bad[0]]}, column {name!r}",
            )
    return storage, loss


def _temperatures(table, columns, units) -> np.ndarray:
    name = tables.find_column(table, "temperature", columns)
    if name is not None:
        return tables.numeric(table, name, "temperature", units)
    meta = table.metadata.get("temperature") or table.metadata.get("temperature_setpoint")
    if meta is None:
        raise InputError(
            table.source,
            "no temperature column and no '# temperature [degC]: ...' line",
        )
    value, unit = meta
    unit = unit or (units or {}).get("temperature")
    one = tables.Table(table.source, {"t": pd.Series([value])}, {"t": unit}, np.array([1]))
    return np.full(len(table.rows), tables.numeric(one, "t", "temperature")[0])


def _group(table, T, columns, tolerance) -> np.ndarray:
    segment = tables.find_column(table, "segment", columns)
    if segment is not None:
        return table.columns[segment].astype(str).str.strip().to_numpy()
    order = np.argsort(T, kind="stable")
    labels = np.empty(T.size, dtype=object)
    start, k = 0, 0
    for n in range(1, T.size + 1):
        if n == T.size or T[order[n]] - T[order[start]] > tolerance:
            labels[order[start:n]] = f"{Path(table.source).stem}_{k + 1}"
            start, k = n, k + 1
    return labels


def read_frequency_sweeps(files, options: Mapping | None = None) -> pd.DataFrame:
    """Read isothermal frequency sweeps from CSV / spreadsheet files.

    Parameters
    ----------
    files : iterable of str or Path
        One sweep per file, or long tables of several.
    options : mapping, optional
        ``dataset`` + ``ingest`` config keys: ``columns``, ``units``, ``sheet``,
        ``temperature_tolerance_C``.

    Returns
    -------
    pandas.DataFrame
        ``segment, temperature_C, omega_rad_s, storage_MPa, loss_MPa`` (the sweep's mean
        temperature; sorted by temperature and frequency).
    """
    options = dict(options or {})
    columns, units = options.get("columns"), options.get("units")
    tolerance = float(options.get("temperature_tolerance_C", 1.0))
    parts, errors = [], []
    for path in files:
        try:
            table = tables.read_table(path, sheet=options.get("sheet"))
            if tables.find_column(table, "time", columns) and not tables.find_column(
                table, "frequency", columns
            ):
                raise InputError(
                    path,
                    "a time column but no frequency column: this is "
                    "relaxation data (dataset.format: segments or long)",
                )
            fname = tables.find_column(table, "frequency", columns)
            if fname is None:
                raise InputError(path, f"no frequency column (columns: {sorted(table.columns)})")
            omega = tables.numeric(table, fname, "frequency", units)
            storage, loss = storage_and_loss(table, columns, units)
            T = _temperatures(table, columns, units)
            labels = _group(table, T, columns, tolerance)
            columns_read = {"T": T, "omega": omega, "storage": storage, "loss": loss}
            parts.append(_sweeps_of_file(path, labels, columns_read, tolerance))
        except InputError as exc:
            errors.append(exc)
    if errors:
        raise InputError("frequency sweeps", "; ".join(str(e) for e in errors[:5]))
    if not parts:
        raise InputError("frequency sweeps", "no files")
    frame = pd.concat(parts, ignore_index=True)
    if frame["segment"].duplicated().any() and len(parts) > 1:
        frame["segment"] = frame["segment"]  # labels are per file already
    return frame.sort_values(["temperature_C", "omega_rad_s"], ignore_index=True)


def _sweeps_of_file(path, labels, values: dict, tolerance) -> pd.DataFrame:
    T, omega, storage, loss = (values[k] for k in ("T", "omega", "storage", "loss"))
    out = []
    for label in pd.unique(labels):
        take = np.flatnonzero(labels == label)
        if np.ptp(T[take]) > 2.0 * tolerance:
            raise InputError(
                path,
                f"sweep {label!r} spans {np.ptp(T[take]):.3g} degC: not isothermal",
                where="column 'temperature'",
            )
        order = take[np.argsort(omega[take], kind="stable")]
        if np.any(np.diff(omega[order]) <= 0) or order.size < 4:
            raise InputError(path, f"sweep {label!r}: needs >= 4 distinct frequencies")
        tables.check_frequency(path, omega[order], storage[order], label)
        out.append(
            pd.DataFrame(
                {
                    "segment": str(label),
                    "temperature_C": float(np.mean(T[take])),
                    "omega_rad_s": omega[order],
                    "storage_MPa": storage[order],
                    "loss_MPa": loss[order],
                }
            )
        )
    return pd.concat(out, ignore_index=True)


# --------------------------------------------------------------------------- shifting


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


def _smooth(x, y):
    return np.polynomial.Polynomial.fit(x, y, min(5, x.size - 2))


def _noise(x, y) -> float:
    fit = _smooth(x, y)
    return math.sqrt(float(np.sum((y - fit(x)) ** 2)) / max(x.size - fit.degree() - 1, 1))


def sweep_noise(frame: pd.DataFrame) -> dict:
    """Per-sweep, per-channel noise of log10 E' and log10 E'' (the shift's own estimate).

    sigma of each channel is the residual standard deviation about the smooth polynomial
    in log10(1/omega) that the shift uses (degree <= 5, :func:`shift_sweeps`); the
    correlation of the two channels' residuals at the same points is pooled over all
    sweeps (E' and E'' come from one amplitude ratio and one phase angle, so their errors
    need not be independent).

    Parameters
    ----------
    frame : pandas.DataFrame
        ``segment, omega_rad_s, storage_MPa, loss_MPa``.

    Returns
    -------
    dict
        ``sweeps``: per sweep ``segment``, ``noise_log10_storage``, ``noise_log10_loss``;
        ``correlation``: the pooled residual correlation of the two channels.
    """
    sweeps, residuals = [], []
    for label, g in frame.groupby("segment", sort=False):
        x = -np.log10(g["omega_rad_s"].to_numpy(float))
        y = [np.log10(g[c].to_numpy(float)) for c in ("storage_MPa", "loss_MPa")]
        fits = [_smooth(x, channel) for channel in y]
        r = [channel - fit(x) for channel, fit in zip(y, fits, strict=True)]
        residuals.append(np.vstack(r))
        sweeps.append(
            {
                "segment": str(label),
                "noise_log10_storage": _noise(x, y[0]),
                "noise_log10_loss": _noise(x, y[1]),
            }
        )
    r = np.hstack(residuals)
    scale = math.sqrt(float(r[0] @ r[0]) * float(r[1] @ r[1]))
    return {"sweeps": sweeps, "correlation": float(r[0] @ r[1]) / scale if scale > 0 else 0.0}


def _sweeps(frame: pd.DataFrame, source) -> list[_Sweep]:
    for name in SWEEP_COLUMNS:
        if name not in frame.columns:
            raise InputError(source, "missing column", where=f"column {name!r}")
    raw = []
    for label, g in frame.groupby("segment", sort=False):
        g = g.sort_values("omega_rad_s", ascending=False)  # x = -log10 omega increasing
        x = -np.log10(g["omega_rad_s"].to_numpy(float))
        y = np.vstack(
            [np.log10(g["storage_MPa"].to_numpy(float)), np.log10(g["loss_MPa"].to_numpy(float))]
        )
        raw.append((str(label), float(g["temperature_C"].mean()), x, y))
    if len(raw) < 2:
        raise InputError(
            source,
            "at least two isothermal sweeps are needed for shifting "
            "(one curve at T_ref is a master curve: dataset.format: master_curve)",
        )
    raw.sort(key=lambda r: r[1])
    sig = np.array([[_noise(x, y[c]) for c in (0, 1)] for _, _, x, y in raw])
    floor = 0.1 * np.median(sig, axis=0)
    sig = np.maximum(sig, np.maximum(floor, 1e-12))
    sweeps, offset = [], 0
    for (label, T, x, y), s in zip(raw, sig, strict=True):
        splines = tuple(CubicSpline(x, y[c]) for c in (0, 1))
        bases = (CubicSpline(x, np.eye(x.size)),) * 2
        slopes = tuple(_smooth(x, y[c]).deriv() for c in (0, 1))
        sweeps.append(_Sweep(label, T, x, y, s, offset, splines, bases, slopes))
        offset += 2 * x.size
    return sweeps


def _masks(a: _Sweep, b: _Sweep, d):
    u, v = a.x - d, b.x + d
    return (u >= b.x[0]) & (u <= b.x[-1]), (v >= a.x[0]) & (v <= a.x[-1])


def _pair(a: _Sweep, b: _Sweep, d, masks, with_data=False):
    """Residuals, dr/dd, the smoothed dr/dd (W) and (optionally) dr/dy."""
    ma, mb = masks
    na = a.x.size
    r, J, W, rows = [], [], [], []
    for c in (0, 1):
        s = math.hypot(a.sigma[c], b.sigma[c])
        u, v = a.x[ma] - d, b.x[mb] + d
        r += [(a.y[c][ma] - b.splines[c](u)) / s, (b.y[c][mb] - a.splines[c](v)) / s]
        J += [b.splines[c](u, 1) / s, -a.splines[c](v, 1) / s]
        W += [b.slopes[c](u) / s, -a.slopes[c](v) / s]
        if with_data:
            block = np.zeros((u.size + v.size, 2 * na + 2 * b.x.size))
            ia, ib = c * na, 2 * na + c * b.x.size
            block[np.arange(u.size), ia + np.flatnonzero(ma)] = 1.0 / s
            block[: u.size, ib : ib + b.x.size] = -b.bases[c](u) / s
            block[u.size + np.arange(v.size), ib + np.flatnonzero(mb)] = 1.0 / s
            block[u.size :, ia : ia + na] = -a.bases[c](v) / s
            rows.append(block)
    r, J, W = np.concatenate(r), np.concatenate(J), np.concatenate(W)
    return r, J, W, (np.vstack(rows) if with_data else None)


def _scan(a: _Sweep, b: _Sweep, min_points, step, source) -> float:
    grid = np.arange(a.x[0] - b.x[-1], a.x[-1] - b.x[0] + 0.5 * step, step)
    best, best_d = math.inf, None
    for d in grid:
        masks = _masks(a, b, d)
        if min(np.count_nonzero(masks[0]), np.count_nonzero(masks[1])) < min_points:
            continue
        r = _pair(a, b, d, masks)[0]
        value = float(r @ r) / r.size
        if value < best:
            best, best_d = value, float(d)
    if best_d is None:
        raise InputError(
            source,
            f"sweeps {a.label!r} ({a.temperature:.2f} degC) and {b.label!r} "
            f"({b.temperature:.2f} degC) overlap by fewer than {min_points} points of each "
            "at every shift: shifting between them is impossible",
        )
    return best_d


def _solve_pair(a, b, d, step):
    return solve_on_overlap(lambda d_: _masks(a, b, d_), lambda d_, m: _pair(a, b, d_, m), d, step)


def _neighbour_shifts(sweeps, min_points, step, source):
    n_data = sum(2 * s.x.size for s in sweeps)
    d = np.empty(len(sweeps) - 1)
    G = np.zeros((d.size, n_data))
    sig2 = np.concatenate([np.repeat(s.sigma, s.x.size) for s in sweeps]) ** 2
    chi2, n_res = 0.0, 0
    for k in range(d.size):
        a, b = sweeps[k], sweeps[k + 1]
        d[k], masks = _solve_pair(a, b, _scan(a, b, min_points, step, source), step)
        r, J, W, dy = _pair(a, b, d[k], masks, with_data=True)
        g = -(W @ dy) / float(W @ J)
        na = 2 * a.x.size
        G[k, a.offset : a.offset + na] = g[:na]
        G[k, b.offset : b.offset + 2 * b.x.size] = g[na:]
        chi2 += float(r @ r)
        n_res += r.size
    chi2_red = chi2 / max(n_res - d.size, 1)
    return d, (G * sig2) @ G.T * chi2_red, chi2_red


def _chain(d, cov_d, ref):
    n = d.size + 1
    L = np.zeros((n, d.size))
    for k in range(n):
        if k < ref:
            L[k, k:ref] = 1.0
        elif k > ref:
            L[k, ref:k] = -1.0
    return L @ d, L @ cov_d @ L.T


def _rereference(T, A, cov, T_ref, sigma):
    """Subtract the local cubic through the sweeps nearest T_ref (as tts does)."""
    idx = np.argsort(np.abs(T - T_ref))[: min(REREFERENCE_POINTS, T.size)]
    order = min(3, idx.size - 1)
    scale = max(0.5 * np.ptp(T[idx]), 1e-12)
    V = np.vander((T[idx] - T_ref) / scale, order + 1)
    W = 1.0 / sigma[idx] ** 2
    coef_map = np.linalg.solve(V.T @ (W[:, None] * V), V.T * W)
    c = np.zeros(T.size)
    c[idx] = coef_map[-1]
    M = np.eye(T.size) - np.outer(np.ones(T.size), c)
    return A - float(c @ A), M @ cov @ M.T


def _fit_sigma(std):
    positive = std[std > 0]
    floor = 0.1 * np.median(positive) if positive.size else 1.0
    return np.sqrt(std**2 + max(floor, 1e-12) ** 2)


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
        As for :func:`smpvisco.identification.tts.shift_segments`.
    source : str
        Names the input in error messages.

    Returns
    -------
    dict
        ``factors`` (segment, temperature_C, log10_aT, log10_aT_std), ``shift_fit`` dict,
        ``master_frequency`` (segment, temperature_C, log10_omega_reduced, log10_storage,
        log10_loss) and ``metrics``.
    """
    from smpvisco.identification.master_input import fit_given_factors

    if selected_fit not in SELECTIONS:
        raise InputError("mastercurve options", f"unknown selection {selected_fit!r}")
    sweeps = _sweeps(frame, source)
    T = np.array([s.temperature for s in sweeps])
    if not (T.min() - reference_tolerance_C <= T_ref <= T.max() + reference_tolerance_C):
        raise InputError(
            "mastercurve options",
            f"T_ref = {T_ref} degC lies outside the sweep "
            f"temperatures {T.min():.2f}..{T.max():.2f} degC",
            "T_ref",
        )
    d, cov_d, chi2_red = _neighbour_shifts(
        sweeps, int(min_overlap_points), float(grid_step_decades), source
    )
    ref = int(np.argmin(np.abs(T - T_ref)))
    A, cov = _chain(d, cov_d, ref)
    on_grid = abs(T[ref] - T_ref) <= reference_tolerance_C
    if not on_grid:
        A, cov = _rereference(T, A, cov, T_ref, _fit_sigma(np.sqrt(np.clip(np.diag(cov), 0, None))))
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    factors = pd.DataFrame(
        {
            "segment": [s.label for s in sweeps],
            "temperature_C": T,
            "log10_aT": A,
            "log10_aT_std": std,
        }
    )
    shift_fit = fit_given_factors(factors, T_ref, polynomial_order, selected_fit)
    shift_fit["source"] = "frequency sweeps, E' and E'' shifted jointly"
    metrics, master = _sweep_outputs(sweeps, A, shift_fit, T_ref=T_ref)
    metrics.update(
        log10_aT_std_max=float(std.max()),
        chain_chi2_reduced=chi2_red,
        reference_on_grid=bool(on_grid),
    )
    return {
        "factors": factors,
        "shift_fit": shift_fit,
        "master_frequency": master,
        "metrics": metrics,
    }


def _sweep_outputs(sweeps, A, shift_fit, *, T_ref):
    """Metrics of the shift fits and the shifted sweeps frame of :func:`shift_sweeps`."""
    metrics = {
        "input": "frequency",
        "n_segments": len(sweeps),
        "T_ref": float(T_ref),
        **fit_metrics(shift_fit),
    }
    master = pd.concat(
        [
            pd.DataFrame(
                {
                    "segment": s.label,
                    "temperature_C": s.temperature,
                    "log10_omega_reduced": -(s.x - a),
                    "log10_storage": s.y[0],
                    "log10_loss": s.y[1],
                }
            )
            for s, a in zip(sweeps, A, strict=True)
        ],
        ignore_index=True,
    )
    return metrics, master


# --------------------------------------------------------------------------- Prony fit


@dataclass(frozen=True, eq=False)
class FrequencyFit:
    """Non-negative Prony moduli fitted to E' and E'' jointly on a fixed tau grid."""

    tau: np.ndarray  # s, descending
    E: np.ndarray  # MPa
    E_eq: float
    rms_log10_storage: float
    rms_log10_loss: float

    def relaxation_modulus(self, t):
        t = np.asarray(t, dtype=float)
        return self.E_eq + np.exp(-t[:, None] / self.tau[None, :]) @ self.E


def _design(omega, tau):
    x = omega[:, None] * tau[None, :]
    storage = np.column_stack([np.ones_like(omega), x * x / (1.0 + x * x)])
    loss = np.column_stack([np.zeros_like(omega), x / (1.0 + x * x)])
    return storage, loss


def fit_frequency_prony(log10_omega, log10_storage, log10_loss, tau, E_eq=None) -> FrequencyFit:
    """Joint least-squares fit of log10 E' and log10 E'' (Gauss-Newton NNLS steps).

    Parameters
    ----------
    log10_omega : array_like
        Reduced angular frequencies (rad/s).
    log10_storage, log10_loss : array_like
        The shifted moduli (MPa).
    tau : array_like
        Relaxation times (s), descending.
    E_eq : float, optional
        Equilibrium modulus held fixed (None: fitted, >= 0).

    Returns
    -------
    FrequencyFit
    """
    omega = 10.0 ** np.asarray(log10_omega, dtype=float)
    tau = np.asarray(tau, dtype=float)
    ys = np.asarray(log10_storage, dtype=float), np.asarray(log10_loss, dtype=float)
    S, L = _design(omega, tau)
    A = np.vstack([S, L])
    fixed = np.zeros(A.shape[0])
    if E_eq is not None:  # E_eq enters E' only
        fixed[: omega.size] = float(E_eq)
        A = A[:, 1:]
    target = np.concatenate(ys) * LN10
    model = 10.0 ** np.concatenate(ys)
    best, best_rms = None, math.inf
    for _ in range(_MAX_GAUSS_NEWTON):
        rhs = 1.0 + target - np.log(model) - fixed / model
        x, _ = nnls(A / model[:, None], rhs, maxiter=50 * A.shape[1])
        candidate = np.maximum(fixed + A @ x, 1e-300)
        rms = float(np.sqrt(np.mean((np.log10(candidate) - target / LN10) ** 2)))
        if not rms < best_rms * (1.0 - 1e-6):
            if rms < best_rms:
                best, best_rms = x, rms
            break
        best, best_rms, model = x, rms, candidate
    m = omega.size
    fitted = np.log10(np.maximum(fixed + A @ best, 1e-300))
    if E_eq is not None:
        best = np.concatenate([[float(E_eq)], best])
    return FrequencyFit(
        tau,
        best[1:],
        float(best[0]),
        float(np.sqrt(np.mean((fitted[:m] - ys[0]) ** 2))),
        float(np.sqrt(np.mean((fitted[m:] - ys[1]) ** 2))),
    )


def time_domain_master(
    master_frequency: pd.DataFrame, T_ref, dense_per_decade=3.0, points_per_decade=20
) -> tuple[pd.DataFrame, FrequencyFit]:
    """E(t) at T_ref from the shifted sweeps, through a dense joint Prony fit.

    Parameters
    ----------
    master_frequency : pandas.DataFrame
        ``log10_omega_reduced, log10_storage, log10_loss`` (from :func:`shift_sweeps`).
    T_ref : float
        Reference temperature (degC), written in the frame.
    dense_per_decade : float
        Terms per decade of the conversion fit.
    points_per_decade : int
        Sampling of the time-domain curve, t = 1/omega over the data span.

    Returns
    -------
    (pandas.DataFrame, FrequencyFit)
        ``segment, temperature_C, log10_t_reduced, log10_E`` and the conversion fit.
    """
    lw = master_frequency["log10_omega_reduced"].to_numpy(float)
    lo, hi = -lw.max(), -lw.min()  # log10 t = -log10 omega
    n = max(2, math.ceil(dense_per_decade * (hi - lo)) + 1)
    tau = 10.0 ** np.linspace(hi, lo, n)
    fit = fit_frequency_prony(
        lw, master_frequency["log10_storage"], master_frequency["log10_loss"], tau
    )
    log10_t = np.linspace(lo, hi, max(4, math.ceil(points_per_decade * (hi - lo)) + 1))
    curve = pd.DataFrame(
        {
            "segment": "from_frequency",
            "temperature_C": float(T_ref),
            "log10_t_reduced": log10_t,
            "log10_E": np.log10(fit.relaxation_modulus(10.0**log10_t)),
        }
    )
    return curve, fit
