"""The ingest of the formats read as one table: a master curve or frequency sweeps.

``segments`` and ``long`` are read by :mod:`smpvisco.identification.dataset`; a
``master_curve`` by :mod:`smpvisco.identification.formats.master_curve` and ``frequency``
sweeps by :mod:`smpvisco.identification.formats.sweeps`, into the frame ``segments.csv``
holds, with an ingest report (how each file was read, the noise measured).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification.curve_noise import curve_noise
from smpvisco.identification.formats.domain import frequency_frame
from smpvisco.identification.formats.master_curve import MASTER_LABEL, read_master_curve
from smpvisco.identification.formats.sweeps import read_frequency_sweeps
from smpvisco.identification.sweep_noise import sweep_noise


def ingest_by_format(files, dataset: dict, ingest: dict) -> tuple[pd.DataFrame, dict]:
    """Read a master curve or frequency sweeps into the frame ``segments.csv`` holds.

    Parameters
    ----------
    files : list of str
        The raw files of the dataset.
    dataset, ingest : dict
        The ``dataset`` and ``ingest`` config sections.

    Returns
    -------
    (pandas.DataFrame, dict)
        The frame (master curve: ``segment, temperature_C, time_s, modulus_MPa`` or the
        frequency columns) and an ingest report.
    """

    fmt = dataset["format"]
    if fmt == "master_curve":
        if len(files) != 1:
            raise InputError("dataset", f"master_curve needs one file, got {len(files)}", "path")
        master = read_master_curve(
            files[0],
            dataset.get("columns"),
            dataset.get("units"),
            dataset.get("sheet"),
            dataset.get("header_rows"),
        )
        master.insert(0, "segment", MASTER_LABEL)
        master.insert(1, "temperature_C", float("nan"))
        frame = master
    elif fmt == "frequency":
        frame = read_frequency_sweeps(files, {**dataset, **ingest})
        if frame["segment"].nunique() < 2:
            raise InputError(
                files[0],
                f"only one sweep ({frame['segment'].iloc[0]!r}) in the dataset: a master "
                "curve needs sweeps at two temperatures at least",
            )
    else:
        raise InputError("dataset", f"format {fmt!r} is read by smpvisco.identification.dataset")
    # the readers' notes go into the report; pandas deep-copies a frame's attrs on every
    # operation, which made a third of the frequency shift's time on a 21-sweep export
    attrs, frame.attrs = dict(frame.attrs), {}
    # the first modulus measured (a frequency file may give E'' or |E*| alone)
    modulus = next(
        frame[c]
        for c in ("modulus_MPa", "storage_MPa", "loss_MPa", "complex_MPa")
        if c in frame and frame[c].notna().any()
    )
    noise = curve_noise(frame) if fmt == "master_curve" else sweep_noise(frame)
    report = {
        "format": fmt,
        "files": [str(f) for f in files],
        "domain": "frequency" if frequency_frame(frame) else "time",
        "n_segments": int(frame["segment"].nunique()),
        "n_points": int(len(frame)),
        "temperature_min_C": _finite_or_none(frame["temperature_C"].min()),
        "temperature_max_C": _finite_or_none(frame["temperature_C"].max()),
        "modulus_min_MPa": float(modulus.min()),
        "modulus_max_MPa": float(modulus.max()),
        "noise": noise,
        # how each file was read (encoding, delimiter, header rows, channels measured,
        # temperature used) and each sweep's measured and set-point temperatures
        **attrs.get("ingest", {}),
    }
    if "channels" in attrs:
        report["channels"] = attrs["channels"]
    return frame, report


def _finite_or_none(x):
    return float(x) if np.isfinite(x) else None
