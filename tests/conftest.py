"""Session fixtures and markers of the test suite.

``ci_run`` is the workflow on the CI configuration (tests/config.ci.yaml), run once per
test session: every test that asks for it, in any module, reads the same finished run.
Under pytest-xdist each worker is its own process with its own session, so the run is made
in the directory all workers share (the parent of each worker's basetemp, as pytest-xdist
documents) under a lock: the first worker runs it, another one waiting on the lock finds
it done. The tests that read it are also put in one xdist group ("ci_run", make test's
``--dist loadgroup``), so one worker makes the run and reads it. A test that reruns jobs asks
for ``ci_run_copy`` (or ``ci_run_copy_without``, some jobs undone) and leaves the shared run
as it was; those tests (the FE runs of the membrane bands, the killed and resumed run: the
longest of the suite) form the group "ci_run_copies", queued with the slow modules, so the
other worker reaches it after the run is made and reruns in its copies while the first
worker goes on with the readers.

The users of a module-scoped fixture form one xdist group per module (and per parameter of
a parametrized one), so each such fixture is built once, not once per worker; and the
modules are sorted longest first (make test keeps that order: ``--no-loadscope-reorder``).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from helpers.workflow import (
    CI_CONFIG,
    EXAMPLE_REPLICATES,
    EXAMPLE_RUNS,
    copy_run,
    remove_jobs,
    shared_run,
    skip_absent_slurm_controller,
    snakemake,
)


def pytest_configure(config):
    # before pytest-xdist starts its workers, which inherit the environment
    skip_absent_slurm_controller()


def _shared_dir(tmp_path_factory) -> Path:
    """The directory every process of the session shares: the basetemp, or under
    pytest-xdist its parent (each worker's basetemp lies in it)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@pytest.fixture(scope="session")
def ci_run(tmp_path_factory):
    """The finished CI-configuration run (read only: see ``ci_run_copy``)."""

    def build(run: Path) -> None:
        snakemake(run, "--configfile", CI_CONFIG)

    return shared_run(_shared_dir(tmp_path_factory) / "ci_run", build)


@pytest.fixture(scope="session")
def example_run(tmp_path_factory):
    """``example_run(name)``: the finished run of the own-data example ``name`` of
    ``helpers.workflow.EXAMPLE_RUNS`` with its bootstrap on 4 replicates (the override in the
    run's ``replicates.yaml``), made once per session: tests/test_examples.py runs its
    example (the acrylate's ``all``; ``check`` on the others) and
    tests/test_bootstrap_routes.py reads the card and bands of the same configuration, so
    one run serves both. Read only, but for the jobs a ``check`` adds."""

    def run_of(name: str) -> Path:
        config, targets = EXAMPLE_RUNS[name]

        def build(run: Path) -> None:
            (run / "replicates.yaml").write_text(json.dumps(EXAMPLE_REPLICATES))
            snakemake(run, *targets, "--configfile", config, "replicates.yaml")

        return shared_run(_shared_dir(tmp_path_factory) / f"example_{name}", build)

    return run_of


@pytest.fixture
def ci_run_copy(ci_run, tmp_path):
    """A private copy of ``ci_run`` (same files, times and Snakemake metadata) to rerun in."""
    return copy_run(ci_run, tmp_path / "ci_run")


@pytest.fixture
def ci_run_copy_without(ci_run, tmp_path):
    """``ci_run_copy_without(*prefixes)``: a private copy of ``ci_run`` in which the jobs
    whose names start with ``prefixes`` are undone (``helpers.workflow.remove_jobs``), so
    that the next run in it redoes them and what is downstream; returns the copy and the
    names of the undone jobs."""

    def copy_without(*prefixes: str) -> tuple:
        run = copy_run(ci_run, tmp_path / "ci_run")
        return run, remove_jobs(run, prefixes)

    return copy_without


def _module_fixture_group(item) -> str | None:
    """The xdist group of a test that uses a module-scoped fixture: its module, and the
    parameters of its parametrized module-scoped fixtures (tests/test_bootstrap_routes.py's
    ``example``: one workflow run per example). Each xdist worker builds a module fixture
    for itself, so without a group the tests of one module, spread over both workers, build
    it twice; per parameter, the examples still run on both workers."""
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return None
    names = [
        name
        for name in item.fixturenames
        if any(d.scope == "module" for d in info.name2fixturedefs.get(name, ()))
    ]
    if not names:
        return None
    callspec = getattr(item, "callspec", None)
    params = [f":{n}={callspec.params[n]}" for n in names if callspec and n in callspec.params]
    # pytest-xdist finds the group after the last "@", and only past the last "]"
    return "".join([_module(item), *params]).translate(str.maketrans("@[]", "___"))


def _module(item) -> str:
    return item.nodeid.split("::")[0]


def pytest_collection_modifyitems(items):
    # every reader of the shared run in one xdist group, those that rerun in a copy of it in
    # another (pytest-xdist reads the groups once collection is finished), all marked as
    # workflow tests; the users of a module fixture in one group per module (and parameter)
    copies: set[str] = set()
    for item in items:
        fixtures = set(getattr(item, "fixturenames", ()))
        if "ci_run" in fixtures:
            if fixtures & {"ci_run_copy", "ci_run_copy_without"}:
                copies.add(item.nodeid)
            group = "ci_run_copies" if item.nodeid in copies else "ci_run"
            item.add_marker(pytest.mark.xdist_group(group))
            item.add_marker(pytest.mark.workflow)
        elif group := _module_fixture_group(item):
            item.add_marker(pytest.mark.xdist_group(group))
    # Longest first, so that short tests fill the end on both workers instead of one long
    # test making the wall time at the end: the modules that read the shared run (its first
    # reader makes it), then those with slow tests, then the rest. Whole modules move (a
    # stable sort by module), so a module fixture is still built once in a serial run; the
    # reruns in copies of the shared run (no module fixture) go with the slow modules, so
    # that the worker that does not make the shared run starts on those and reaches the
    # copies once the run is made, instead of waiting on its lock.
    rank: dict[str, int] = {}
    for item in items:
        own = 0 if "ci_run" in item.fixturenames else 1 if item.get_closest_marker("slow") else 2
        own = 1 if item.nodeid in copies else own
        rank[_module(item)] = min(own, rank.get(_module(item), 2))
    items.sort(key=lambda item: 1 if item.nodeid in copies else rank[_module(item)])
