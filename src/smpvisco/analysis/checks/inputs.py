"""Validation of every input of a run before any job writes an artifact.

One call reads the raw relaxation files, the measured temperature sweep and the truth
file (when configured) and checks the configuration rules that need the data (the
reference temperature inside the segment temperatures).  Any problem raises
:class:`smpvisco.core.errors.InputError` naming the file and the row, column or key.
"""

from __future__ import annotations

from pathlib import Path

from smpvisco.core.config_rules import check_config
from smpvisco.core.errors import InputError
from smpvisco.core.provenance import sha256_file
from smpvisco.identification.dataset import check_reference_temperature, load_dataset
from smpvisco.identification.formats.by_format import ingest_by_format
from smpvisco.identification.formats.domain import TABLE_FORMATS
from smpvisco.identification.formats.shift_factors import read_shift_factors
from smpvisco.identification.formats.temperature_sweep import read_temperature_sweep
from smpvisco.synthetic.truth_file import load_truth

# The shifting accepts a reference temperature this close to the nearest segment even
# outside the span of the segment temperatures (``shift_segments`` default).
REFERENCE_TOLERANCE_C = 0.5


def _table_report(source, dataset: dict, ingest: dict, stages: dict) -> dict:
    """The stamp's view of a master-curve or frequency-sweep input, read by its reader.
    A master curve is at T_ref by construction: no temperature range to check."""
    files = [source] if isinstance(source, str | Path) else list(source)
    frame, report = ingest_by_format(files, dataset, ingest)
    _check_equilibrium_measured(frame, files[0], stages)
    low, high = report["temperature_min_C"], report["temperature_max_C"]
    return {
        "files": report["files"],
        "n_segments": report["n_segments"],
        "temperature_range_C": None if low is None or high is None else [low, high],
        "warnings": [],
    }


def _check_equilibrium_measured(frame, source, stages: dict) -> None:
    """E'' alone carries no equilibrium modulus (no term of E'' survives omega -> 0), so its
    card has E_eq = 0: a rubbery plateau of nothing, on which the strips and the membrane
    would not recover. Refused before the first job when those stages are on."""

    def measured(column):
        return column in frame and frame[column].notna().any()

    loss_alone = measured("loss_MPa") and not any(
        measured(c) for c in ("storage_MPa", "complex_MPa", "modulus_MPa")
    )
    needing = [name for name in ("strips", "membrane") if stages.get(name)]
    if loss_alone and needing:
        raise InputError(
            source,
            "the data carry the loss modulus E'' alone, which does not determine the "
            "equilibrium modulus (the card's E_eq would be 0); the "
            f"{' and '.join(needing)} stage{'s need' if len(needing) > 1 else ' needs'} it: "
            "give E' or |E*| as well, or set "
            + " and ".join(f"stages.{name}: false" for name in needing),
        )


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
    if dataset["format"] in TABLE_FORMATS:
        report = _table_report(source, dataset, config["ingest"], config.get("stages") or {})
    else:
        _, report = load_dataset(source, dataset["format"], {**dataset, **config["ingest"]})
    if report["temperature_range_C"] is not None:
        check_reference_temperature(config["mastercurve"]["T_ref"], report, REFERENCE_TOLERANCE_C)
    files = list(report["files"])
    if dataset.get("shift_factors"):
        # read here, before any job writes, not first by the shifting rule
        read_shift_factors(dataset["shift_factors"], dataset.get("columns"), dataset.get("units"))
        files.append(dataset["shift_factors"])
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
