"""The ingest step: the raw files of any ``dataset.format`` into one table and its report."""

from __future__ import annotations

from pathlib import Path

from smpvisco.identification.dataset import load_dataset
from smpvisco.identification.formats.by_format import ingest_by_format
from smpvisco.identification.formats.domain import TIME_DOMAIN_FORMATS
from smpvisco.identification.steps.results import Ingested


def ingest(files, dataset: dict, ingest_options: dict) -> Ingested:
    """Read the raw files of ``dataset.format``: segments and long tables by
    :func:`~smpvisco.identification.dataset.load_dataset` (trimmed, resampled; ``files``
    may also be one folder, read by ``ingest.pattern``), a master curve or frequency
    sweeps by :func:`~smpvisco.identification.formats.by_format.ingest_by_format`.
    """
    one = isinstance(files, str | Path)
    if dataset["format"] not in TIME_DOMAIN_FORMATS:
        files = [files] if one else list(files)
        frame, report = ingest_by_format(files, dataset, ingest_options)
        return Ingested(frame, report, {k: v for k, v in report.items() if k != "files"})
    files = files if one else list(files)
    frame, report = load_dataset(files, dataset["format"], {**dataset, **ingest_options})
    metrics = {
        "n_segments": int(frame["segment"].nunique()),
        "n_points": int(len(frame)),
        "temperature_min_C": float(frame["temperature_C"].min()),
        "temperature_max_C": float(frame["temperature_C"].max()),
        "modulus_min_MPa": float(frame["modulus_MPa"].min()),
        "modulus_max_MPa": float(frame["modulus_MPa"].max()),
    }
    return Ingested(frame, report, metrics)
