"""The session's shared workflow run (tests/helpers/workflow.py ``shared_run``, used by the
``ci_run`` fixture of tests/conftest.py): made once however many processes ask for it at
the same time (the pytest-xdist workers), and a failed build fails the others at once
instead of being repeated; ``copy_run`` keeps the links and the modification times that
Snakemake's up-to-date check reads; ``remove_jobs`` undoes the jobs it names, and only
those."""

from __future__ import annotations

import json
import multiprocessing
import os
import time
from pathlib import Path

import pytest
from helpers.workflow import REPO, copy_run, remove_jobs, shared_run


def _build(workdir: Path) -> None:
    # slow enough that the other processes arrive while it is building
    with open(workdir.parent / "builds.txt", "a") as log:
        log.write(f"{os.getpid()}\n")
    time.sleep(0.5)
    (workdir / "results").mkdir()
    (workdir / "results/out.txt").write_text("done")


def _ask(root: str) -> str:
    return str(shared_run(Path(root), _build))


def test_shared_run_is_built_once_for_several_processes(tmp_path):
    root = tmp_path / "shared"
    with multiprocessing.get_context("fork").Pool(3) as pool:
        workdirs = pool.map(_ask, [str(root)] * 3)
    assert len(set(workdirs)) == 1
    assert len((root / "builds.txt").read_text().splitlines()) == 1
    assert (Path(workdirs[0]) / "results/out.txt").read_text() == "done"
    assert (Path(workdirs[0]) / "Snakefile").resolve() == REPO / "Snakefile"


def test_a_failed_shared_run_fails_the_next_caller_without_a_rebuild(tmp_path):
    calls = []

    def broken(workdir: Path) -> None:
        calls.append(workdir)
        raise AssertionError("snakemake failed: rule x")

    with pytest.raises(AssertionError, match="rule x"):
        shared_run(tmp_path / "shared", broken)
    with pytest.raises(
        AssertionError, match="the shared run in .* failed:\nsnakemake failed: rule x"
    ):
        shared_run(tmp_path / "shared", broken)
    assert len(calls) == 1


def test_copy_of_a_run_keeps_links_and_modification_times(tmp_path):
    run = shared_run(tmp_path / "shared", _build)
    out = run / "results/out.txt"
    os.utime(out, (1_000_000_000, 1_000_000_000))
    copy = copy_run(run, tmp_path / "copy")
    assert (copy / "Snakefile").is_symlink()
    assert os.readlink(copy / "Snakefile") == os.readlink(run / "Snakefile")
    assert (copy / "results/out.txt").stat().st_mtime == 1_000_000_000
    (copy / "results/out.txt").write_text("changed")
    assert out.read_text() == "done"  # a real copy: the shared run is untouched


def _job(run: Path, job: str, outputs: list[str]) -> None:
    """A finished job as a run leaves it: outputs, provenance record, log, timing."""
    for name in outputs:
        (run / name).parent.mkdir(parents=True, exist_ok=True)
        (run / name).write_text(job)
    record = run / f"results/provenance/{job}.json"
    record.parent.mkdir(parents=True, exist_ok=True)
    record.write_text(json.dumps({"rule": job, "outputs": {name: "0" * 64 for name in outputs}}))
    for name in (f"logs/{job}.log", f"logs/timings/{job}.json"):
        (run / name).parent.mkdir(parents=True, exist_ok=True)
        (run / name).write_text(job)


def test_removed_jobs_lose_outputs_record_and_logs_and_the_others_keep_theirs(tmp_path):
    run = tmp_path / "run"
    _job(run, "simulate_membrane", ["results/membrane/metrics.json", "results/membrane/a.h5"])
    _job(run, "plot_fig1", ["reports/figures/fig1.png"])
    _job(run, "discretise_prony", ["results/prony/prony.json"])
    removed = remove_jobs(run, ("simulate_membrane", "plot_"))
    assert removed == ["plot_fig1", "simulate_membrane"]
    left = sorted(str(p.relative_to(run)) for p in run.rglob("*") if p.is_file())
    assert left == [
        "logs/discretise_prony.log",
        "logs/timings/discretise_prony.json",
        "results/prony/prony.json",
        "results/provenance/discretise_prony.json",
    ]
