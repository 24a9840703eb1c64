"""The raw files of a dataset: the inputs of its ingest job, and what a library call reads.

One table (a long table, a master curve, one sweep file) is the file itself; a folder
(segment CSVs, one sweep file per temperature) is its files matching ``dataset.pattern``,
sorted by name. :func:`smpvisco.core.config_rules.check_config` has already refused a
folder where one table is needed and the reverse.
"""

from __future__ import annotations

from pathlib import Path

from smpvisco.core.errors import InputError


def raw_files(dataset: dict) -> list[str]:
    """The raw files of ``dataset`` (the config's ``dataset`` section), as strings.

    Raises
    ------
    InputError
        A folder with no file matching ``dataset.pattern``.
    """
    source = Path(dataset["path"])
    if source.is_file():
        return [str(source)]
    pattern = dataset.get("pattern", "*.csv")
    files = sorted(p for p in source.glob(pattern) if p.is_file())
    if not files:
        raise InputError(
            "config", f"no files matching {pattern!r} in {str(source)!r}", "dataset.pattern"
        )
    return [str(f) for f in files]
