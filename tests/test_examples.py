"""The own-data examples end to end: each `tests/config.*.yaml` example of another input
format runs the identification chain and its checks from config alone (scratch workdir,
as tests/test_workflow.py)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

REPO = Path(__file__).resolve().parents[1]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
LINKED = ("Snakefile", "config.yaml", "workflow", "scripts", "data", "tests")

pytestmark = pytest.mark.slow


def run_example(tmp_path: Path, config: str) -> tuple[Path, subprocess.CompletedProcess]:
    workdir = tmp_path / "run"
    workdir.mkdir()
    for name in LINKED:
        (workdir / name).symlink_to(REPO / name)
    out = subprocess.run(
        [SNAKEMAKE, "-j2", "check", "--configfile", config],
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=1800,
    )
    return workdir, out


def _failed(workdir, out) -> str:
    table = workdir / "reports/tolerances.csv"
    if table.exists():
        frame = pd.read_csv(table)
        return frame[~frame["pass"]].to_string()
    return out.stderr[-4000:]


def test_frequency_sweeps_example(tmp_path):
    workdir, out = run_example(tmp_path, "tests/config.virtual_nafion_frequency.yaml")
    table = pd.read_csv(workdir / "reports/tolerances.csv").set_index("metric")
    assert out.returncode == 0, _failed(workdir, out)
    assert (table["status"] == "FAIL").sum() == 0
    assert (table["status"] == "pass").sum() >= 8
    # E_eq by the smallest measured E(t): a frequency card has no such modulus
    assert table.loc["E_eq_vs_truth_at_longest_time", "status"] == "not applicable"
    metrics = json.loads((workdir / "results/mastercurve/metrics.json").read_text())
    assert metrics["input"] == "frequency" and metrics["n_segments"] == 26
    card = json.loads((workdir / "results/prony/metrics.json").read_text())
    assert card["route"] == "least_squares" and card["prony_rms_log10E"] < 0.004
    assert card["fitted_to"] == "storage and loss moduli jointly"
    curve = pd.read_csv(workdir / "results/prony/rms_vs_n.csv")
    assert {"rms_log10E_least_squares", "rms_log10E_staircase"} <= set(curve.columns)
    joint = curve["rms_log10_joint_storage_loss"].dropna()
    assert joint.iloc[-1] <= 0.004 < joint.iloc[-2]  # N: the first to meet the target


def test_master_curve_example(tmp_path):
    workdir, out = run_example(tmp_path, "tests/config.virtual_wlf_master.yaml")
    table = pd.read_csv(workdir / "reports/tolerances.csv").set_index("metric")
    # The one honest failure: the paper's route (eq. 5 on the 7th-order log-log polynomial)
    # cannot follow this specimen's two plateaus, as on virtual_wlf (0.33 decades there);
    # measured 0.281 here. Every other check that applies passes.
    failed = table[table["status"] == "FAIL"]
    assert list(failed.index) == ["spectrum_schwarzl_staverman_H_vs_truth"], _failed(workdir, out)
    assert 0.2 < failed["value"].iloc[0] < 0.4
    assert out.returncode != 0 and (table["status"] == "pass").sum() >= 8
    fit = json.loads((workdir / "results/mastercurve/shift_fit.json").read_text())
    assert fit["selected"] == "wlf" and fit["shift_known"]
    sweep = json.loads((workdir / "results/dma_sweep/metrics.json").read_text())
    assert (sweep["T_min"], sweep["T_max"]) == (80.0, 170.0)
