"""pyvisco's real example files run end to end by config alone, loaded as exported.

One config per layout: tests/config.pyvisco_eplexor.yaml (the Eplexor spreadsheet),
tests/config.pyvisco_user_raw.yaml (the user CSV of raw sweeps),
tests/config.pyvisco_user_master.yaml (the user master curve with its shift factors) and
tests/config.pyvisco_time_user_raw.yaml (the "time domain" user CSV, a long table). Each
runs the identification to the Prony card in a scratch workdir, with no edit of the files
(their bytes are checked against the copies' digests)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest
from helpers.workflow import make_workdir, snakemake

REPO = Path(__file__).resolve().parents[1]
PYVISCO = REPO / "tests/data/pyvisco"

pytestmark = pytest.mark.slow

# sha256 of the files as copied from pyvisco 2.1.3 (tests/data/pyvisco/README.md): the
# tests read them as exported, never an edited copy
DIGESTS = {
    "freq_Eplexor_raw.xls": "60ce5205c820699ef1f7ecdb03d31cb0f58ff105495a728ed2292ffe259b995c",
    "freq_user_master.csv": "bd8d877ba95bba874ec927afcc5ddc64373688738acb03b6ae661497dc764810",
    "freq_user_master__shift_factors.csv": (
        "61347b02bf8ea0f77c8fc110487c7fa8627d851c5eddb4073cb49677ab2fc3d5"
    ),
    "freq_user_raw.csv": "313a663bcb8c0602773902f06cddf8e5150028d29577e717d70ea932bb708a1d",
    "time_user_raw.csv": "19b5bb619eb6996f3e52d7af284d85ce01f50fe4441253e33389526e78ac7bb8",
}


def test_the_files_are_pyviscos_as_exported():
    for name, digest in DIGESTS.items():
        assert hashlib.sha256((PYVISCO / name).read_bytes()).hexdigest() == digest, name


CONFIGS = {
    "eplexor": "tests/config.pyvisco_eplexor.yaml",
    "user_raw": "tests/config.pyvisco_user_raw.yaml",
    "user_master": "tests/config.pyvisco_user_master.yaml",
}


@pytest.mark.parametrize("layout", list(CONFIGS))
def test_pyvisco_layout_runs_to_a_card_by_config_alone(tmp_path, layout):
    workdir = make_workdir(tmp_path / layout)
    config = CONFIGS[layout]
    snakemake(workdir, "-j1", "results/prony/metrics.json", "--configfile", config)
    card = json.loads((workdir / "results/prony/metrics.json").read_text())
    assert card["G_eq"] > 0 and card["prony_rms_log10E"] < 0.1, card
    report = json.loads((workdir / "results/segments/ingest_report.json").read_text())
    assert report["n_segments"] == (1 if layout == "user_master" else 21)


def test_pyviscos_time_user_raw_runs_as_exported_by_config_alone(tmp_path):
    """pyvisco's "time domain" user CSV (time_user_raw.csv) read as exported: a names row
    `t,E_relax,T,Set` (time `t` and temperature `T` told apart by case alone) and a units
    row `s,MPa,°C,-` under it, 21 isotherms grouped by `Set`, as a long table
    (tests/config.pyvisco_time_user_raw.yaml).

    The file is not a relaxation test: its values are the frequency sweeps of
    freq_user_raw.csv relabelled t = 1/f and E = E' (tests/data/pyvisco/README.md): what
    this checks is the reading, as exported, and the run to a card; the card describes
    those relabelled values, not a measured relaxation modulus. The file's bytes are
    checked in test_the_files_are_pyviscos_as_exported.
    """
    workdir = make_workdir(tmp_path / "time_user_raw")
    config = "tests/config.pyvisco_time_user_raw.yaml"
    snakemake(workdir, "-j1", "results/prony/metrics.json", "--configfile", config)
    card = json.loads((workdir / "results/prony/metrics.json").read_text())
    assert card["G_eq"] > 0 and card["prony_rms_log10E"] < 0.1, card
    report = json.loads((workdir / "results/segments/ingest_report.json").read_text())
    assert report["n_segments"] == 21
