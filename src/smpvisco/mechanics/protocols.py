"""Thermo-mechanical protocols of the strip experiments as data (the metrics of their
results are in ``smpvisco.analysis.claims.recovery``).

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

Keys, types and ranges are those of ``smpvisco/core/schemas/protocol.schema.yaml`` (one
``oneOf`` branch per segment kind), which the workflow's config schema uses as well; this
module adds what a schema cannot say: placeholder substitution, unique segment names, and
the durations of temperature ramps.
"""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass, field

from smpvisco.core.errors import InputError
from smpvisco.core.schema import validate

SEGMENT_KINDS = ("hold", "strain_ramp", "temperature_ramp", "release")
CONTROLS = ("strain", "force")
SCHEMA = "protocol"  # smpvisco/core/schemas/protocol.schema.yaml: keys, types, ranges
_NUMBER_KEYS = ("duration_s", "strain_target", "strain_rate_per_s", "temperature_target_C",
                "rate_C_per_min")  # fmt: skip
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


def _segment(d: dict, state: dict) -> Segment:
    """A schema-valid segment dict -> Segment; ``state`` carries temperature and control.

    An omitted ``control`` continues the previous segment's (a strain ramp is always
    strain-controlled, a release always ends at zero force); a temperature ramp's duration
    follows from the temperature it starts at.
    """
    kind = d["kind"]
    default_control = {"strain_ramp": "strain", "release": "force"}.get(kind, state["control"])
    seg = {
        "name": d.get("name", f"{kind}_{state['index']}"),
        "kind": kind,
        "control": d.get("control", default_control),
    }
    for key in ("duration_s", "strain_target", "strain_rate_per_s"):
        if key in d:
            seg[key] = float(d[key])
    if kind == "temperature_ramp":
        target, rate = float(d["temperature_target_C"]), float(d["rate_C_per_min"])
        seg.update(temperature_target_C=target, rate_C_per_min=rate)
        seg["duration_s"] = abs(target - state["T"]) / rate * 60.0
        state["T"] = target
    state["control"] = seg["control"]
    state["index"] += 1
    return Segment(**seg)


def _placeholders_left(spec: dict, source, name) -> None:
    """A protocol is concrete: a "{parameter}" left in a number field has no case."""
    values = [("initial_temperature_C", spec["initial_temperature_C"])]
    values += [
        (f"segments[{i}].{k}", v)
        for i, d in enumerate(spec["segments"])
        for k, v in d.items()
        if k in _NUMBER_KEYS
    ]
    for where, value in values:
        if isinstance(value, str):
            raise InputError(source, "placeholders need a list of cases", _where(name, key=where))


def build_protocol(name, spec, source="config.yaml:protocols", family=None, parameters=None):
    """One protocol from a placeholder-free spec (``protocol`` in protocol.schema.yaml).

    Parameters
    ----------
    name : str
        Protocol name; the error messages start their key path with it.
    spec : dict
        ``initial_temperature_C``, ``segments`` and optionally ``choices``, ``description``.
    source : str
        The file (and section) the spec came from, for error messages.
    family, parameters : optional
        Family name (default ``name``) and the case parameters of a template.

    Returns
    -------
    Protocol
    """
    spec = validate(spec, SCHEMA, "/$defs/protocol", source=source, prefix=[name])
    _placeholders_left(spec, source, name)
    state = {"T": float(spec["initial_temperature_C"]), "control": "force", "index": 0}
    parsed = tuple(_segment(d, state) for d in spec["segments"])
    names = [s.name for s in parsed]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(
            source, f"segment names must be unique, repeated: {dup}", _where(name, key="segments")
        )
    return Protocol(
        name=name,
        family=family or name,
        initial_temperature_C=float(spec["initial_temperature_C"]),
        segments=parsed,
        parameters=dict(parameters or {}),
        choices=tuple(spec.get("choices", [])),
        description=str(spec.get("description", "")),
    )


def protocols_from_config(section: dict, source="config.yaml:protocols") -> dict[str, Protocol]:
    """All protocols of the ``protocols:`` config section, keyed by protocol name.

    Parameters
    ----------
    section : dict
        Protocol families (``families`` in protocol.schema.yaml).
    source : str
        The file and section, for error messages (key paths start at the family name).

    Returns
    -------
    dict
        Protocol name (the family's, or each case's) -> Protocol.
    """
    section = validate(section, SCHEMA, "/$defs/families", source=source)
    out = {}
    for family, spec in section.items():
        template = {k: v for k, v in spec.items() if k != "cases"}
        if "cases" not in spec:
            if _PLACEHOLDER.search(repr(template)):
                raise InputError(source, "placeholders need a list of cases", family)
            items = [(family, {}, template)]
        else:
            items = []
            for case in spec["cases"]:
                params = {k: v for k, v in case.items() if k != "name"}
                spec_i = _substitute(copy.deepcopy(template), params, source, case["name"])
                items.append((case["name"], params, spec_i))
        for name, params, spec_i in items:
            if name in out:
                raise InputError(source, f"protocol name {name!r} is used twice", family)
            out[name] = build_protocol(name, spec_i, source, family=family, parameters=params)
    return out
