"""A config file read into a mapping, or refused in one line naming the file, line and problem.

Snakemake parses ``--configfile`` itself, in its command line, before the Snakefile runs (a
YAML error or a top level that is not a mapping then reads ``WorkflowError: Config file is
not valid JSON or YAML``, with no line), so the Snakefile cannot catch it.  This reader gives
the line: ``make run CONFIG=my.yaml`` (and ``make check-config CONFIG=my.yaml``) run
``python -m smpvisco.core.config_file my.yaml`` before Snakemake.
"""

from __future__ import annotations

import sys
from pathlib import Path

import yaml

from smpvisco.core.errors import InputError


def _problem(exc: yaml.YAMLError) -> tuple[str, str | None]:
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else None
    return f"not valid YAML: {problem}", where


def read_config_file(path) -> dict:
    """The mapping a YAML config file holds.

    Parameters
    ----------
    path : str or Path
        The config file.

    Returns
    -------
    dict
        Its top-level mapping (section name -> section).

    Raises
    ------
    InputError
        The file is missing, not UTF-8, not valid YAML (line and column named), empty, or
        its top level is not a mapping.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(path, "no such config file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, f"cannot read the config file: {exc}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        problem, where = _problem(exc)
        raise InputError(path, problem, where) from None
    if data is None:
        raise InputError(path, "the config file is empty (expected sections such as dataset:)")
    if not isinstance(data, dict):
        raise InputError(
            path,
            f"the config must be a mapping of sections (dataset:, mastercurve:, ...), "
            f"not a {type(data).__name__}",
            where="line 1",
        )
    return data


def main(argv=None) -> int:
    """Check the config files named on the command line; one line per bad file."""
    status = 0
    for name in argv if argv is not None else sys.argv[1:]:
        try:
            read_config_file(name)
        except InputError as exc:
            print(f"InputError: {exc}", file=sys.stderr)
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main())
