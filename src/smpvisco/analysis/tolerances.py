"""Tolerance checks on the workflow's artifacts.

``tests/tolerances.yaml`` lists each checked metric (and the optional stage it belongs to,
``strips`` or ``membrane``, which config.yaml can switch off): where its value is read (a
``metrics.json`` file and a dotted key), what it is checked against (an analytic value or
the virtual specimen's truth: kind ``correctness``; a recorded earlier value: kind
``stability``), the target, the tolerance and why that tolerance. Claims of the paper are
*not* checked here: they get a verdict in the report, and an honest "not reproduced" is a
result, not a failure.

A check passes when ``|value - target| <= tolerance`` (``mode: abs``), when
``|value - target| <= tolerance * |target|`` (``mode: rel``), or when ``value <= target``
/ ``value >= target`` (``mode: max`` / ``min``; tolerance is then 0 and documents nothing).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from smpvisco.core.schema import load_yaml

MODES = ("abs", "rel", "max", "min")
KINDS = ("correctness", "stability", "target")


@dataclass(frozen=True)
class Check:
    name: str
    file: str
    key: str
    kind: str
    source: str
    target: float
    tolerance: float
    mode: str
    why: str

    def passes(self, value: float) -> bool:
        if value is None or not math.isfinite(value):
            return False
        if self.mode == "abs":
            return abs(value - self.target) <= self.tolerance
        if self.mode == "rel":
            return abs(value - self.target) <= self.tolerance * abs(self.target)
        if self.mode == "max":
            return value <= self.target
        return value >= self.target


def load_checks(path, configuration: str | None = None, stages=None) -> list[Check]:
    """Read the check list; keep only checks that apply to ``configuration`` and whose
    ``stage`` (default: identification, always run) is among the enabled ``stages``.

    Parameters
    ----------
    path : str or Path
        The check list (``smpvisco/core/schemas/tolerances.schema.yaml``); a bad entry raises
        an ``InputError`` naming the file and its key path (``checks[3].mode``).
    configuration : str, optional
        ``report.configuration``; None keeps the checks of every configuration.
    stages : collection of str, optional
        Enabled optional stages (``strips``, ``membrane``); None keeps all.

    Returns
    -------
    list of Check
    """
    entries = load_yaml(path, "tolerances", defaults=True)["checks"]
    fields = [f for f in Check.__dataclass_fields__ if f not in ("target", "tolerance")]
    checks = []
    for entry in entries:
        applies = entry.get("configurations")
        if configuration is not None and applies is not None and configuration not in applies:
            continue
        if (
            stages is not None
            and entry["stage"] != "identification"
            and entry["stage"] not in stages
        ):
            continue
        checks.append(
            Check(
                **{k: entry[k] for k in fields},
                target=float(entry["target"]),
                tolerance=float(entry["tolerance"]),
            )
        )
    return checks


def read_metric(root, file: str, key: str):
    """Value at dotted ``key`` of the JSON file ``root/file`` (None when absent)."""
    path = Path(root) / file
    if not path.is_file():
        return None
    value = json.loads(path.read_text())
    for part in key.split("."):
        if isinstance(value, dict) and part in value:
            value = value[part]
        elif isinstance(value, list) and part.isdigit() and int(part) < len(value):
            value = value[int(part)]
        else:
            return None
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def evaluate(checks: list[Check], root=".") -> pd.DataFrame:
    rows = []
    for check in checks:
        value = read_metric(root, check.file, check.key)
        rows.append(
            {
                "metric": check.name,
                "kind": check.kind,
                "source": check.source,
                "value": value,
                "target": check.target,
                "tolerance": check.tolerance,
                "mode": check.mode,
                "pass": check.passes(value),
                "why": check.why,
            }
        )
    return pd.DataFrame(rows)


def format_table(frame: pd.DataFrame) -> str:
    lines = [f"{'metric':48s} {'value':>12s} {'target':>12s} {'tol':>9s} {'mode':>4s}  result"]
    for row in frame.to_dict("records"):
        value = "missing" if pd.isna(row["value"]) else f"{row['value']:.6g}"
        lines.append(
            f"{row['metric']:48s} {value:>12s} {row['target']:>12.6g} {row['tolerance']:>9.3g} "
            f"{row['mode']:>4s}  {'pass' if row['pass'] else 'FAIL'}"
        )
    failed = int((~frame["pass"]).sum())
    lines.append(f"{len(frame) - failed} passed, {failed} failed")
    return "\n".join(lines)
