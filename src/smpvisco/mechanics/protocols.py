"""Thermo-mechanical protocols of the strip experiments as data (the metrics of their
results are in ``smpvisco.analysis.recovery``).

A protocol is an initial temperature and a list of segments run one after the other on a
homogeneous strip (paper Sec. 2.2, see also ``docs/protocols.md``). Segment kinds:

- ``hold``: time passes at constant temperature; ``control: strain`` holds the current
  axial strain, ``control: force`` holds zero axial force. Key: ``duration_s``.
- ``strain_ramp``: the axial engineering strain goes linearly to ``strain_target`` at
  constant temperature, in ``duration_s`` or at ``strain_rate_per_s``.
- ``temperature_ramp``: the temperature goes linearly to ``temperature_target_C`` at
  ``rate_C_per_min``, either at constant strain (``control: strain``) or at zero force
  (``control: force``).
- ``release``: the axial force goes linearly from its current value to zero in ``duration_s``
  at constant temperature (unloading).

Configuration (``protocols:`` of config.yaml) holds *families*. A family with ``cases`` is a
template: every string value ``"{name}"`` is replaced by that case's parameter, so the three
temperature-memory runs are one template and three one-line cases. A family without cases is
one protocol named after the family. Each family may list ``choices``: modelling choices
where the paper is silent (rates, holds), carried into the report.
"""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass, field

import numpy as np

from smpvisco.core.errors import InputError

SEGMENT_KINDS = ("hold", "strain_ramp", "temperature_ramp", "release")
CONTROLS = ("strain", "force")
_KEYS = {
    "hold": {"required": {"duration_s"}, "optional": {"control"}},
    "strain_ramp": {
        "required": set(),
        "optional": {"strain_target", "duration_s", "strain_rate_per_s", "control"},
    },
    "temperature_ramp": {
        "required": {"temperature_target_C", "rate_C_per_min"},
        "optional": {"control"},
    },
    "release": {"required": {"duration_s"}, "optional": {"control"}},
}
_PLACEHOLDER = re.compile(r"\{([A-Za-z_][A-Za-z0-9_]*)\}")


@dataclass(frozen=True)
class Segment:
    name: str
    kind: str
    control: str
    duration_s: float | None = None
    strain_target: float | None = None
    strain_rate_per_s: float | None = None
    temperature_target_C: float | None = None
    rate_C_per_min: float | None = None


@dataclass(frozen=True)
class Protocol:
    name: str
    family: str
    initial_temperature_C: float
    segments: tuple[Segment, ...]
    parameters: dict = field(default_factory=dict)
    choices: tuple[str, ...] = ()
    description: str = ""


def _where(protocol, index=None, key=None):
    out = protocol
    if index is not None:
        out += f".segments[{index}]"
    if key is not None:
        out += f".{key}"
    return out


def _substitute(value, params, source, where):
    """Replace "{name}" placeholders by case parameters; a lone placeholder keeps its type."""
    if isinstance(value, dict):
        return {k: _substitute(v, params, source, f"{where}.{k}") for k, v in value.items()}
    if isinstance(value, list):
        return [_substitute(v, params, source, f"{where}[{i}]") for i, v in enumerate(value)]
    if not isinstance(value, str):
        return value
    names = _PLACEHOLDER.findall(value)
    for name in names:
        if name not in params:
            raise InputError(
                source,
                f"placeholder {{{name}}} has no value in this case "
                f"(case parameters: {sorted(params)})",
                where,
            )
    full = _PLACEHOLDER.fullmatch(value)
    if full:
        return params[full.group(1)]
    return _PLACEHOLDER.sub(lambda m: str(params[m.group(1)]), value)


def _number(value, source, where, positive=False, nonneg=False):
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise InputError(source, f"expected a number, got {value!r}", where)
    try:
        x = float(value)
    except ValueError:
        raise InputError(source, f"expected a number, got {value!r}", where) from None
    if not np.isfinite(x):
        raise InputError(source, f"expected a finite number, got {value!r}", where)
    if positive and x <= 0:
        raise InputError(source, f"must be > 0, got {x}", where)
    if nonneg and x < 0:
        raise InputError(source, f"must be >= 0, got {x}", where)
    return x


def _parse_segment(d, protocol, index, source, state):
    """Validate one segment dict; ``state`` tracks temperature and control for checks."""
    where = _where(protocol, index)
    if not isinstance(d, dict):
        raise InputError(source, f"segment must be a mapping, got {type(d).__name__}", where)
    kind = d.get("kind")
    if kind not in SEGMENT_KINDS:
        raise InputError(
            source,
            f"unknown segment kind {kind!r}; expected one of {SEGMENT_KINDS}",
            _where(protocol, index, "kind"),
        )
    name = d.get("name", f"{kind}_{index}")
    if not isinstance(name, str) or not name:
        raise InputError(
            source, "segment name must be a non-empty string", _where(protocol, index, "name")
        )
    allowed = _KEYS[kind]["required"] | _KEYS[kind]["optional"] | {"kind", "name"}
    for key in d:
        if key not in allowed:
            raise InputError(
                source,
                f"key not allowed for a {kind} segment (allowed: {sorted(allowed)})",
                _where(protocol, index, key),
            )
    for key in _KEYS[kind]["required"]:
        if key not in d:
            raise InputError(source, f"{kind} segment needs this key", _where(protocol, index, key))

    default_control = {
        "hold": state["control"],
        "strain_ramp": "strain",
        "temperature_ramp": state["control"],
        "release": "force",
    }[kind]
    control = d.get("control", default_control)
    if control not in CONTROLS:
        raise InputError(
            source,
            f"control must be one of {CONTROLS}, got {control!r}",
            _where(protocol, index, "control"),
        )
    if kind == "strain_ramp" and control != "strain":
        raise InputError(
            source, "a strain_ramp is strain-controlled", _where(protocol, index, "control")
        )
    if kind == "release" and control != "force":
        raise InputError(
            source,
            "a release ends at zero force (control: force)",
            _where(protocol, index, "control"),
        )

    def num(key, **kw):
        if key not in d or d[key] is None:
            return None
        return _number(d[key], source, _where(protocol, index, key), **kw)

    seg = dict(name=name, kind=kind, control=control)
    if kind in ("hold", "release"):
        seg["duration_s"] = num("duration_s", nonneg=True)
    elif kind == "strain_ramp":
        if "strain_target" not in d:
            raise InputError(
                source, "strain_ramp needs this key", _where(protocol, index, "strain_target")
            )
        seg["strain_target"] = num("strain_target")
        if seg["strain_target"] <= -1.0:
            raise InputError(
                source, "engineering strain must be > -1", _where(protocol, index, "strain_target")
            )
        has_duration = d.get("duration_s") is not None
        has_rate = d.get("strain_rate_per_s") is not None
        if has_duration == has_rate:
            raise InputError(
                source,
                "strain_ramp needs exactly one of duration_s and strain_rate_per_s",
                where,
            )
        seg["duration_s"] = num("duration_s", nonneg=True)
        seg["strain_rate_per_s"] = num("strain_rate_per_s", positive=True)
    else:
        seg["temperature_target_C"] = num("temperature_target_C")
        seg["rate_C_per_min"] = num("rate_C_per_min", positive=True)
        seg["duration_s"] = (
            abs(seg["temperature_target_C"] - state["T"]) / seg["rate_C_per_min"] * 60.0
        )
        state["T"] = seg["temperature_target_C"]
    state["control"] = control
    return Segment(**seg)


def build_protocol(name, spec, source="config.yaml:protocols", family=None, parameters=None):
    """One protocol from a (placeholder-free) spec with initial_temperature_C and segments."""
    family = family or name
    if not isinstance(spec, dict):
        raise InputError(source, "protocol must be a mapping", name)
    for key in ("initial_temperature_C", "segments"):
        if key not in spec:
            raise InputError(source, "protocol needs this key", _where(name, key=key))
    T0 = _number(spec["initial_temperature_C"], source, _where(name, key="initial_temperature_C"))
    segments = spec["segments"]
    if not isinstance(segments, list) or not segments:
        raise InputError(source, "segments must be a non-empty list", _where(name, key="segments"))
    state = {"T": T0, "control": "force"}
    parsed = tuple(_parse_segment(d, name, i, source, state) for i, d in enumerate(segments))
    names = [s.name for s in parsed]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(
            source, f"segment names must be unique, repeated: {dup}", _where(name, key="segments")
        )
    choices = spec.get("choices", [])
    if not isinstance(choices, list) or not all(isinstance(c, str) for c in choices):
        raise InputError(source, "choices must be a list of strings", _where(name, key="choices"))
    return Protocol(
        name=name,
        family=family,
        initial_temperature_C=T0,
        segments=parsed,
        parameters=dict(parameters or {}),
        choices=tuple(choices),
        description=str(spec.get("description", "")),
    )


def protocols_from_config(section: dict, source="config.yaml:protocols") -> dict[str, Protocol]:
    """All protocols of the ``protocols:`` config section, keyed by protocol name."""
    if not isinstance(section, dict) or not section:
        raise InputError(source, "protocols section must be a non-empty mapping")
    out = {}
    for family, spec in section.items():
        if not isinstance(spec, dict):
            raise InputError(source, "protocol family must be a mapping", family)
        cases = spec.get("cases")
        template = {k: v for k, v in spec.items() if k != "cases"}
        if cases is None:
            if _PLACEHOLDER.search(repr(template)):
                raise InputError(source, "placeholders need a list of cases", family)
            items = [(family, {}, template)]
        else:
            if not isinstance(cases, list) or not cases:
                raise InputError(
                    source, "cases must be a non-empty list", _where(family, key="cases")
                )
            items = []
            for i, case in enumerate(cases):
                where = f"{family}.cases[{i}]"
                if not isinstance(case, dict) or not isinstance(case.get("name"), str):
                    raise InputError(source, "each case is a mapping with a string name", where)
                params = {k: v for k, v in case.items() if k != "name"}
                spec_i = _substitute(copy.deepcopy(template), params, source, case["name"])
                items.append((case["name"], params, spec_i))
        for name, params, spec_i in items:
            if name in out:
                raise InputError(source, f"protocol name {name!r} is used twice", family)
            out[name] = build_protocol(name, spec_i, source, family=family, parameters=params)
    return out
