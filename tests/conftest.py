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


def pytest_collection_modifyitems(items):
    # every reader of the shared run in one xdist group (pytest-xdist reads the groups once
    # collection is finished), and marked as a workflow test
    for item in items:
        if "ci_run" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("ci_run"))
            item.add_marker(pytest.mark.workflow)
