"""Noise of a given master curve, from local cubic residuals in log-log.

A master curve comes without repeated measurements; its point noise is estimated from the
residual of each point from the cubic through its neighbours (:func:`local_cubic_residuals`)
for the bootstrap of master-curve inputs.
"""

from __future__ import annotations

import numpy as np
import pandas as pd


def local_cubic_residuals(x, y) -> np.ndarray:
    """Residual of each point from the cubic through its two neighbours on either side,
    scaled to the point noise: ``e_i = (y_i - p_i(x_i)) / sqrt(1 + sum_j w_ij^2)`` with
    ``p_i(x_i) = sum_j w_ij y_j`` (Lagrange weights), so that for independent noise of one
    sigma each has variance sigma^2 (a difference-based estimate, as Gasser, Sroka and
    Jennen-Steinmetz's with neighbours on one side each; the cubic makes it exact for a
    curve whose shape over four sampling steps is cubic, where the straight line through
    two neighbours would count the curvature of a glass transition as noise). Points
    whose stencil holds coinciding x are skipped.

    Parameters
    ----------
    x, y : array_like
        The curve, sorted by x.

    Returns
    -------
    numpy.ndarray
        One scaled residual per usable point (the two at each end have no stencil).
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.size < 5:
        return np.empty(0)
    centre = np.arange(2, x.size - 2)
    nodes = np.stack([centre - 2, centre - 1, centre + 1, centre + 2])  # (4, m)
    xn = x[nodes]
    ok = np.all(np.diff(xn, axis=0) > 0, axis=0) & (xn[1] < x[centre]) & (x[centre] < xn[2])
    xn, nodes, centre = xn[:, ok], nodes[:, ok], centre[ok]
    w = np.ones_like(xn)
    for j in range(4):
        for k in range(4):
            if k != j:
                w[j] *= (x[centre] - xn[k]) / (xn[j] - xn[k])
    e = y[centre] - np.sum(w * y[nodes], axis=0)
    return e / np.sqrt(1.0 + np.sum(w * w, axis=0))


def curve_noise(frame: pd.DataFrame) -> dict:
    """Noise of a given master curve: sigma of log10 E (time domain) or of log10 E' and
    log10 E'' (frequency domain; with the correlation of the two channels), from the
    residuals of the local cubic through each point's neighbours in log-log
    (:func:`local_cubic_residuals`).

    Parameters
    ----------
    frame : pandas.DataFrame
        :func:`read_master_curve`'s frame (sorted by time or frequency).

    Returns
    -------
    dict
        ``log10_E`` or ``log10_storage``, ``log10_loss`` and ``correlation``: standard
        deviations per point (decades) and the residual correlation.
    """
    if "omega_rad_s" not in frame:
        x = np.log10(frame["time_s"].to_numpy(float))
        e = local_cubic_residuals(x, np.log10(frame["modulus_MPa"].to_numpy(float)))
        return {"log10_E": float(np.sqrt(np.mean(e**2))) if e.size else float("nan")}
    x = np.log10(frame["omega_rad_s"].to_numpy(float))
    e = [
        local_cubic_residuals(x, np.log10(frame[c].to_numpy(float)))
        for c in ("storage_MPa", "loss_MPa")
    ]
    sigma = [float(np.sqrt(np.mean(r**2))) if r.size else float("nan") for r in e]
    scale = sigma[0] * sigma[1] * e[0].size
    return {
        "log10_storage": sigma[0],
        "log10_loss": sigma[1],
        "correlation": float(e[0] @ e[1]) / scale if scale > 0 else 0.0,
    }
