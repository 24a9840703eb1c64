"""Validation of every input of a run before any job writes an artifact.

One call reads the raw relaxation files, the measured temperature sweep and the truth
file (when configured) and checks the configuration rules that need the data (the
reference temperature inside the segment temperatures).  Any problem raises
:class:`smpvisco.core.errors.InputError` naming the file and the row, column or key.
"""

from __future__ import annotations

from pathlib import Path

from smpvisco.core.config_rules import check_config
from smpvisco.core.provenance import sha256_file
from smpvisco.identification.ingest import (
    check_reference_temperature,
    load_dataset,
    read_temperature_sweep,
)
from smpvisco.synthetic.virtual import load_truth

# The shifting accepts a reference temperature this close to the nearest segment even
# outside the span of the segment temperatures (``shift_segments`` default).
REFERENCE_TOLERANCE_C = 0.5


def validate_run_inputs(config: dict, raw_files=None) -> dict:
    """Check every input file of a run and the data-dependent configuration rules.

    Parameters
    ----------
    config : dict
        The merged, schema-valid configuration.
    raw_files : list of path, optional
        The raw relaxation files (default: those ``dataset.path`` and ``pattern`` name).

    Returns
    -------
    dict
        A stamp: sha256 of each file read, the number of segments and their temperature
        range (no time stamps, so two runs on the same inputs give the same bytes).
    """
    check_config(config)
    dataset = config["dataset"]
    source = raw_files if raw_files is not None else dataset["path"]
    _, report = load_dataset(source, dataset["format"], {**dataset, **config["ingest"]})
    check_reference_temperature(config["mastercurve"]["T_ref"], report, REFERENCE_TOLERANCE_C)
    files = list(report["files"])
    if dataset.get("temperature_sweep"):
        read_temperature_sweep(dataset["temperature_sweep"])
        files.append(dataset["temperature_sweep"])
    truth = (config.get("evaluation") or {}).get("truth")
    if truth:
        load_truth(truth)
        files.append(truth)
    return {
        "files": {str(Path(p)): sha256_file(p) for p in files},
        "n_segments": report["n_segments"],
        "temperature_range_C": report["temperature_range_C"],
        "warnings": report["warnings"],
    }
