"""End-to-end runs of the Snakemake workflow on the small CI configuration.

The workflow runs in a scratch directory that links the project's Snakefile, config,
rules, scripts, data and tests, so results/ of the working tree are never touched. The
full CI run is made once per session (``ci_run``, tests/conftest.py) and shared with
tests/test_reliability.py; the tests that rerun jobs in it work on a copy (``ci_run_copy``).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest
from helpers.workflow import CI_CONFIG, REPO, copy_run, dry_run_jobs, make_workdir, snakemake

from smpvisco.core.provenance import sha256_file

# Every test here starts Snakemake; the shared CI run (ci_run) is tests/conftest.py's.
pytestmark = [pytest.mark.slow, pytest.mark.workflow]


def test_full_ci_run_passes_its_tolerance_checks(ci_run):
    out = snakemake(ci_run, "check", "--configfile", CI_CONFIG)
    assert "0 failed, 0 not applicable" in out.stdout
    table = pd.read_csv(ci_run / "reports/tolerances.csv")
    # every check applies on CI (a renamed metric would show as not applicable here)
    assert len(table) >= 20 and (table["status"] == "pass").all(), table[table["status"] != "pass"]
    report = (ci_run / "reports/report.html").read_text()
    # the virtual Nafion truth carries the paper's kappa and eq. 10: claims 1-3 say so
    assert "circular: the synthetic specimen" in report
    # Figs. 1-8, the two figures of the uncertainty section and the two of the consistency
    # checks (Kramers-Kronig, superposition)
    assert report.count("data:image/png;base64,") == 12
    for figure in ("kramers_kronig", "superposition"):  # K-K: a note on time-domain data
        assert (ci_run / f"reports/figures/{figure}.png").stat().st_size > 0
    assert (ci_run / "reports/figures/uncertainty.png").stat().st_size > 10_000
    for figure in ("fig1", "fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8"):
        assert (ci_run / f"reports/figures/{figure}.png").stat().st_size > 10_000


def test_provenance_records_match_the_artifacts(ci_run):
    records = sorted((ci_run / "results/provenance").glob("*.json"))
    assert {"ingest_segments.json", "discretise_prony.json", "predict_dma_sweep.json"} <= {
        r.name for r in records
    }
    for path in records:
        record = json.loads(path.read_text())
        assert record["outputs"], path
        for artifact, digest in {**record["outputs"], **record["inputs"]}.items():
            assert sha256_file(ci_run / artifact) == digest, (path.name, artifact)
        assert record["packages"]["numpy"] != "not installed"
        # the digest of the script and the package modules it imports (reruns on code changes)
        assert len(record["params"]["code"]) == 16, path.name


def test_artifacts_carry_the_expected_tables(ci_run):
    prony = json.loads((ci_run / "results/prony/prony.json").read_text())
    assert len(prony["tau"]) == len(prony["E"]) == len(prony["G"])
    assert prony["tau"] == sorted(prony["tau"], reverse=True)
    assert abs(sum(prony["E"]) + prony["E_eq"] - prony["E_glassy"]) < 1e-9 * prony["E_glassy"]
    abaqus = (ci_run / "results/prony/abaqus_viscoelastic.inp").read_text()
    assert "*VISCOELASTIC, TIME=PRONY" in abaqus.upper()
    assert "*TRS, DEFINITION=" in abaqus.upper()  # the shift law travels with the card
    ansys = (ci_run / "results/prony/ansys_prony.mac").read_text()
    assert "TB,PRONY" in ansys and "TB,SHIFT" in ansys
    assert "SUBROUTINE UTRS" in (ci_run / "results/prony/abaqus_utrs.f").read_text()
    assert "*MAT_GENERAL_VISCOELASTIC" in (ci_run / "results/prony/lsdyna_mat076.k").read_text()
    card = json.loads((ci_run / "results/prony/card.json").read_text())
    assert card["prony"]["tau_s"] == prony["tau"]


def test_changed_parameter_reruns_only_downstream_jobs(ci_run, tmp_path):
    override = tmp_path / "order.yaml"
    override.write_text("spectrum:\n  polynomial_order: 8\n")
    jobs = dry_run_jobs(ci_run, "--configfile", CI_CONFIG, str(override))
    downstream = {"compute_spectrum", "discretise_prony", "predict_dma_sweep", "plot_fig1"}
    assert downstream <= set(jobs), jobs
    assert jobs["simulate_protocol"] == 7 and "simulate_membrane" in jobs
    # Upstream of the spectrum, and the truth-only virtual experiments, stay as they are
    # (Fig. 2 replots: it draws the bands of the replicates, which rerun the spectrum).
    untouched = {"ingest_segments", "shift_mastercurve", "plot_fig7"}
    assert not (untouched | {"simulate_virtual_experiment"}) & set(jobs), jobs


def test_dma_change_reruns_the_sweep_of_the_replicates_not_their_identification(ci_run, tmp_path):
    override = tmp_path / "frequency.yaml"
    override.write_text("dma:\n  frequency_hz: 2.0\n")
    jobs = dry_run_jobs(ci_run, "--configfile", CI_CONFIG, str(override))
    assert {"predict_dma_sweep", "uncertainty_bands"} <= set(jobs), jobs
    replicate_jobs = {"bootstrap_identification", "simulate_replicate_strips", "strip_bands"}
    assert not replicate_jobs & set(jobs), jobs


def test_changed_parameter_changes_exactly_the_downstream_records(ci_run_copy, tmp_path):
    # on a copy of the shared run: the rerun at 2 Hz leaves the shared run at 1 Hz
    records = ci_run_copy / "results/provenance"
    before = {p.name: p.read_text() for p in records.glob("*.json")}
    override = tmp_path / "frequency.yaml"
    override.write_text("dma:\n  frequency_hz: 2.0\n")
    snakemake(ci_run_copy, "--configfile", CI_CONFIG, str(override))
    after = {p.name: p.read_text() for p in records.glob("*.json")}
    changed = {name for name in before if before[name] != after[name]}
    expected = {
        "predict_dma_sweep.json",
        "plot_fig3.json",
        "compare_with_truth.json",
        "evaluate_tolerances.json",
        "build_report.json",
        # the sweep of each replicate's card is predicted by the bands step: the bootstrap
        # identifications and the replicate strip runs stay as they are
        "uncertainty_bands.json",
        "plot_uncertainty.json",
        # Figs. 1 and 2 draw bands from the same bands.json, which now holds the sweep
        # bands as well: they replot (seconds), their numbers do not change
        "plot_fig1.json",
        "plot_fig2.json",
    }
    assert changed == expected
    # the replicate cards did not change: the strip bands are the same bytes
    assert before["strip_bands.json"] == after["strip_bands.json"]


def test_one_figure_runs_only_what_it_needs(tmp_path):
    """Fig. 2 alone: the shift chain; with the uncertainty stage on, also the bootstrap
    bands it draws (and the card the bands are built about), nothing else."""
    workdir = make_workdir(tmp_path / "fig2")
    stage_off = tmp_path / "stage_off.yaml"
    stage_off.write_text("stages: {uncertainty: false}\n")
    shift_chain = {"validate_inputs", "ingest_segments", "shift_mastercurve", "plot_fig2", "fig2"}
    jobs = dry_run_jobs(workdir, "fig2", "--configfile", CI_CONFIG, str(stage_off))
    assert set(jobs) == shift_chain
    jobs = dry_run_jobs(workdir, "fig2", "--configfile", CI_CONFIG)
    bands = {"bootstrap_identification", "uncertainty_bands"}
    card = {"compute_spectrum", "discretise_prony"}
    assert set(jobs) == shift_chain | bands | card


def test_invalid_config_names_the_key(tmp_path):
    workdir = make_workdir(tmp_path / "bad_config")
    override = tmp_path / "bad.yaml"
    override.write_text("prony:\n  n_terms: 1\n")
    out = snakemake(workdir, "-n", "--configfile", CI_CONFIG, str(override), check=False)
    assert out.returncode != 0
    message = out.stdout + out.stderr
    assert "InputError: config:prony.n_terms: 1 is less than the minimum" in message


def test_bad_raw_file_stops_the_run_with_file_and_row(tmp_path):
    workdir = make_workdir(tmp_path / "bad_data")
    raw = tmp_path / "raw"
    shutil.copytree(REPO / "data/raw/virtual_nafion/relaxation", raw)
    victim = sorted(raw.glob("*.csv"))[3]
    lines = victim.read_text().splitlines()
    header_row = next(i for i, line in enumerate(lines) if line.startswith("time"))
    lines[header_row + 40] = lines[header_row + 40].replace(",", ",x", 1)
    victim.write_text("\n".join(lines) + "\n")
    override = tmp_path / "data.yaml"
    override.write_text(f"dataset:\n  path: {raw}\n")
    out = snakemake(
        workdir,
        "results/segments/segments.csv",
        "--configfile",
        CI_CONFIG,
        str(override),
        check=False,
    )
    assert out.returncode != 0
    assert f"{victim}:row {header_row + 41}" in out.stderr + out.stdout
    assert not (workdir / "results/segments/segments.csv").exists()


WLF_CONFIG = "tests/config.virtual_wlf.yaml"


def test_unseen_specimen_with_every_default_is_refused(tmp_path):
    """The second specimen with nothing but its data, units, T_ref and truth configured (what
    a user writes first, docs/usage.md "Your own data"): the paper's route (7th-order polynomial,
    eq. 5, 28 terms) cannot follow its two plateaus and the staircase is refused, naming the
    master curve and the negative moduli, with no material card written."""
    workdir = make_workdir(tmp_path / "wlf_defaults")
    user = tmp_path / "user.yaml"
    user.write_text(
        "stages: {strips: false, membrane: false}\n"
        "dataset:\n  name: virtual_wlf\n  path: data/raw/virtual_wlf/relaxation\n"
        "  temperature_sweep: data/raw/virtual_wlf/temperature_sweep.csv\n"
        "mastercurve: {T_ref: 117.5, selected_fit: best}\n"
        "prony: {nu_rubbery: 0.49, nu_glassy: 0.33}\n"
        "dma: {T_min: 80.0, T_max: 170.0}\n"
        "evaluation: {truth: data/reference/virtual_wlf.yaml}\n"
        "paper: {shift_polynomial: null}\n"
        "report: {configuration: virtual_wlf}\n"
    )
    out = snakemake(
        workdir, "results/prony/prony.json", "--configfile", CI_CONFIG, str(user), check=False
    )
    assert out.returncode != 0
    message = out.stdout + out.stderr
    assert "results/mastercurve/master_curve.csv: 3 negative Prony moduli" in message
    assert "exceeds 0.05 of E_neq = 2100 MPa" in message
    assert not (workdir / "results/prony/prony.json").exists()


# Figures of the unseen specimen with the NNLS route and the default 28 terms (run of
# 2026-12-15). The chain is deterministic on committed data; 2 % relative (5e-4 absolute for
# the two near-zero relative errors) allows BLAS/platform differences in the NNLS solve and
# its GCV choice, and is far below the gaps that decide a check (0.036 vs 0.02, 0.33 vs 0.1).
UNSEEN_FIGURES = {
    "shift_max_relative_error_vs_truth": ("pass", 0.0378),
    "shift_uncertainty_calibration": ("pass", 1.073),
    "spectrum_nnls_H_vs_truth": ("pass", 0.01038),
    # one term per decade is too coarse for the narrow (0.7-decade) slow process
    "prony_rms_log10E_vs_master_curve": ("FAIL", 0.0359),
    "prony_rms_log10E_vs_truth": ("FAIL", 0.0260),
    "kappa_vs_truth": ("pass", -7.2e-5),
    "E_eq_vs_truth_at_longest_time": ("pass", 7.4e-4),
    "storage_modulus_vs_measured_sweep": ("pass", 0.0468),
}


def test_unseen_specimen_through_config_only(tmp_path):
    """The WLF-shaped second specimen: other grid, off-grid T_ref, other units, other truth,
    run with the defaults except the documented spectrum route for a two-plateau master
    curve. Two correctness checks fail, and that is the honest result (one Prony term per
    decade does not fit this specimen; the paper's eq. 5 spectrum misses it too, by 0.33
    decades, but the card is not built on it, so that check is n/a): this test pins the
    figures and which checks fail; CI gates correctness on the default and CI configurations,
    not on this run's exit code."""
    workdir = make_workdir(tmp_path / "wlf")
    out = snakemake(workdir, "check", "--configfile", CI_CONFIG, WLF_CONFIG, check=False)
    table = pd.read_csv(workdir / "reports/tolerances.csv").set_index("metric")
    assert out.returncode != 0
    assert "6 passed, 2 failed, 13 not applicable" in out.stdout, out.stdout
    for name, (status, value) in UNSEEN_FIGURES.items():
        assert table.loc[name, "status"] == status, (name, table.loc[name].to_dict())
        tolerance = 5e-4 if abs(value) < 1e-3 else 0.02 * abs(value)
        assert table.loc[name, "value"] == pytest.approx(value, abs=tolerance), name
    not_applicable = table[table["status"] == "not applicable"]
    assert (
        "no peak inside the sweep range"
        in not_applicable.loc["tan_delta_peak_vs_measured_sweep", "reason"]
    )
    for name in ("stability_G_eq", "stability_kappa", "stability_tan_delta_peak"):
        assert "this run is virtual_wlf" in not_applicable.loc[name, "reason"]
    staged = [n for n in not_applicable.index if n.startswith(("recovery_", "membrane_"))]
    assert len(staged) == 8
    assert all("switched off" in not_applicable.loc[n, "reason"] for n in staged)
    shift_fit = json.loads((workdir / "results/mastercurve/shift_fit.json").read_text())
    assert shift_fit["selected"] == "wlf"
    prony = json.loads((workdir / "results/prony/metrics.json").read_text())
    assert prony["n_terms"] == 28
    truth = json.loads((workdir / "results/evaluation/identification_vs_truth.json").read_text())
    # eq. 5 on one global polynomial cannot follow two plateaus (the paper's route): still
    # measured and reported, but the card's staircase takes H from the NNLS route, so it
    # gates nothing here (n/a with that reason)
    assert truth["spectrum"]["ss_paper"]["max_abs_log10H"] == pytest.approx(0.332, rel=0.02)
    reason = not_applicable.loc["spectrum_schwarzl_staverman_H_vs_truth", "reason"]
    assert "eq. 5 spectrum" in reason
    # the measured sweep's local maximum sits on the shoulder; the truth has no peak
    assert truth["sweep_cell_averaged"]["truth_tan_delta_peak_at_sweep_edge"] is True


def test_long_table_input_gives_the_same_material_card(ci_run, tmp_path):
    """The same raw data as one long table (as other DMA tools export it): an independent
    input route to the identification. Without rise-time information the table is cut at
    10 s (= 10 rise times, the segment route's trim), and its times are not corrected for
    the finite rise, so the two cards agree to about the rise correction (~1 %)."""
    from smpvisco.identification.formats.segments import read_segment_csv

    rows = []
    for path in sorted((REPO / "data/raw/virtual_nafion/relaxation").glob("*.csv")):
        seg = read_segment_csv(path)
        hold = seg.time_s >= seg.rise_time_s
        strain = float(pd.Series(seg.strain[hold]).median())
        rows.append(
            pd.DataFrame(
                {
                    "Time (min)": seg.time_s[hold] / 60.0,
                    "Modulus (MPa)": seg.stress_MPa[hold] / strain,
                    "Temp": seg.temperature_C[hold],
                    "Set": seg.segment,
                }
            )
        )
    table = tmp_path / "export.csv"
    frame = pd.concat(rows)
    frame.columns = ["time [min]", "modulus [MPa]", "temp [degC]", "set"]
    frame.to_csv(table, index=False)
    override = tmp_path / "long.yaml"
    override.write_text(
        "stages: {strips: false, membrane: false}\n"
        f"dataset:\n  format: long\n  path: {table}\n"
        "  long_columns: {time: time, modulus: modulus, temperature: temp, segment: set}\n"
        "ingest:\n  trim_rise_times: 0\n  min_time_s: 10.0\n"
    )
    workdir = make_workdir(tmp_path / "long")
    snakemake(workdir, "results/prony/metrics.json", "--configfile", CI_CONFIG, str(override))
    long_card = json.loads((workdir / "results/prony/metrics.json").read_text())
    segment_card = json.loads((ci_run / "results/prony/metrics.json").read_text())
    for key, tolerance in (("G_eq", 0.02), ("kappa", 0.02)):
        assert long_card[key] == pytest.approx(segment_card[key], rel=tolerance), key
    assert long_card["prony_rms_log10E"] < 0.02


@pytest.fixture(scope="module")
def reported_run(ci_run, tmp_path_factory):
    """A copy of the shared run with Snakemake's report built in it, once for the two tests
    that read that report. On a copy: the shared run's reports/ stays the set a fresh run
    writes (tests/test_reliability.py compares it file for file with a resumed run)."""
    run = copy_run(ci_run, tmp_path_factory.mktemp("reported") / "ci_run")
    snakemake(run, "--report", "reports/snakemake-report.html", "--configfile", CI_CONFIG)
    return run


def test_snakemake_report_builds(reported_run):
    assert (reported_run / "reports/snakemake-report.html").stat().st_size > 100_000


def test_reports_have_no_element_from_config_or_data(reported_run):
    """Both reports parsed with an HTML parser (tests/test_markup.py): Snakemake's holds only
    its template's elements (the rest is built by its scripts from the embedded JSON, where
    the config's free text lands), the project's no event handler and no outside image."""
    from test_markup import SNAKEMAKE_TEMPLATE_TAGS, assert_no_injected_element

    run = reported_run
    snakemake_report = run / "reports/snakemake-report.html"
    assert_no_injected_element(snakemake_report.read_text(), SNAKEMAKE_TEMPLATE_TAGS)
    assert_no_injected_element((run / "reports/report.html").read_text())


def _with_touched_module(tmp_path: Path, module: str) -> dict:
    """Environment in which the package is a copy with one module edited (a comment)."""
    import os

    import smpvisco.core.provenance as provenance

    copy = tmp_path / "src" / "smpvisco"
    shutil.copytree(Path(provenance.__file__).resolve().parents[1], copy)
    target = copy / module
    target.write_text(target.read_text() + "\n# touched\n")
    return {**os.environ, "PYTHONPATH": str(copy.parent)}


@pytest.mark.parametrize(
    ("module", "allowed"),
    [
        # a plot module: only its figures and the report (which embeds them) rerun
        ("reporting/recovery_plots.py", {"plot_fig4", "plot_fig5", "plot_fig6", "build_report"}),
        # a strip recovery metric: the strip jobs and their consumers, never the FE membrane
        (
            "analysis/claims/recovery.py",
            {
                "simulate_protocol",
                "simulate_virtual_experiment",
                "study_prony_terms",
                "recovery_claims",
                "plot_fig4",
                "plot_fig5",
                "plot_fig6",
                "simulate_replicate_strips",
                "strip_bands",
                "plot_strip_bands",
                "evaluate_tolerances",
                "build_report",
            },
        ),
    ],
)
def test_touched_module_reruns_only_its_jobs(ci_run, tmp_path, module, allowed):
    env = _with_touched_module(tmp_path, module)
    jobs = set(dry_run_jobs(ci_run, "--configfile", CI_CONFIG, env=env)) - {"all"}
    assert jobs, f"editing {module} reran nothing: the code digest does not cover it"
    assert jobs <= allowed, f"editing {module} also reruns {sorted(jobs - allowed)}"
    assert "simulate_membrane" not in jobs


def test_check_fails_on_an_artifact_outside_its_band(ci_run_copy):
    """`snakemake check` exits non-zero and prints the failing row when a metric leaves its
    band: here a reported shift sigma overestimated tenfold (z_rms 0.11, band 0.5..2). Runs
    on a copy of the shared CI run and restores the artifact (the check passes again)."""
    run = ci_run_copy
    path = run / "results/evaluation/identification_vs_truth.json"
    original = path.read_text()
    metrics = json.loads(original)
    metrics["shift"]["z_rms"] = 0.11
    path.write_text(json.dumps(metrics))
    try:
        out = snakemake(run, "check", "--configfile", CI_CONFIG, check=False)
    finally:
        path.write_text(original)
    assert out.returncode != 0
    row = next(line for line in out.stdout.splitlines() if line.startswith("shift_uncertainty"))
    assert row.split()[1:3] == ["0.11", "1.25"] and "FAIL" in row, row
    assert "1 tolerance check(s) failed (shift_uncertainty_calibration)" in out.stderr
    restored = snakemake(run, "check", "--configfile", CI_CONFIG)
    assert "0 failed" in restored.stdout
