# Input formats and paths of the dataset (own DMA data): which reader ingests it, its raw
# files, and the config's relative paths resolved against the project for --directory runs.

from pathlib import Path


def project_path(path):
    """A relative path of the config that does not exist from the working directory is
    taken relative to the project, so `snakemake --directory DIR` runs a specimen into DIR.
    """
    if not path or Path(path).is_absolute() or Path(path).exists():
        return path
    candidate = Path(workflow.basedir) / path
    return str(candidate) if candidate.exists() else path


CONFIG_PATHS = (
    ("dataset", "path"),
    ("dataset", "temperature_sweep"),
    ("dataset", "shift_factors"),
    ("evaluation", "truth"),
    ("report", "tolerances"),
)
for section, key in CONFIG_PATHS:
    if isinstance(config.get(section), dict) and config[section].get(key):
        config[section][key] = project_path(config[section][key])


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
