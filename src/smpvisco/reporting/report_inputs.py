"""What the report is built from: plain data read from the workflow's artifacts
(``scripts/build_report.py``), and the small formatting helpers every section shares.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class ReportInputs:
    """Everything the report shows, read from the workflow's artifacts."""

    config: dict
    figures: dict[int, Path] = field(default_factory=dict)
    metrics: dict[str, dict] = field(default_factory=dict)  # stage name -> metrics dict
    tolerances: list[dict] = field(default_factory=list)
    provenance: list[dict] = field(default_factory=list)
    choices: list[dict] = field(default_factory=list)  # {"topic", "choice", "where"}
    extra_figures: dict[str, Path] = field(default_factory=dict)  # unnumbered: name -> PNG
    run: str = ""  # digest of every artifact the report describes (results/manifest.json)


def fmt(value, digits=4) -> str:
    """A number as the report shows it: ``digits`` significant digits, "–" for None or
    a non-finite value."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def dotted_value(d: dict, dotted: str):
    """``d[a][b]...`` for ``dotted`` = "a.b..."; None where a key is missing."""
    for part in dotted.split("."):
        if not isinstance(d, dict) or part not in d:
            return None
        d = d[part]
    return d
