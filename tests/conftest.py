"""Session fixtures and markers of the test suite.

``ci_run`` is the workflow on the CI configuration (tests/config.ci.yaml), run once per
test session: every test that asks for it, in any module, reads the same finished run.
Under pytest-xdist each worker is its own process with its own session, so the run is made
in the directory all workers share (the parent of each worker's basetemp, as pytest-xdist
documents) under a lock: the first worker runs it, another one waiting on the lock finds
it done. The tests that ask for it are also put in one xdist group ("ci_run", make test's
``--dist loadgroup``), so one worker makes the run and reads it while the other works
through the rest of the suite instead of waiting on the lock. A test that reruns jobs asks
for ``ci_run_copy`` and leaves the shared run as it was.

The users of a module-scoped fixture form one xdist group per module (and per parameter of
a parametrized one), so each such fixture is built once, not once per worker; and the
modules are sorted longest first (make test keeps that order: ``--no-loadscope-reorder``).
"""

from __future__ import annotations

import os

import pytest
from helpers.workflow import CI_CONFIG, copy_run, shared_run, snakemake


@pytest.fixture(scope="session")
def ci_run(tmp_path_factory):
    """The finished CI-configuration run (read only: see ``ci_run_copy``)."""
    base = tmp_path_factory.getbasetemp()
    shared = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    return shared_run(shared / "ci_run", lambda run: snakemake(run, "--configfile", CI_CONFIG))


@pytest.fixture
def ci_run_copy(ci_run, tmp_path):
    """A private copy of ``ci_run`` (same files, times and Snakemake metadata) to rerun in."""
    return copy_run(ci_run, tmp_path / "ci_run")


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
    # every reader of the shared run in one xdist group (pytest-xdist reads the groups once
    # collection is finished), and marked as a workflow test; the users of a module fixture
    # in one group per module (and fixture parameter)
    for item in items:
        if "ci_run" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("ci_run"))
            item.add_marker(pytest.mark.workflow)
        elif group := _module_fixture_group(item):
            item.add_marker(pytest.mark.xdist_group(group))
    # Longest first, so that short tests fill the end on both workers instead of one long
    # test making the wall time at the end: the modules that read the shared run (its first
    # reader makes it), then those with slow tests, then the rest. Whole modules move (a
    # stable sort by module), so a module fixture is still built once in a serial run.
    rank: dict[str, int] = {}
    for item in items:
        own = 0 if "ci_run" in item.fixturenames else 1 if item.get_closest_marker("slow") else 2
        rank[_module(item)] = min(own, rank.get(_module(item), 2))
    items.sort(key=lambda item: rank[_module(item)])
