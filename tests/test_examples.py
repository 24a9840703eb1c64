"""The own-data examples end to end: each `tests/config.*.yaml` example of another input
format runs the identification chain and its checks from config alone (scratch workdir,
as tests/test_workflow.py; the examples that tests/test_bootstrap_routes.py reads too run
once per session, tests/conftest.py ``example_run``)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pandas as pd
import pytest
from helpers.workflow import REPO, SNAKEMAKE, make_workdir

pytestmark = [pytest.mark.slow, pytest.mark.workflow]


def run_in(workdir: Path, config: str, targets=("check",), extra=()) -> subprocess.CompletedProcess:
    """``snakemake -j2 TARGETS --configfile CONFIG EXTRA`` in ``workdir``."""
    return subprocess.run(
        [SNAKEMAKE, "-j2", *targets, "--configfile", config, *extra],
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=1800,
    )


def _failed(workdir, out) -> str:
    table = workdir / "reports/tolerances.csv"
    if table.exists():
        frame = pd.read_csv(table)
        return frame[~frame["pass"]].to_string()
    return out.stderr[-4000:]


def test_frequency_sweeps_example(example_run):
    """`check` on the example's config alone, in the session's run of it (tests/conftest.py:
    its card and 4-replicate bands, which tests/test_bootstrap_routes.py reads; `check` needs
    no band, so it adds the sweep, the truth comparison and the checks)."""
    workdir = example_run("nafion_frequency")
    out = run_in(workdir, "tests/config.virtual_nafion_frequency.yaml")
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


def test_master_curve_example(example_run):
    """`check` on the example's config alone, in the session's run of it (as for the
    frequency sweeps above)."""
    workdir = example_run("wlf_master")
    out = run_in(workdir, "tests/config.virtual_wlf_master.yaml")
    table = pd.read_csv(workdir / "reports/tolerances.csv").set_index("metric")
    # The paper's route (eq. 5 on the 7th-order log-log polynomial) cannot follow this
    # specimen's two plateaus, as on virtual_wlf (0.33 decades there; measured 0.281 here),
    # but the card is the least-squares one, so that check is n/a and only reported.
    assert (table["status"] == "FAIL").sum() == 0, _failed(workdir, out)
    assert out.returncode == 0 and (table["status"] == "pass").sum() >= 8
    assert table.loc["spectrum_schwarzl_staverman_H_vs_truth", "status"] == "not applicable"
    truth = json.loads((workdir / "results/evaluation/identification_vs_truth.json").read_text())
    assert 0.2 < truth["spectrum"]["ss_paper"]["max_abs_log10H"] < 0.4
    fit = json.loads((workdir / "results/mastercurve/shift_fit.json").read_text())
    assert fit["selected"] == "wlf" and fit["shift_known"]
    sweep = json.loads((workdir / "results/dma_sweep/metrics.json").read_text())
    assert (sweep["T_min"], sweep["T_max"]) == (80.0, 170.0)


def test_material_without_paper_claims(example_run):
    """tests/config.virtual_acrylate.yaml stands alone (base: null): the schema's generic
    defaults, no paper layer. The shift law comes from the data (Arrhenius, as generated),
    the report has no paper claims and the dataset's title, and the checks whose inputs do
    not exist (stages off, the Nafion stability baselines, a tan d peak outside the sweep)
    are not applicable, and so is the paper's eq. 5 spectrum, which the card is not built
    on: it cannot follow this specimen's sharp transition between two plateaus (as on
    virtual_wlf; its error is reported); the card is the least-squares one and matches the
    truth, and `check` passes. The bootstrap behind the report's bands runs 4 replicates,
    not the default 50: nothing here reads a band (the checks read no band, and the report's
    uncertainty section is there with any R); the bootstrap at 50 replicates on a
    least-squares card is the README example's (test_the_readme_own_data_config_runs_as_shown).
    The `all` run is the session's (tests/conftest.py ``example_run``; a failed run fails
    this test with Snakemake's stderr), which tests/test_bootstrap_routes.py reads too."""
    workdir = example_run("acrylate")
    table = pd.read_csv(workdir / "reports/tolerances.csv").set_index("metric")
    assert (table["status"] == "FAIL").sum() == 0
    assert (table["status"] == "pass").sum() == 8
    not_applicable = set(table.index[table["status"] == "not applicable"])
    assert {"stability_G_eq", "stability_kappa", "stability_tan_delta_peak"} <= not_applicable
    assert {n for n in table.index if n.startswith(("recovery_", "membrane_"))} <= not_applicable
    # the paper's eq. 5 spectrum misses the sharp transition between two plateaus (measured
    # 0.207 decades, reported); the card is the least-squares one, so it gates nothing here
    assert "spectrum_schwarzl_staverman_H_vs_truth" in not_applicable
    assert len(not_applicable) == 13
    truth = json.loads((workdir / "results/evaluation/identification_vs_truth.json").read_text())
    assert 0.1 < truth["spectrum"]["ss_paper"]["max_abs_log10H"] < 0.4
    check = subprocess.run(
        [SNAKEMAKE, "-j2", "check", "--configfile", "tests/config.virtual_acrylate.yaml",
         "replicates.yaml"],
        cwd=workdir, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert check.returncode == 0, check.stderr[-2000:]
    fit = json.loads((workdir / "results/mastercurve/shift_fit.json").read_text())
    assert fit["selected"] == "arrhenius"
    assert fit["arrhenius"]["Ea"] == pytest.approx(250e3, rel=0.01)  # measured 0.005 %
    # every law is a candidate; the table reproduces the factors and is never "best"
    assert set(fit["selection"]["candidates"]) == {
        "polynomial", "wlf", "arrhenius", "piecewise", "table"
    }  # fmt: skip
    sweep = json.loads((workdir / "results/dma_sweep/metrics.json").read_text())
    assert 40.0 <= sweep["T_min"] < sweep["T_max"] <= 130.0  # the measured range, not 40-172
    report = (workdir / "reports/report.html").read_text()
    assert "<title>virtual_acrylate: DMA identification" in report
    assert "Nafion" not in report and "Claims of the paper" not in report
    assert "The paper:" not in report and "shape memory" not in report.lower()
    card = json.loads((workdir / "results/prony/metrics.json").read_text())
    assert card["route"] == "least_squares" and card["prony_rms_log10E"] < 0.004


def test_two_specimens_side_by_side_from_one_checkout(tmp_path):
    """`snakemake --directory DIR` (docs/usage.md, "Two specimens from one checkout"): each
    specimen's results, logs and Snakemake state live in its own directory; the config's
    relative data paths are found in the project. Specimen A runs its shifting step; then
    B's dry run still plans that job (A's outputs are not B's) and A's plans nothing."""
    runs = {name: tmp_path / name for name in ("a", "b")}
    configs = {
        "a": REPO / "tests/config.virtual_acrylate.yaml",
        "b": REPO / "tests/config.virtual_wlf_master.yaml",
    }

    def snakemake(name, *extra):
        return subprocess.run(
            [SNAKEMAKE, "-j2", "-s", str(REPO / "Snakefile"), "--directory", str(runs[name]),
             *extra, "shift_mastercurve", "--configfile", str(configs[name])],
            cwd=tmp_path, capture_output=True, text=True, timeout=600,
        )  # fmt: skip

    first = snakemake("a")
    assert first.returncode == 0, first.stderr[-3000:]
    fit = json.loads((runs["a"] / "results/mastercurve/shift_fit.json").read_text())
    assert fit["selected"] == "arrhenius"
    plan_b = snakemake("b", "-n")
    assert plan_b.returncode == 0, plan_b.stderr[-3000:]
    assert "rule shift_mastercurve" in plan_b.stdout + plan_b.stderr
    plan_a = snakemake("a", "-n")
    assert "Nothing to be done" in plan_a.stdout + plan_a.stderr
    assert not (tmp_path / "results").exists()  # nothing written beside the two directories


def readme_config() -> str:
    """The `my_specimen.yaml` block of README.md's "Your own data in five lines"."""
    text = (REPO / "README.md").read_text()
    start = text.index("```yaml\n# my_specimen.yaml")
    return text[start + len("```yaml\n") : text.index("```", start + 7)]


def test_the_readme_own_data_config_runs_as_shown(tmp_path):
    """The README's config, written as the user would (nothing else edited), runs to a
    material card and passes check; no paper claims, the measured temperature range."""
    workdir = make_workdir(tmp_path / "run", profile=False)
    (workdir / "my_specimen.yaml").write_text(readme_config())
    out = subprocess.run(
        [SNAKEMAKE, "-j2", "all", "check", "--configfile", "my_specimen.yaml"],
        cwd=workdir, capture_output=True, text=True, timeout=1800,
    )  # fmt: skip
    assert out.returncode == 0, _failed(workdir, out)
    card = json.loads((workdir / "results/prony/prony.json").read_text())
    assert card["T_ref"] == 120.0 and len(card["tau"]) >= 2
    table = pd.read_csv(workdir / "reports/tolerances.csv")
    assert (table["status"] == "FAIL").sum() == 0
    assert (table["status"] == "pass").sum() >= 1
    report = (workdir / "reports/report.html").read_text()
    assert "<title>my_specimen: DMA identification" in report
    assert "Claims of the paper" not in report
    sweep = json.loads((workdir / "results/dma_sweep/metrics.json").read_text())
    assert (sweep["T_min"], sweep["T_max"]) == (40.0, 190.0)


def test_the_readme_own_data_config_reads_an_instrument_export_to_a_card(tmp_path):
    """The README's config with only what it tells the user to change, ``path`` (here
    pyvisco's Netzsch Eplexor export, an .xls with its sheet, header and units row as
    exported) and ``T_ref`` (inside its temperatures), runs from the file to a card."""
    config = readme_config()
    for shipped, own in (
        ("path: data/raw/virtual_nafion_sweeps", "path: tests/data/pyvisco/freq_Eplexor_raw.xls"),
        ("T_ref: 120.0", "T_ref: -5.0"),
    ):
        assert shipped in config, f"README's config no longer holds {shipped!r}"
        config = config.replace(shipped, own)
    workdir = make_workdir(tmp_path / "run", profile=False)
    (workdir / "my_specimen.yaml").write_text(config)
    out = subprocess.run(
        [SNAKEMAKE, "-j1", "results/prony/prony.json", "--configfile", "my_specimen.yaml"],
        cwd=workdir, capture_output=True, text=True, timeout=1800,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-4000:]
    card = json.loads((workdir / "results/prony/prony.json").read_text())
    assert card["T_ref"] == -5.0 and len(card["tau"]) >= 2
    assert min(card["G"]) > 0 and card["G_eq"] > 0  # a Prony card: positive moduli
    segments = json.loads((workdir / "results/mastercurve/metrics.json").read_text())
    assert segments["input"] == "frequency" and segments["n_segments"] == 21
