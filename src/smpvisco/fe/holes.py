"""Hole shape measures at mid-thickness, and the recovery-sequence metric of claim 8.

Hole outline: the hole-wall nodes of the top and bottom node layers averaged (with one
element layer the trilinear field at mid-thickness is exactly that average), ordered
counter-clockwise, read as a closed polygon. Its area A, centroid c and central second
moments of area

    M = int_hole (x - c)(x - c)^T dA

follow from the polygon formulas (Green's theorem, exact for the polygon). For an ellipse
with semi-axes a >= b, M has eigenvalues pi a^3 b / 4 and pi a b^3 / 4, so the aspect ratio
is  AR = sqrt(lambda_max / lambda_min) = a / b  and the orientation is the direction of the
eigenvector of lambda_max (degrees in [-90, 90) from the x axis).

Recovery metric (paper Sec. 4, Fig. 8: "no pronounced recovery until 70 degC; the holes open
until 85 degC, then close to ellipses of larger aspect ratio until 125 degC, then reopen;
full recovery at 170 degC"), from the mean aspect ratio AR(T) on the heating segment:

- onset: first T where |AR - AR(start)| exceeds ``onset_fraction`` of the largest change;
- most open: the first local minimum of AR after the onset;
- most closed: the largest AR after that minimum (before the end of heating);
- complete: first T after the most-closed point where AR - AR_ref falls below
  ``complete_fraction`` x (AR_closed - AR_ref), AR_ref the undeformed mean aspect ratio.
A feature that the curve does not show is reported as NaN (not invented).

:func:`aspect_heating_curve` reads that curve from a run's holes table (pandas only: the
figure and band jobs that read it need not load the FE solver and its numba kernels).
"""

from __future__ import annotations

import numpy as np


def polygon_moments(xy: np.ndarray):
    """Area, centroid (2,) and central second-moment tensor (2, 2) of closed polygon(s).

    ``xy`` (..., n, 2), vertices counter-clockwise (a clockwise polygon gives a negative area).
    """
    x, y = xy[..., 0], xy[..., 1]
    xn, yn = np.roll(x, -1, axis=-1), np.roll(y, -1, axis=-1)
    c = x * yn - xn * y
    area = 0.5 * c.sum(-1)
    cx = ((x + xn) * c).sum(-1) / (6.0 * area)
    cy = ((y + yn) * c).sum(-1) / (6.0 * area)
    ixx = ((x * x + x * xn + xn * xn) * c).sum(-1) / 12.0  # int x^2 dA
    iyy = ((y * y + y * yn + yn * yn) * c).sum(-1) / 12.0  # int y^2 dA
    ixy = ((x * yn + 2 * x * y + 2 * xn * yn + xn * y) * c).sum(-1) / 24.0  # int x y dA
    M = np.empty(area.shape + (2, 2))
    M[..., 0, 0] = ixx - area * cx * cx
    M[..., 1, 1] = iyy - area * cy * cy
    M[..., 0, 1] = M[..., 1, 0] = ixy - area * cx * cy
    return area, np.stack([cx, cy], axis=-1), M


def aspect_and_orientation(M: np.ndarray):
    """Aspect ratio sqrt(l_max/l_min) and major-axis angle in degrees [-90, 90)."""
    lam, vec = np.linalg.eigh(M)
    ar = np.sqrt(lam[..., 1] / lam[..., 0])
    major = vec[..., :, 1]
    angle = np.degrees(np.arctan2(major[..., 1], major[..., 0]))
    angle = (angle + 90.0) % 180.0 - 90.0
    return ar, angle


def hole_outlines(cell, displacement: np.ndarray) -> np.ndarray:
    """Deformed hole outlines at mid-thickness, (4, n, 2)."""
    x = cell.points + displacement
    nodes = cell.hole_nodes  # (4, layers + 1, n)
    layers = nodes.shape[1] - 1
    if layers % 2 == 0:
        mid = x[nodes[:, layers // 2], :2]
    else:
        lo, hi = nodes[:, layers // 2], nodes[:, layers // 2 + 1]
        mid = 0.5 * (x[lo, :2] + x[hi, :2])
    return mid


def hole_shapes(cell, displacement: np.ndarray) -> dict:
    """Per hole: aspect ratio, orientation (deg), area ratio to the undeformed hole."""
    area, centre, M = polygon_moments(hole_outlines(cell, displacement))
    area0, _, _ = polygon_moments(hole_outlines(cell, np.zeros_like(cell.points)))
    ar, angle = aspect_and_orientation(M)
    return {
        "aspect_ratio": ar,
        "orientation_deg": angle,
        "area_ratio": area / area0,
        "centroid": centre,
        "moments": M,
    }


def alternating_pattern(orientation_deg: np.ndarray, tolerance_deg: float = 20.0) -> bool:
    """Holes 0-1 and 0-2 (neighbours) perpendicular, 0-3 (diagonal) parallel."""

    def diff(a, b):
        d = abs(a - b) % 180.0
        return min(d, 180.0 - d)

    o = orientation_deg
    return (
        diff(o[0], o[1]) > 90.0 - tolerance_deg
        and diff(o[0], o[2]) > 90.0 - tolerance_deg
        and diff(o[0], o[3]) < tolerance_deg
        and diff(o[1], o[2]) < tolerance_deg
    )


def _first_crossing(T, y, level):
    idx = np.flatnonzero(y >= level)
    if idx.size == 0:
        return float("nan")
    i = idx[0]
    if i == 0:
        return float(T[0])
    t = (level - y[i - 1]) / (y[i] - y[i - 1])
    return float(T[i - 1] + t * (T[i] - T[i - 1]))


def recovery_sequence(
    T: np.ndarray,
    aspect: np.ndarray,
    aspect_reference: float = 1.0,
    onset_fraction: float = 0.05,
    complete_fraction: float = 0.05,
    extremum_prominence: float = 0.02,
) -> dict:
    """Onset, most-open, most-closed and completion temperatures of the heating curve.

    ``T`` must increase (the heating segment); ``aspect`` the mean hole aspect ratio there.
    A local minimum/maximum counts only if AR changes by ``extremum_prominence`` (absolute)
    on both sides, so that round-off wiggles are not taken for the paper's features.
    """
    T = np.asarray(T, dtype=float)
    ar = np.asarray(aspect, dtype=float)
    out = {k: float("nan") for k in ("onset_C", "most_open_C", "most_closed_C", "complete_C")}
    out.update(
        {k: float("nan") for k in ("aspect_start", "aspect_open", "aspect_closed", "aspect_end")}
    )
    if T.size < 3:
        return out
    out["aspect_start"], out["aspect_end"] = float(ar[0]), float(ar[-1])
    change = np.abs(ar - ar[0])
    if change.max() <= 0:
        return out
    out["onset_C"] = _first_crossing(T, change, onset_fraction * change.max())
    i0 = int(np.searchsorted(T, out["onset_C"]))

    # first local minimum after the onset: AR rises by the prominence afterwards
    i_min = None
    running_min = i0
    for i in range(i0, T.size):
        if ar[i] < ar[running_min]:
            running_min = i
        if ar[i] - ar[running_min] > extremum_prominence and ar[i0] - ar[running_min] > (
            extremum_prominence
        ):
            i_min = running_min
            break
    if i_min is None:
        return out
    out["most_open_C"], out["aspect_open"] = float(T[i_min]), float(ar[i_min])
    i_max = i_min + int(np.argmax(ar[i_min:]))
    if ar[i_max] - ar[-1] <= extremum_prominence:
        return out
    out["most_closed_C"], out["aspect_closed"] = float(T[i_max]), float(ar[i_max])
    excess = ar[i_max:] - aspect_reference
    level = complete_fraction * (ar[i_max] - aspect_reference)
    out["complete_C"] = _first_crossing(T[i_max:], -excess, -level)
    return out


def aspect_heating_curve(holes, segment: str):
    """(T, mean hole aspect ratio) on the recovery heating, starting from the state right
    before it (the end of the release); None when the segment was not reached."""
    part = holes[holes["segment"] == segment]
    if part.empty:
        return None
    curve = part.groupby("step").agg(
        temperature_C=("temperature_C", "first"), aspect_ratio=("aspect_ratio", "mean")
    )
    T, ar = curve["temperature_C"].to_numpy(), curve["aspect_ratio"].to_numpy()
    before = holes[holes["step"] < curve.index.min()]
    if not before.empty:
        last = before[before["step"] == before["step"].max()]
        T = np.concatenate([[float(last["temperature_C"].iloc[0])], T])
        ar = np.concatenate([[float(last["aspect_ratio"].mean())], ar])
    return T, ar
