"""The misfit of the overlaps in the bootstrap: a random walk of the isotherms along the axis.

The shift factors' std is the point noise propagated through the pair fits, scaled by the
chain's reduced chi^2 (:mod:`smpvisco.identification.shift.time_domain`, "Uncertainty"):
where the overlaps disagree by more than the points' noise (chi2_red > 1: curves whose shapes
differ, a material that is not thermorheologically simple), the std grows by the Birge
factor sqrt(chi2_red). A bootstrap replicate redraws the point noise only, so its factors
spread as the unscaled std: by the Birge factor too narrow. The part missing,

    v_k = std_k^2 (1 - 1 / chi2_red)       (chi2_red > 1; else nothing is added),

is drawn as an offset of each isotherm along the log time (or log frequency) axis, before
the replicate is shifted. The std is relative to the reference isotherm and accumulates along
the chain, so the offsets are a random walk out from the reference (the isotherm of least
std): the increment between neighbours has the variance max(0, v_k - v_neighbour), and the
offset of isotherm k has the variance v_k, and an offset moves the isotherm's factor by
itself (tests/test_misfit_draws.py).

Where the point noise alone already moves the pair fits between minima (flat stretches of
a sweep, large misfit), the replicates spread wider than the linearised std: on pyvisco's
real sweeps (chi2_red ~ 84) the point-noise replicates alone spread 1.7-2.6 x the reported
std; the walk adds its variance to that, it does not replace it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from smpvisco.identification.shift.law_crossval import birge_factor


@dataclass(frozen=True)
class MisfitWalk:
    """Per isotherm (sorted by temperature) the std of the walk's increment toward it."""

    labels: tuple
    increment_std: np.ndarray
    reference: int
    birge_factor: float

    def offsets(self, rng) -> dict:
        """One draw: isotherm label -> offset along the axis (decades), 0 at the reference."""
        z = rng.standard_normal(len(self.labels))
        steps = self.increment_std * z
        offsets = np.zeros(len(self.labels))
        for k in range(self.reference + 1, len(self.labels)):
            offsets[k] = offsets[k - 1] + steps[k]
        for k in range(self.reference - 1, -1, -1):
            offsets[k] = offsets[k + 1] + steps[k]
        return dict(zip(self.labels, offsets, strict=True))

    def notes(self) -> dict:
        return {
            "misfit": "isotherms offset along the axis by a random walk from the reference "
            "whose variance is std^2 (1 - 1/chi2_red): the spread the chain's chi^2 adds to "
            "the point noise",
            "birge_factor": self.birge_factor,
        }


def misfit_walk(factors: pd.DataFrame, chain_chi2_reduced) -> MisfitWalk | None:
    """The walk of :mod:`this module <smpvisco.analysis.uncertainty.misfit_draws>` for the
    data's shift factors (``segment, temperature_C, log10_aT_std``); None when the chi^2 is
    at most 1 or not known.

    Parameters
    ----------
    factors : DataFrame
        The data's shift factors.
    chain_chi2_reduced : float or None
        The chain's reduced chi^2 (shift metrics ``chain_chi2_reduced``).

    Returns
    -------
    MisfitWalk or None
    """
    factor = birge_factor(chain_chi2_reduced)
    if factor <= 1.0:
        return None
    ordered = factors.sort_values("temperature_C")
    std = ordered["log10_aT_std"].to_numpy(dtype=float)
    if not np.all(np.isfinite(std)):
        return None
    variance = std**2 * (1.0 - 1.0 / factor**2)
    reference = int(np.argmin(std))
    increment = np.zeros(std.size)
    for k in range(std.size):
        if k == reference:
            continue
        toward = k - 1 if k > reference else k + 1
        increment[k] = max(0.0, variance[k] - variance[toward])
    return MisfitWalk(tuple(ordered["segment"].astype(str)), np.sqrt(increment), reference, factor)


def offset_isotherms(frame: pd.DataFrame, offsets: dict) -> pd.DataFrame:
    """The replicate with each isotherm moved along its axis by its offset (decades): the
    times of a relaxation segment multiplied by 10^offset, or the frequencies of a sweep
    divided by it (either moves its shift factor by +offset)."""
    out = frame.copy()
    shift = out["segment"].astype(str).map(offsets).fillna(0.0).to_numpy(dtype=float)
    if "time_s" in out:
        out["time_s"] = out["time_s"].to_numpy(dtype=float) * 10.0**shift
    else:
        out["omega_rad_s"] = out["omega_rad_s"].to_numpy(dtype=float) / 10.0**shift
    return out
