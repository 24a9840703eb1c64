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

Each evaluated check has a status: ``pass``, ``FAIL`` or ``not applicable`` (n/a), always
with a reason. A check is not applicable when this run's configuration excludes it (its
``configurations`` list, or a ``stage`` switched off in config.yaml), when its
``not_applicable_when`` condition holds on the artifacts, or when the run did not
produce its metric (the artifact or its key is absent: e.g. no truth configured, no measured
sweep). An n/a check is listed with that reason, counted apart, and neither passes nor fails.
A value that is present but not a finite number (NaN, inf, null, text) FAILS; when the artifact
lists the cases behind it under ``<key>_non_finite_cases``, the reason names them.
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


# "not applicable" rather than "n/a" in the table: pandas reads "n/a" back as a missing value.
PASS, FAIL, NOT_APPLICABLE = "pass", "FAIL", "not applicable"
_ABSENT = object()


def not_applicable_reasons(path, configuration: str | None = None, stages=None, root=None) -> dict:
    """Check name -> why it does not apply: the checks of ``path`` that :func:`load_checks`
    leaves out for ``configuration`` and the enabled ``stages`` and, with ``root`` (where the
    artifacts are), those whose ``not_applicable_when`` condition holds on the artifacts:
    ``{file, key, equals, reason}``, the check does not apply when the value at ``key`` of
    ``file`` equals ``equals`` (an absent file or key: the check applies)."""
    entries = load_yaml(path, "tolerances", defaults=True)["checks"]
    reasons = {}
    for entry in entries:
        applies = entry.get("configurations")
        stage = entry.get("stage", "identification")
        condition = entry.get("not_applicable_when")
        if configuration is not None and applies is not None and configuration not in applies:
            reasons[entry["name"]] = (
                f"applies to configurations {', '.join(applies)} only; this run is "
                f"{configuration}: {entry.get('source', '')}"
            )
        elif stages is not None and stage != "identification" and stage not in stages:
            reasons[entry["name"]] = f"stage '{stage}' is switched off (config stages.{stage})"
        elif condition and root is not None:
            value, _ = _lookup(root, condition["file"], condition["key"])
            equals = condition["equals"]
            matches = value in equals if isinstance(equals, list) else value == equals
            if value is not _ABSENT and matches:
                reasons[entry["name"]] = (
                    f"{condition['reason']} ({condition['key']} = {json.dumps(value)})"
                )
    return reasons


def _lookup(root, file: str, key: str):
    """Raw value at dotted ``key`` of ``root/file``, or ``_ABSENT`` and why."""
    path = Path(root) / file
    if not path.is_file():
        return _ABSENT, f"{file} was not produced in this run"
    value = json.loads(path.read_text())
    for part in key.split("."):
        if isinstance(value, dict) and part in value:
            value = value[part]
        elif isinstance(value, list) and part.isdigit() and int(part) < len(value):
            value = value[int(part)]
        else:
            return _ABSENT, f"{file} has no {key} in this run"
    return value, ""


def _as_number(value):
    if isinstance(value, bool):
        return float(value)
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def read_metric(root, file: str, key: str):
    """Value at dotted ``key`` of the JSON file ``root/file`` (None when absent or not a
    number)."""
    raw, _ = _lookup(root, file, key)
    return None if raw is _ABSENT else _as_number(raw)


def outcome(check: Check, root=".", not_applicable: dict | None = None):
    """``(value, status, reason)`` of one check on the artifacts under ``root``."""
    if not_applicable and check.name in not_applicable:
        return None, NOT_APPLICABLE, not_applicable[check.name]
    raw, absent = _lookup(root, check.file, check.key)
    if raw is _ABSENT:
        return None, NOT_APPLICABLE, absent
    value = _as_number(raw)
    if value is None or not math.isfinite(value):
        cases, _ = _lookup(root, check.file, f"{check.key}_non_finite_cases")
        named = f" (cases: {', '.join(map(str, cases))})" if isinstance(cases, list) else ""
        return value, FAIL, f"{check.key} = {raw!r} is not a finite number{named}"
    if check.passes(value):
        return value, PASS, "within the band"
    return value, FAIL, f"outside the band: {_band_text(check)}"


def _band_text(check: Check) -> str:
    if check.mode == "abs":
        return f"|value - {check.target:g}| <= {check.tolerance:g}"
    if check.mode == "rel":
        return f"|value - {check.target:g}| <= {check.tolerance:g} x {abs(check.target):g}"
    return f"value {'<=' if check.mode == 'max' else '>='} {check.target:g}"


def evaluate(checks: list[Check], root=".", not_applicable: dict | None = None) -> pd.DataFrame:
    """One row per check: value, band, ``status`` (pass | FAIL | not applicable), ``reason``.
    ``not_applicable``: check name -> reason (see :func:`not_applicable_reasons`); the
    boolean ``pass`` column is True for a real pass only."""
    rows = []
    for check in checks:
        value, status, reason = outcome(check, root, not_applicable)
        rows.append(
            {
                "metric": check.name,
                "kind": check.kind,
                "source": check.source,
                "value": value,
                "target": check.target,
                "tolerance": check.tolerance,
                "mode": check.mode,
                "pass": status == PASS,
                "status": status,
                "reason": reason,
                "why": check.why,
            }
        )
    return pd.DataFrame(rows)


def failed(frame: pd.DataFrame) -> pd.DataFrame:
    """The rows that really fail (n/a rows are not failures)."""
    return frame[frame["status"] == FAIL]


def format_table(frame: pd.DataFrame) -> str:
    """The table ``check`` prints: one row per check, the reason of every FAIL and n/a."""
    lines = [f"{'metric':48s} {'value':>12s} {'target':>12s} {'tol':>9s} {'mode':>4s}  result"]
    for row in frame.to_dict("records"):
        value = "–" if pd.isna(row["value"]) else f"{row['value']:.6g}"
        line = (
            f"{row['metric']:48s} {value:>12s} {row['target']:>12.6g} {row['tolerance']:>9.3g} "
            f"{row['mode']:>4s}  {'n/a' if row['status'] == NOT_APPLICABLE else row['status']}"
        )
        if row["status"] != PASS:
            line += f"  ({row['reason']})"
        lines.append(line)
    counts = frame["status"].value_counts()
    lines.append(
        f"{int(counts.get(PASS, 0))} passed, {int(counts.get(FAIL, 0))} failed, "
        f"{int(counts.get(NOT_APPLICABLE, 0))} not applicable"
    )
    return "\n".join(lines)
