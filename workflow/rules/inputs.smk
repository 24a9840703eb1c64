# Input formats of the dataset (own DMA data): which reader ingests it and its raw files
# (the config's paths are resolved against the project by smpvisco.analysis.checks.run_config).

from smpvisco.identification.formats.domain import TABLE_FORMATS
from smpvisco.identification.raw_files import raw_files

# Segment CSVs and long tables are read by smpvisco.identification.dataset; an already
# shifted master curve and frequency sweeps (CSV / xlsx / xls) by ingest_tables.
INGEST_SCRIPT = (
    "ingest_tables"
    if config["dataset"]["format"] in TABLE_FORMATS
    else "ingest_segments"
)


def raw_dataset_inputs(wildcards):
    """The raw files of the dataset (smpvisco.identification.raw_files)."""
    return raw_files(config["dataset"])
