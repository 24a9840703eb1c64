"""Atomic file writing: an artifact is either complete or absent, never half-written."""

from __future__ import annotations

import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np


@contextmanager
def atomic_path(path):
    """Yield a temporary path next to ``path``; rename it onto ``path`` only on success.

    Parameters
    ----------
    path : str or Path
        The final file; its folder is created if missing.

    Yields
    ------
    Path
        A temporary file in the same folder (same file system, so the rename is atomic). On
        an exception it is deleted and ``path`` is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.", suffix=".part" + path.suffix, dir=path.parent
    )
    os.close(fd)
    # mkstemp creates 0600 files; artifacts should get the usual permissions under the umask.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


PARTIAL_GLOB = ".*.part*"  # what atomic_path names its temporary files


def remove_partial_files(root) -> list[Path]:
    """Delete the temporary files of interrupted atomic writes under ``root``.

    A process killed with SIGKILL inside ``atomic_path`` cannot remove its temporary file;
    call this at the start of a run, when no writer is alive.

    Parameters
    ----------
    root : path
        Folder searched recursively (missing folders are skipped).

    Returns
    -------
    list of Path
        The files removed.
    """
    root = Path(root)
    if not root.is_dir():
        return []
    removed = sorted(p for p in root.rglob(PARTIAL_GLOB) if p.is_file())
    for path in removed:
        path.unlink(missing_ok=True)
    return removed


def _to_builtin(obj):
    if isinstance(obj, dict):
        return {str(k): _to_builtin(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_to_builtin(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _to_builtin(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def atomic_write_json(path, data) -> None:
    """Write ``data`` as indented JSON, atomically.

    Parameters
    ----------
    path : str or Path
        Target file.
    data : object
        JSON-able data; numpy arrays and scalars are converted to Python lists and numbers,
        dict keys to strings, NaN written as ``NaN``.

    Returns
    -------
    None
    """
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(_to_builtin(data), indent=2, allow_nan=True) + "\n")


def atomic_write_text(path, text: str) -> None:
    """Write ``text`` to ``path``, atomically.

    Parameters
    ----------
    path : str or Path
        Target file.
    text : str
        The content.

    Returns
    -------
    None
    """
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def atomic_write_csv(path, frame, **kwargs) -> None:
    """Write a DataFrame as CSV without its index, atomically.

    Parameters
    ----------
    path : str or Path
        Target file.
    frame : pandas.DataFrame
        The table.
    **kwargs
        Passed to ``DataFrame.to_csv``.

    Returns
    -------
    None
    """
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False, **kwargs)
