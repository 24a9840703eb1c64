"""Scratch Snakemake runs: a directory linking the project (so results/ of the working
tree is never touched), ``snakemake`` with the output kept for the assertion message, the
job counts of a dry run, a copy of a finished run and the undoing of some of its jobs, and
a run made once per test session even under pytest-xdist (``shared_run``: a lock file in
the directory every worker shares)."""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
# profiles/default (cores, rerun-incomplete) is linked too unless a test runs without it
LINKED = ("Snakefile", "config.yaml", "profiles", "workflow", "scripts", "data", "tests")
CI_CONFIG = "tests/config.ci.yaml"
# The own-data examples that tests/test_examples.py runs and tests/test_bootstrap_routes.py
# reads (card and bootstrap bands), each run once per session (tests/conftest.py's
# example_run) with its bootstrap on 4 replicates (EXAMPLE_REPLICATES, in the run's
# replicates.yaml): name -> (config file, targets). The acrylate's `all` holds its bands.
EXAMPLE_RUNS = {
    "acrylate": ("tests/config.virtual_acrylate.yaml", ("all",)),
    "nafion_frequency": (
        "tests/config.virtual_nafion_frequency.yaml",
        ("results/uncertainty/bands.json",),
    ),
    "wlf_master": ("tests/config.virtual_wlf_master.yaml", ("results/uncertainty/bands.json",)),
}
EXAMPLE_REPLICATES = {"uncertainty": {"replicates": 4, "replicates_per_job": 4}}
NO_CONTROLLER_CONF = REPO / "tests/data/slurm/no-controller.conf"


def skip_absent_slurm_controller() -> bool:
    """Where a SLURM configuration names a controller that does not answer, point
    ``SLURM_CONF`` (for this process and all it starts) at one that names none; returns
    whether it did.

    Every ``snakemake`` start imports the installed SLURM executor plugin, and that import
    runs ``scontrol show config`` (for a help text) whenever ``sinfo`` is on the PATH; with a
    configured controller that is down, scontrol retries it for seconds before giving up,
    at each start. With a configuration that names no cluster scontrol fails at once, and
    the plugin's probe answers as on a machine without SLURM: nothing else changes. A
    controller that answers (CI's, for tests/test_slurm.py) is left alone, and so is a
    ``SLURM_CONF`` set by anyone else."""
    if os.environ.get("SLURM_CONF") == str(NO_CONTROLLER_CONF):
        return True
    if "SLURM_CONF" in os.environ or shutil.which("sinfo") is None:
        return False
    scontrol = shutil.which("scontrol")
    if scontrol is None:
        return False
    try:
        ping = subprocess.run([scontrol, "ping"], capture_output=True, text=True, timeout=30)
        if ping.returncode == 0 and "UP" in ping.stdout:
            return False
    except subprocess.TimeoutExpired:
        pass  # no answer is no controller
    os.environ["SLURM_CONF"] = str(NO_CONTROLLER_CONF)
    return True


def make_workdir(path: Path, profile: bool = True) -> Path:
    """``path`` with symlinks to the project's Snakefile, config, rules, scripts, data and
    tests (and profiles/, unless ``profile`` is False)."""
    path.mkdir(parents=True, exist_ok=True)
    for name in LINKED:
        if profile or name != "profiles":
            (path / name).symlink_to(REPO / name)
    return path


def snakemake(
    workdir: Path, *args: str, check: bool = True, env: dict | None = None, timeout: float = 1800
) -> subprocess.CompletedProcess:
    """``snakemake -j2 ARGS`` in ``workdir``; with ``check`` a failure raises an
    AssertionError carrying the end of Snakemake's stderr."""
    result = subprocess.run(
        [SNAKEMAKE, "-j2", *args],
        cwd=workdir,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    if check and result.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{result.stderr[-6000:]}")
    return result


def dry_run_jobs(workdir: Path, *args: str, env: dict | None = None) -> dict[str, int]:
    """Job counts of a dry run (the 'Job stats' table Snakemake prints)."""
    out = snakemake(workdir, *args, "-n", "--quiet", "rules", env=env)
    text = out.stdout + out.stderr
    if "Nothing to be done" in text:
        return {}
    table = text.split("Job stats:")[1].splitlines()
    jobs = {}
    for line in table[3:]:
        parts = line.split()
        if not parts or parts[0] == "total":
            break
        jobs[parts[0]] = int(parts[1])
    return jobs


def copy_run(run: Path, dest: Path) -> Path:
    """A copy of the finished run ``run`` at ``dest`` that Snakemake sees as the same state:
    results, reports, logs and the .snakemake metadata copied with their modification times
    (copy2), the links to the project kept as links. A test that reruns jobs works here and
    leaves the shared run as it was."""
    shutil.copytree(run, dest, symlinks=True, copy_function=shutil.copy2)
    return dest


def remove_jobs(run: Path, prefixes: tuple[str, ...]) -> list[str]:
    """Undo, in the finished run ``run``, every job whose name starts with one of
    ``prefixes``: its outputs (as its provenance record lists them), the record itself, its
    log, timing and benchmark files. The next ``snakemake`` in ``run`` runs those jobs again,
    and with them every job downstream (their inputs are then newer). Returns the names
    (``rule`` or ``rule_wildcards``, as the records are named)."""
    removed = []
    for record in sorted((run / "results/provenance").glob("*.json")):
        job = record.stem
        if not job.startswith(prefixes):
            continue
        for artifact in json.loads(record.read_text())["outputs"]:
            (run / artifact).unlink()
        record.unlink()
        for extra in (f"logs/{job}.log", f"logs/timings/{job}.json", f"logs/benchmarks/{job}.tsv"):
            (run / extra).unlink(missing_ok=True)
        removed.append(job)
    return removed


def shared_run(root: Path, build: Callable[[Path], object]) -> Path:
    """The workdir ``root/run``, made by ``build`` once for every process that asks for it.

    The first caller holds ``root.lock`` (flock) while it builds; the others wait on the lock
    and then find ``root/done``. A failed build leaves ``root/failed`` with its message, so
    the other processes fail at once with it instead of building again."""
    root.mkdir(parents=True, exist_ok=True)
    workdir, done, failed = root / "run", root / "done", root / "failed"
    with open(root.with_suffix(".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if failed.exists():
            raise AssertionError(f"the shared run in {workdir} failed:\n{failed.read_text()}")
        if not done.exists():
            try:
                build(make_workdir(workdir))
            except BaseException as error:
                failed.write_text(str(error))
                raise
            done.touch()
    return workdir
