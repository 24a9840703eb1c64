"""Reliability of the workflow as a user meets it (slow: real Snakemake runs).

- bad input stops the run with one ``InputError`` line naming file and place, exit != 0,
  and no file under results/ (a sample of the corpus of tests/helpers/corpus.py, one case of
  each kind);
- a run killed with SIGKILL in the middle of the membrane job resumes with a plain
  ``snakemake -j2`` (profiles/default: rerun-incomplete; stale locks and partial files
  cleared), and its artifacts are byte-identical to those of an uninterrupted run: every
  file under results/ and reports/ has the same sha256 (no clock reading is written into
  an artifact; timings live in logs/). The killed run is a copy of the session's CI run
  with the membrane job, every figure and the report undone, so those jobs are computed
  twice independently and must agree to the byte;
- the report of the clean run in headless Chromium (tests/helpers/browser.py): every image
  decodes, every section is there, and Chromium reports no console error, exception or
  failed load; a copy with an injected ``console.error`` and thrown error must fail that.
"""

from __future__ import annotations

import copy
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml
from helpers import corpus, formats_corpus
from helpers.browser import (
    assert_injected_errors_caught,
    check_report,
    inject_errors,
    needs_chromium,
)
from helpers.workflow import CI_CONFIG, SNAKEMAKE, make_workdir, snakemake

from smpvisco.core.provenance import sha256_file

# Every test here starts Snakemake or reads the shared CI run (ci_run, tests/conftest.py).
pytestmark = [pytest.mark.slow, pytest.mark.workflow]

SAMPLE = (
    "seg: set point 20 degC off",
    "seg: stress 1e308",
    "seg: only one segment",
    "long: text modulus",
    "sweep: text cell",
    "config: T_min above T_max",
    "config: T_ref outside the data",
    "config: script in dataset name",
)


def _files(root: Path) -> list[Path]:
    return sorted(p for p in root.rglob("*") if p.is_file())


def _run_case(tmp_path, case, base) -> tuple[Path, str, list[str]]:
    """The CI run with ``case`` applied to ``base``'s dataset: work folder, output and its
    ``InputError`` lines, after asserting that it failed and wrote nothing under results/."""
    work, config = base(tmp_path)
    config = copy.deepcopy(config)
    case.mutate(work, config)
    override = tmp_path / "case.yaml"
    override.write_text(yaml.safe_dump(config))
    workdir = make_workdir(tmp_path / "run")
    out = snakemake(workdir, "--configfile", CI_CONFIG, str(override), check=False)
    text = out.stdout + out.stderr
    assert out.returncode != 0
    assert not _files(workdir / "results"), _files(workdir / "results")
    return work, text, [line for line in text.splitlines() if line.startswith("InputError: ")]


@pytest.mark.parametrize("name", SAMPLE)
def test_bad_input_stops_the_run_before_any_output(tmp_path, name):
    case = next(c for c in corpus.BAD if c.name == name)
    _, text, lines = _run_case(tmp_path, case, corpus.base_dataset)
    assert len(lines) == 1, text[-3000:]  # once, not twice
    assert case.where in lines[0] and "Traceback" not in text, text[-3000:]


# The cases of tests/test_corpus_formats.py that used to run to a wrong card or stop late,
# after files were written, or blame results/segments/segments.csv instead of the raw file.
FORMATS_SAMPLE = (
    "seg: half its rows in Pa under an MPa header",
    "seg: time in ms under an s header",
    "freq: millipascal",
    "freq: sweep scaled x1e-3 overlaps no neighbour",
    "shift: text cell",
    "shift: factors with a jump (not decreasing with T)",
    "master: duplicated time",
    "config: missing shift_factors file",
    "config: temperature_sweep is a folder",
)


@pytest.mark.parametrize("name", FORMATS_SAMPLE)
def test_bad_table_input_stops_the_run_before_any_output(tmp_path, name):
    cases = formats_corpus.SEG_BAD + formats_corpus.BAD
    case = next(c for c in cases if c.name == name)
    base = corpus.base_dataset if name.startswith("seg:") else formats_corpus.base_dataset
    work, text, lines = _run_case(tmp_path, case, base)
    assert len(lines) == 1, text[-3000:]
    # the raw file by its path, or the config key
    assert case.where in lines[0], lines[0]
    assert str(work) in lines[0] or lines[0].startswith("InputError: config:"), lines[0]
    assert "Traceback" not in text, text[-3000:]


def _kill_during(workdir: Path, log: str, timeout_s: float = 1200.0) -> None:
    """Start a run, SIGKILL its whole process group once ``log`` has been written to."""
    process = subprocess.Popen(
        [SNAKEMAKE, "-j2", "--configfile", CI_CONFIG],
        cwd=workdir,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.monotonic() + timeout_s
    target = workdir / log
    try:
        while not (target.is_file() and target.stat().st_size > 2000):
            assert process.poll() is None, "the run ended before the job to kill started"
            assert time.monotonic() < deadline
            time.sleep(0.5)
    finally:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()


# What the killed run redoes (undone in its copy of the shared run, with everything downstream):
# the membrane job it is killed in, and every job that draws a figure or writes the report,
# where a clock reading, an unordered write or a threaded sum would show. The jobs upstream
# (identification, bootstrap, strips) are computed twice independently, and compared byte for
# byte, by tests/test_slurm.py (a SLURM run against a local run of the same jobs).
REDONE = ("simulate_membrane", "plot_", "check_consistency", "evaluate_tolerances", "build_report")


def test_killed_run_resumes_and_matches_a_clean_run_byte_for_byte(ci_run, ci_run_copy_without):
    workdir, undone = ci_run_copy_without(*REDONE)
    assert {"simulate_membrane", "plot_fig1", "plot_fig8", "build_report"} <= set(undone), undone
    assert not (workdir / "results/membrane/metrics.json").exists()
    _kill_during(workdir, "logs/simulate_membrane.log")
    assert list((workdir / ".snakemake" / "locks").glob("*.lock"))  # the kill left its locks
    # what a SIGKILL inside atomic_write_* leaves behind
    partial = workdir / "results/prony/.prony.json.k1ll3d.part.json"
    partial.write_text("{half")
    # a plain rerun, as docs/usage.md says: no --unlock, no --rerun-incomplete
    subprocess.run(
        [SNAKEMAKE, "-j2", "--configfile", CI_CONFIG],
        cwd=workdir,
        check=True,
        capture_output=True,
        timeout=1800,
    )
    assert not partial.exists()
    clean = {p.relative_to(ci_run): p for d in ("results", "reports") for p in _files(ci_run / d)}
    resumed = {
        p.relative_to(workdir): p for d in ("results", "reports") for p in _files(workdir / d)
    }
    assert set(clean) == set(resumed)
    differing = sorted(str(k) for k in clean if sha256_file(clean[k]) != sha256_file(resumed[k]))
    assert not differing, differing
    # the undone jobs did run again: their timings are this run's
    for job in undone:
        assert (workdir / f"logs/timings/{job}.json").is_file(), job


# Sections every CI report must carry (the CI configuration runs every stage, with a truth).
SECTIONS = (
    "Summary",
    *(f"Fig. {n}:" for n in range(1, 9)),
    "Claims of the paper",
    "Uncertainty",
    "Virtual specimen",
    "Modelling choices",
    "Tolerance checks",
    "Provenance",
    "How to reproduce",
)


@needs_chromium
def test_report_in_a_real_browser(ci_run, tmp_path):
    findings, screenshot = check_report(ci_run / "reports/report.html", tmp_path)
    # Figs. 1-8, the two bootstrap figures of the uncertainty section and the two of the
    # consistency checks
    assert len(findings["images"]) == 12
    assert all(image["width"] > 0 and image["height"] > 0 for image in findings["images"])
    assert findings["problems"] == []
    for section in SECTIONS:
        assert any(h.startswith(section) for h in findings["headings"]), section
    assert screenshot.stat().st_size > 10_000


@needs_chromium
def test_browser_check_fails_on_a_report_with_injected_errors(ci_run, tmp_path):
    # the check above can fail: the same report with a console.error and a thrown error
    copy = inject_errors(ci_run / "reports/report.html", tmp_path / "report_injected.html")
    findings, _ = check_report(copy, tmp_path, screenshot_name="report_injected_errors.png")
    assert_injected_errors_caught(findings)
    assert len(findings["problems"]) == 2, findings["problems"]  # nothing else is wrong


def test_changed_reference_temperature_or_raw_file_reruns_the_chain(ci_run, tmp_path):
    # Regression: with the stamp as an ancient() input, Snakemake reran only
    # validate_inputs and ignored the changed T_ref of shift_mastercurve.
    override = tmp_path / "tref.yaml"
    override.write_text("mastercurve:\n  T_ref: 154.0\n")
    out = snakemake(ci_run, "-n", "--quiet", "rules", "--configfile", CI_CONFIG, str(override))
    text = out.stdout + out.stderr
    for rule in ("validate_inputs", "shift_mastercurve", "discretise_prony", "build_report"):
        assert rule in text, text[-2000:]
