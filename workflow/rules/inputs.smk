# Input formats of the dataset (own DMA data): which reader ingests it and its raw files
# (the config's paths are resolved against the project by smpvisco.analysis.checks.run_config).

from pathlib import Path

# Segment CSVs and long tables are read by smpvisco.identification.dataset; an already
# shifted master curve and frequency sweeps (CSV / xlsx / xls) by ingest_tables.
TABLE_FORMATS = ("master_curve", "frequency")
INGEST_SCRIPT = (
    "ingest_tables"
    if config["dataset"]["format"] in TABLE_FORMATS
    else "ingest_segments"
)


def raw_dataset_inputs(wildcards):
    """The raw files of the dataset: raw_relaxation_inputs, or the table file(s)."""
    if config["dataset"]["format"] not in TABLE_FORMATS:
        return raw_relaxation_inputs(wildcards)
    source = Path(config["dataset"]["path"])
    if source.is_file():
        return [str(source)]
    files = sorted(source.glob(config["dataset"]["pattern"]))
    if not files:
        raise ValueError(f"config.yaml: dataset.path: no files matching in {source}")
    return [str(f) for f in files]
