"""Provenance records: what made each artifact.

Every workflow step writes one JSON record next to its outputs with the sha256 of each
output and input, the config section the step used (its Snakemake params), the project
version from git and the versions of the scientific packages.  No clock reading goes into
a record or any other artifact under ``results/``, so two runs on the same inputs give
the same bytes; start, end and wall times go to ``logs/timings/<record>.json``
(:func:`add_timings` adds a step's own timings there).
``pipeline_step`` wraps a script body so that logging goes to the rule's log file and the
record is written only when the body succeeded.
"""

from __future__ import annotations

import functools
import hashlib
import logging
import subprocess
import sys
import time
from contextlib import contextmanager
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path

from smpvisco.core.errors import InputError
from smpvisco.core.io import atomic_write_json

SCIENTIFIC_PACKAGES = (
    "numpy",
    "scipy",
    "pandas",
    "matplotlib",
    "scikit-fem",
    "meshio",
    "snakemake",
    "pyyaml",
)


def sha256_file(path) -> str:
    """SHA-256 of a file's bytes, read in 1 MiB blocks.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    str
        Hexadecimal digest.
    """
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def package_versions() -> dict[str, str]:
    """Versions of Python and of the scientific packages a record depends on.

    Returns
    -------
    dict
        name -> version string, ``"not installed"`` for a missing package.
    """
    versions = {"python": sys.version.split()[0]}
    for name in SCIENTIFIC_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def _package_version() -> str:
    try:
        return metadata.version("smpvisco")
    except metadata.PackageNotFoundError:
        return "unknown"


def project_version() -> str:
    """``git describe`` of the working tree (``-dirty`` when it has local changes).

    Returns
    -------
    str
        ``<package version>+g<describe>``, or the package version alone outside a git tree.
    """
    try:
        out = subprocess.run(
            ["git", "describe", "--always", "--dirty", "--tags"],
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        )
        return f"{_package_version()}+g{out.stdout.strip()}"
    except (OSError, subprocess.SubprocessError):
        return _package_version()


def _files(named) -> list[str]:
    return [str(p) for p in named if Path(str(p)).is_file()]


def build_record(rule, inputs, outputs, params) -> dict:
    """The provenance record of one step (no clock readings: see the module docstring).

    Parameters
    ----------
    rule : str
        Rule name (with the case for per-case rules).
    inputs, outputs : list of str
        Files read and written; each gets its SHA-256.
    params : dict
        The rule's parameters (config values and the code digest).

    Returns
    -------
    dict
        ``rule, outputs, inputs, params, project_version, packages``.
    """
    return {
        "rule": rule,
        "outputs": {p: sha256_file(p) for p in outputs},
        "inputs": {p: sha256_file(p) for p in inputs},
        "params": params,
        "project_version": project_version(),
        "packages": package_versions(),
    }


def _params_dict(params) -> dict:
    keys = list(params.keys()) if hasattr(params, "keys") else []
    return {k: params[k] for k in keys}


_TIMINGS: dict = {}


def add_timings(**values) -> None:
    """Timings of the running step (seconds) for its ``logs/timings`` file, never for an
    artifact: wall times differ from run to run and would break byte reproducibility.

    Parameters
    ----------
    **values : float or dict
        Named timings, merged into the step's timing file.
    """
    _TIMINGS.update(values)


def _timings_path(smk, log_path):
    if not log_path:
        return None
    return Path(log_path).parent / "timings" / (Path(str(smk.output.provenance)).stem + ".json")


class _FileOnly(logging.Filter):
    """Keeps records marked ``file_only`` (the traceback of a bad-input error) off the
    console: the console shows the error in one line."""

    def filter(self, record):
        return not getattr(record, "file_only", False)


def _configure_logging(log_path):
    handlers = [logging.FileHandler(log_path, mode="w")] if log_path else []
    console = logging.StreamHandler(sys.stderr)
    # the log file gets everything; the console (Snakemake's output) only what needs a look
    console.setLevel(logging.WARNING if log_path else logging.INFO)
    console.addFilter(_FileOnly())
    handlers.append(console)
    logging.basicConfig(
        level=logging.INFO,
        format="%(asctime)s %(name)s %(levelname)s %(message)s",
        handlers=handlers,
        force=True,
    )
    logging.captureWarnings(True)


@contextmanager
def pipeline_step(smk):
    """Run a Snakemake script body with logging to ``smk.log[0]`` and a provenance record.

    The record goes to ``smk.output.provenance``; it is written last, after every other
    output exists, so a failed step leaves no record.  Bad input
    (:class:`smpvisco.core.errors.InputError`) is printed once, as the first line of the
    step's console output (``InputError: <file>:<where>: <problem>``), its traceback only
    in the log, and the step exits with status 1.

    Parameters
    ----------
    smk : snakemake.script.Snakemake
        The ``snakemake`` object of the script.

    Yields
    ------
    logging.Logger
        The step's logger (file: everything; console: warnings and errors).
    """
    log_path = smk.log[0] if len(smk.log) else None
    _configure_logging(log_path)
    logger = logging.getLogger(smk.rule)
    started, clock = datetime.now(UTC), time.perf_counter()
    _TIMINGS.clear()
    try:
        yield logger
    except InputError as exc:
        logger.error("step %s failed", smk.rule, exc_info=True, extra={"file_only": True})
        print(f"InputError: {exc}", file=sys.stderr, flush=True)
        if log_path:
            print(f"(traceback in {log_path})", file=sys.stderr, flush=True)
        raise SystemExit(1) from None
    except Exception:
        logger.exception("step %s failed", smk.rule)
        raise
    record_path = str(smk.output.provenance)
    outputs = [p for p in _files(smk.output) if p != record_path]
    record = build_record(smk.rule, _files(smk.input), outputs, _params_dict(smk.params))
    atomic_write_json(record_path, record)
    logger.info("provenance record written to %s", record_path)
    timings_path = _timings_path(smk, log_path)
    if timings_path is not None:
        timing = {"rule": smk.rule, "started": started.isoformat(timespec="seconds")}
        timing |= {"wall_time_s": time.perf_counter() - clock, **_TIMINGS}
        atomic_write_json(timings_path, timing)


def run_manifest(records: list[dict], root=".") -> dict:
    """All provenance records of a run, each marked current (every output still has the
    recorded sha256) or stale (an output changed or vanished since its record was written).

    Parameters
    ----------
    records : list of dict
        Records as :func:`build_record` writes them.
    root : str or Path
        Folder the recorded paths are relative to.

    Returns
    -------
    dict
        ``project_version``, ``packages``, ``n_records``, ``records`` (the current ones, sorted
        by rule) and ``stale`` (rule names of the others).
    """
    current, stale = [], []
    for record in records:
        ok = all(
            (Path(root) / path).is_file() and sha256_file(Path(root) / path) == digest
            for path, digest in record.get("outputs", {}).items()
        )
        (current if ok else stale).append(record)
    ordered = sorted(current, key=lambda r: (r["rule"], sorted(r.get("outputs", {}))))
    run = hashlib.sha256()
    for record in ordered:
        for path, digest in sorted(record.get("outputs", {}).items()):
            run.update(f"{path} {digest}\n".encode())
    return {
        "run": run.hexdigest()[:16],
        "status": "current",
        "project_version": project_version(),
        "packages": package_versions(),
        "n_records": len(current),
        "records": ordered,
        "stale": sorted(r["rule"] for r in stale),
    }


def mark_manifest_stale(path, reason: str) -> bool:
    """After a failed run: mark the manifest of the previous run as not current.

    The artifacts it lists (``prony.json``, ``report.html``, ...) belong to the run named
    by its ``run`` digest, not to the run that just failed.

    Parameters
    ----------
    path : path
        ``results/manifest.json``.
    reason : str
        What happened, recorded in the manifest.

    Returns
    -------
    bool
        False when there is no manifest to mark.
    """
    import json

    path = Path(path)
    if not path.is_file():
        return False
    manifest = json.loads(path.read_text())
    manifest["status"] = "stale"
    manifest["stale_reason"] = (
        f"{reason}; the artifacts listed belong to run {manifest.get('run', '(unknown)')}"
    )
    atomic_write_json(path, manifest)
    return True


def _package_root() -> Path:
    """The ``smpvisco`` folder (this module lives in its ``core/``)."""
    return Path(__file__).resolve().parents[1]


def _imported_modules(path: Path) -> frozenset[str]:
    """Names ``smpvisco.x.y`` a file imports (``from smpvisco.x import y`` gives both
    ``smpvisco.x`` and ``smpvisco.x.y``; the caller keeps those that are files)."""
    source = path.read_text()
    key = hashlib.sha256(source.encode()).hexdigest()
    stored = _stored_imports()
    names = stored.get(key)
    if isinstance(names, list) and all(isinstance(name, str) for name in names):
        _used_imports.add(key)
        return frozenset(names)
    found = _imports_in_source(source, str(path))
    stored[key] = sorted(found)
    _used_imports.add(key)
    _unsaved_imports.add(key)
    return found


# The imports of each module, kept between processes: every Snakemake start takes the
# digest of some 40 scripts, which means parsing the ~200 modules they import (0.85 s of
# CPU, a quarter of a dry run), and a test session starts Snakemake ~100 times. Keyed on
# the sha256 of the module's text, as _imports_in_source is on the text: an edited module
# is new text, so it is parsed again, and a stale entry can never be read for it. The file
# lies in the package's __pycache__ (where numba keeps its compiled kernels); a package
# folder that cannot be written keeps no file, and a missing or unreadable file is empty.
_IMPORTS_FILE = "code_imports.json"
_IMPORTS_VERSION = 1
_IMPORTS_KEPT = 4096  # entries beyond it: only those of this process are written back
_used_imports: set[str] = set()
_unsaved_imports: set[str] = set()


def _imports_path() -> Path:
    return _package_root() / "__pycache__" / _IMPORTS_FILE


@functools.cache
def _stored_imports() -> dict:
    import json

    try:
        data = json.loads(_imports_path().read_text())
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict) or data.get("version") != _IMPORTS_VERSION:
        return {}
    imports = data.get("imports")
    return imports if isinstance(imports, dict) else {}


def _save_imports() -> None:
    """Write the entries parsed in this process to the file (atomically: a concurrent
    Snakemake start reads the old file or the new one; the last writer's file stays)."""
    if not _unsaved_imports:
        return
    stored = _stored_imports()
    if len(stored) > _IMPORTS_KEPT:
        stored = {key: stored[key] for key in _used_imports}
    try:
        _imports_path().parent.mkdir(exist_ok=True)
        atomic_write_json(_imports_path(), {"version": _IMPORTS_VERSION, "imports": stored})
    except OSError:
        return
    _unsaved_imports.clear()


@functools.lru_cache(maxsize=4096)
def _imports_in_source(source: str, filename: str) -> frozenset[str]:
    """The ``smpvisco`` imports of one module's source. Cached on the text itself: the
    Snakefile takes the digest of some 40 scripts, which import mostly the same modules, and
    parsing each module again for every script was two thirds of a dry run's CPU time; an
    edited file is new text, so it is parsed again."""
    import ast

    names = set()
    for node in _statements(ast.parse(source, filename=filename).body):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names if a.name.split(".")[0] == "smpvisco")
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.split(".")[0] == "smpvisco":
                names.add(node.module)
                names.update(f"{node.module}.{a.name}" for a in node.names)
    return frozenset(names)


def _statements(body):
    """Every statement of ``body`` and of the blocks nested in it (if, try, with, def, class,
    match), not descending into expressions: an import is a statement, so this finds the
    imports ``ast.walk`` finds while visiting a small part of the nodes (the walk over every
    expression node was most of a dry run's digest time)."""
    for node in body:
        yield node
        for block in ("body", "orelse", "finalbody", "handlers", "cases"):
            yield from _statements(getattr(node, block, ()))


def _module_file(name: str, root: Path) -> Path | None:
    parts = name.split(".")[1:]
    base = root.joinpath(*parts)
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def code_files(script, package_root=None) -> list[Path]:
    """A workflow script and every ``smpvisco`` module it imports, transitively.

    Parameters
    ----------
    script : path-like
        The Snakemake script.
    package_root : path-like, optional
        The ``smpvisco`` package folder; default: the installed one.

    Returns
    -------
    list of Path
        The script first, then the modules (``__init__`` files included where imported).
    """
    root = Path(package_root) if package_root is not None else _package_root()
    # each name looked up once (a file or not): most modules import the same core modules,
    # and the file-system lookups of the names already found were most of the walk
    resolved: dict[str, Path | None] = {}
    pending = [Path(script)]
    files = [Path(script)]
    while pending:
        for name in sorted(_imported_modules(pending.pop())):
            if name in resolved:
                continue
            path = resolved[name] = _module_file(name, root)
            if path is not None:
                pending.append(path)
                files.append(path)
    _save_imports()
    return files


def code_digest(script, package_root=None) -> str:
    """sha256 over the files of :func:`code_files` (16 hex digits).

    Snakemake reruns a job when its script changes but not when the package code it calls
    changes; a rule that carries this digest as a parameter reruns in both cases, and the
    digest lands in the provenance record with the other parameters.

    Parameters
    ----------
    script : str or Path
        The script (or module) whose imports are followed.
    package_root : str or Path, optional
        The ``smpvisco`` package folder; default: the installed one.

    Returns
    -------
    str
        The first 16 hex digits of the digest over the files' package-relative paths and
        contents.
    """
    root = Path(package_root) if package_root is not None else _package_root()
    named = {
        (path.relative_to(root) if path.is_relative_to(root) else Path(path.name)).as_posix(): path
        for path in code_files(script, root)
    }
    digest = hashlib.sha256()
    # sorted by the names hashed, not by absolute paths: the digest of the same code must
    # not depend on where the package and the scripts lie relative to each other
    for name in sorted(named):
        digest.update(name.encode())
        digest.update(named[name].read_bytes())
    return digest.hexdigest()[:16]
