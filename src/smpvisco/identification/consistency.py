"""The physical consistency checks of one run, in one record (figures and warnings).

:func:`consistency_checks` runs, on what the shift produced:

- frequency inputs (the shifted sweeps ``master_frequency``): the Kramers-Kronig check
  (:mod:`smpvisco.identification.kramers_kronig`), the van Gurp-Palmen mismatch of
  neighbouring isotherms, each isotherm's distance from the model-free master curve and the
  adjacent-isotherm mismatch (:mod:`smpvisco.identification.superposition`), each sweep
  judged against its own noise (:func:`smpvisco.identification.sweep_noise.sweep_noise`'s
  definition, passed in);
- relaxation segments (``master_curve``): the distance of each segment from the master curve.

Each check that fails adds one line to ``warnings``. Channels that were not measured (E''
of a storage-only input, E' of a loss-only one: NaN) are left out of every check that needs
them; of |E*| alone only the isotherms' distances from the master curve are checked.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from smpvisco.identification.frequency_prony import measured
from smpvisco.identification.kramers_kronig import kramers_kronig_check
from smpvisco.identification.kramers_kronig import summary as kk_summary
from smpvisco.identification.superposition import (
    adjacent_mismatch,
    isotherm_residuals,
    superposition_warning,
    van_gurp_palmen,
    vgp_mismatch,
)


def _records(frame: pd.DataFrame) -> list[dict]:
    return [
        {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in r.items()}
        for r in frame.to_dict("records")
    ]


def _frequency_checks(mf: pd.DataFrame, noise) -> tuple[dict, dict]:
    channels = tuple("log10_" + c for c in measured(mf))
    has_loss = channels == ("log10_storage", "log10_loss")  # the checks that need both
    residuals = isotherm_residuals(mf, channels=channels)
    record = {
        "domain": "frequency",
        "channels": list(channels),
        "isotherm_residuals": _records(residuals),
        "adjacent_mismatch": _records(adjacent_mismatch(mf)) if has_loss else [],
        "warnings": [],
    }
    arrays = {"residuals": residuals}
    message = superposition_warning(residuals, noise)
    if message:
        record["warnings"].append(message)
    if has_loss:
        lw = mf["log10_omega_reduced"].to_numpy(float)
        ys, yl = mf["log10_storage"].to_numpy(float), mf["log10_loss"].to_numpy(float)
        kk = kramers_kronig_check(lw, ys, yl)
        record["kramers_kronig"] = kk_summary(kk)
        arrays["kramers_kronig"] = (lw, ys, yl, kk)
        if kk["warning"]:
            record["warnings"].append(kk["warning"])
        vgp = van_gurp_palmen(mf)
        mismatch = vgp_mismatch(vgp)
        record["van_gurp_palmen"] = {
            "pairs": _records(mismatch),
            "max_rms_deg": float(np.nanmax(mismatch["rms_deg"])) if len(mismatch) else None,
        }
        arrays["van_gurp_palmen"] = vgp
    return record, arrays


def consistency_checks(master_frequency=None, master_curve=None, noise=None) -> tuple[dict, dict]:
    """The checks of the run (module docstring): ``(record for JSON, arrays for figures)``.

    Parameters
    ----------
    master_frequency : pandas.DataFrame, optional
        ``segment, temperature_C, log10_omega_reduced, log10_storage, log10_loss``.
    master_curve : pandas.DataFrame, optional
        ``segment, temperature_C, log10_t_reduced, log10_E`` (used without sweeps).
    noise : mapping, optional
        ``{segment: noise}`` in decades, the channels pooled, for the superposition warning.
    """
    if master_frequency is not None and len(master_frequency):
        return _frequency_checks(master_frequency, noise)
    if master_curve is None or master_curve["segment"].nunique() < 2:
        return {"domain": "master curve", "warnings": []}, {}
    residuals = isotherm_residuals(master_curve, x="log10_t_reduced", channels=("log10_E",))
    record = {
        "domain": "time",
        "channels": ["log10_E"],
        "isotherm_residuals": _records(residuals),
        "warnings": [],
    }
    message = superposition_warning(residuals, noise)
    if message:
        record["warnings"].append(message)
    return record, {"residuals": residuals}
