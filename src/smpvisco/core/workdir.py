"""State a killed run leaves in a working directory, and how the next run clears it.

A run killed with SIGKILL leaves Snakemake's directory locks (the next run then stops with
a ``LockException``) and hidden ``.*.part*`` files of interrupted atomic writes.  The
kernel releases an ``flock`` when its process dies, however it dies: a run that gets the
exclusive lock of ``.snakemake/smpvisco-run.lock`` knows no other run of this workflow is
alive in the directory, so any Snakemake lock found there is stale.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from smpvisco.core.io import remove_partial_files

_HELD: list[int] = []  # descriptors kept open (and locked) for the life of the process


def claim_workdir(root=".") -> bool:
    """Take the run lock of ``root`` for the life of this process.

    Parameters
    ----------
    root : path
        The working directory of the run.

    Returns
    -------
    bool
        True when no other live process of this workflow holds it.
    """
    state = Path(root) / ".snakemake"
    state.mkdir(parents=True, exist_ok=True)
    fd = os.open(state / "smpvisco-run.lock", os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return False
    _HELD.append(fd)
    return True


def clear_stale_state(root=".", artifact_dirs=("results", "reports")) -> list[Path]:
    """Remove Snakemake locks and partial files left by a killed run.

    Call only after :func:`claim_workdir` returned True.

    Parameters
    ----------
    root : path
        The working directory of the run.
    artifact_dirs : sequence of str
        Folders under ``root`` searched for partial files.

    Returns
    -------
    list of Path
        The files removed.
    """
    removed = sorted((Path(root) / ".snakemake" / "locks").glob("*.lock"))
    for path in removed:
        path.unlink(missing_ok=True)
    for folder in artifact_dirs:
        removed += remove_partial_files(Path(root) / folder)
    return removed
