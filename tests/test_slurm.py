"""The workflow on a real SLURM cluster: Snakemake's SLURM executor plugin submits the
bootstrap replicates with sbatch, sacct shows they ran under SLURM, and the science
artifacts are byte for byte those of a local run of the same jobs.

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
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
LINKED = ("Snakefile", "config.yaml", "workflow", "scripts", "data", "tests")
TARGET = "results/uncertainty/bands.json"
# a small replicate set: 4 replicates in 2 jobs, on the identification chain
OVERRIDE = (
    "stages: {strips: false, membrane: false, uncertainty: true}\n"
    "uncertainty: {replicates: 4, replicates_per_job: 2}\n"
)

pytestmark = pytest.mark.slow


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
    path.mkdir(parents=True)
    for name in LINKED:
        (path / name).symlink_to(REPO / name)
    (path / "override.yaml").write_text(OVERRIDE)
    return path


def run(path: Path, *args: str) -> tuple[subprocess.CompletedProcess, float]:
    started = time.monotonic()
    out = subprocess.run(
        [SNAKEMAKE, TARGET, "--configfile", "tests/config.ci.yaml", "override.yaml", *args],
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


def test_replicates_run_as_slurm_jobs_and_match_a_local_run(cluster, tmp_path):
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
    job_ids = re.findall(r"submitted with SLURM jobid (\d+)", text)
    # input validation, ingest, shift, spectrum, Prony, 2 replicate batches, bands
    assert len(job_ids) == 8, text[-4000:]
    accounting = subprocess.run(
        ["sacct", "-n", "-X", "-P", "-o", "JobID,State", "-j", ",".join(job_ids)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    states = dict(line.split("|") for line in accounting.split())
    print(f"SLURM jobs: {states}; wall time {remote_s:.0f} s")
    assert set(states) == set(job_ids) and set(states.values()) == {"COMPLETED"}, states

    local, local_s = run(workdir(tmp_path / "local"), "-j2")
    print(f"local run of the same jobs: {local_s:.0f} s")
    slurm_digests = science_digests(tmp_path / "slurm")
    assert "results/uncertainty/replicates/batch_1.json" in slurm_digests
    assert slurm_digests == science_digests(tmp_path / "local")
