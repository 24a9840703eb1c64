"""The workflow on a real SLURM cluster: Snakemake's SLURM executor plugin submits the
bootstrap replicates and a small temperature-memory map with sbatch, sacct shows they ran
under SLURM, and the science artifacts are byte for byte those of a local run of the same
jobs. Run with ``-s`` to see the job ids, states and wall times.

Needs a running cluster (``workflow/cluster/local-slurm.sh start``, as ``.ci/run`` does)
and the plugin (pinned in ``requirements.txt``). Without them the test is skipped, unless
SMPVISCO_REQUIRE_SLURM=1 (CI), where it fails.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import time
from pathlib import Path

import pytest
from helpers.workflow import SNAKEMAKE, make_workdir

# a small replicate set (4 replicates in 2 jobs) and a 2 x 2 map from 2 replicate cards
CONFIGS = ("tests/config.ci.yaml", "tests/config.slurm.yaml")
TARGETS = (
    "results/uncertainty/bands.json",
    "results/uncertainty/tm_map_1.0.csv",
    "results/uncertainty/tm_map_2.0.csv",
)
# input validation, ingest, shift, spectrum, Prony, 2 replicate batches, bands, 2 map rates
EXPECTED_JOBS = 10

pytestmark = [pytest.mark.slow, pytest.mark.workflow, pytest.mark.slurm]


def _cluster_problem() -> str | None:
    if shutil.which("sbatch") is None or shutil.which("sacct") is None:
        return "no SLURM client commands (sbatch, sacct)"
    try:
        import snakemake_executor_plugin_slurm  # noqa: F401
    except ImportError:
        return "snakemake-executor-plugin-slurm is not installed (requirements.txt)"
    ping = subprocess.run(["scontrol", "ping"], capture_output=True, text=True)
    if ping.returncode != 0 or "UP" not in ping.stdout:
        return "no SLURM controller answers (workflow/cluster/local-slurm.sh start)"
    return None


@pytest.fixture(scope="module")
def cluster():
    problem = _cluster_problem()
    if problem:
        if os.environ.get("SMPVISCO_REQUIRE_SLURM") == "1":
            pytest.fail(problem)
        pytest.skip(problem)


def workdir(path: Path) -> Path:
    return make_workdir(path, profile=False)


def run(path: Path, *args: str) -> tuple[subprocess.CompletedProcess, float]:
    started = time.monotonic()
    out = subprocess.run(
        [SNAKEMAKE, *TARGETS, "--configfile", *CONFIGS, *args],
        cwd=path,
        capture_output=True,
        text=True,
        timeout=1800,
    )
    assert out.returncode == 0, out.stderr[-6000:]
    return out, time.monotonic() - started


def science_digests(path: Path) -> dict[str, str]:
    """sha256 of every artifact under results/ except the provenance records (which hold
    host names, start and end times)."""
    return {
        str(p.relative_to(path)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted((path / "results").rglob("*"))
        if p.is_file() and "provenance" not in p.parts
    }


def accounting(job_ids: list[str]) -> dict[str, dict]:
    """sacct's record of each job: name, state, elapsed wall time."""
    out = subprocess.run(
        ["sacct", "-n", "-X", "-P", "-o", "JobID,JobName,State,Elapsed", "-j", ",".join(job_ids)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    records = {}
    for line in out.splitlines():
        job, name, state, elapsed = line.split("|")
        records[job] = {"name": name, "state": state, "elapsed": elapsed}
    return records


def test_replicates_and_map_run_as_slurm_jobs_and_match_a_local_run(cluster, tmp_path):
    remote, remote_s = run(
        workdir(tmp_path / "slurm"),
        "--workflow-profile",
        "workflow/profiles/slurm",
        "--slurm-no-account",
        "--slurm-init-seconds-before-status-checks",
        "2",
        "--seconds-between-status-checks",
        "3",
    )
    text = remote.stdout + remote.stderr
    # the plugin names the job's log after its rule: .../slurm_logs/rule_<name>/...
    submitted = re.findall(r"submitted with SLURM jobid (\d+) \(log: \S*?rule_(\w+)", text)
    rules = dict(submitted)
    job_ids = list(rules)
    assert len(job_ids) == EXPECTED_JOBS, text[-4000:]
    records = accounting(job_ids)
    for job, record in sorted(records.items(), key=lambda item: int(item[0])):
        print(f"SLURM job {job}: {record['state']:9s} {record['elapsed']}  {rules[job]}")
    print(f"SLURM run: {len(records)} jobs, wall time {remote_s:.0f} s")
    assert set(records) == set(job_ids), records
    assert {r["state"] for r in records.values()} == {"COMPLETED"}, records

    local, local_s = run(workdir(tmp_path / "local"), "-j2")
    print(f"local run of the same jobs (-j2): wall time {local_s:.0f} s")
    slurm_digests = science_digests(tmp_path / "slurm")
    for artifact in (
        "results/uncertainty/replicates/batch_1.json",
        "results/uncertainty/bands.json",
        "results/uncertainty/tm_map_2.0.csv",
    ):
        assert artifact in slurm_digests, sorted(slurm_digests)
    assert slurm_digests == science_digests(tmp_path / "local")
