"""JSON schemas of the package's inputs: load, validate, defaults.

The schemas live in ``smpvisco/core/schemas/*.schema.yaml`` (package data), so the package
validates its inputs without the workflow folder; ``workflow/schemas/config.schema.yaml``
refers to the same files, so a default is written down once. Schemas refer to each other
by relative file name (``protocol.schema.yaml#/$defs/protocol``).

Errors are ``InputError``s naming the file and the key path (``tme.segments[3].duration_s``).
A ``oneOf`` whose schema carries ``discriminator: {propertyName: kind}`` reports the errors of
the branch chosen by that key; a failing subschema with a ``description`` reports it.
"""

from __future__ import annotations

import copy
import heapq
import math
from functools import cache
from importlib.resources import files
from pathlib import Path
from urllib.parse import urlparse
from urllib.request import url2pathname

import yaml
from jsonschema import Draft202012Validator
from jsonschema.exceptions import ValidationError, relevance
from referencing import Registry, Resource

from smpvisco.core.errors import InputError

SCHEMA_DIR = Path(str(files("smpvisco.core") / "schemas"))


# PyYAML's C parser where it is built in (the same safe constructor, so the same values):
# every Snakemake start and many of its jobs parse these schemas again
_SCHEMA_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@cache
def _contents(path: Path) -> dict:
    return yaml.load(path.read_text(), Loader=_SCHEMA_LOADER)


def _retrieve(uri: str) -> Resource:
    return Resource.from_contents(_contents(Path(url2pathname(urlparse(uri).path))))


def load(name: str) -> dict:
    """The schema ``name`` (e.g. ``"protocol"`` for ``protocol.schema.yaml``), a fresh copy."""
    return copy.deepcopy(_contents(SCHEMA_DIR / f"{name}.schema.yaml"))


def _subschema(name: str, pointer: str) -> dict:
    node = load(name)
    for part in [p for p in pointer.strip("#").split("/") if p]:
        node = node[part]
    return node


@cache
def _validator(name: str, pointer: str) -> Draft202012Validator:
    uri = (SCHEMA_DIR / f"{name}.schema.yaml").resolve().as_uri()
    root = load(name)
    registry = Registry(retrieve=_retrieve).with_resource(uri, Resource.from_contents(root))
    return Draft202012Validator({"$ref": f"{uri}#{pointer}"}, registry=registry)


def format_path(path) -> str:
    """``("tme", "segments", 3, "duration_s")`` -> ``"tme.segments[3].duration_s"``."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _discriminated(error: ValidationError) -> ValidationError | None:
    """For a discriminated ``oneOf``: the best error of the branch the key selects, or an
    error on the key itself when no branch has its value."""
    schema = error.schema if isinstance(error.schema, dict) else {}
    key = (schema.get("discriminator") or {}).get("propertyName")
    if key is None or not isinstance(error.instance, dict) or not error.context:
        return None
    title = schema.get("title", "mapping")
    if key not in error.instance:
        return ValidationError(f"{title} needs this key", path=[*error.absolute_path, key])
    branches: dict[int, list[ValidationError]] = {}
    for sub in error.context:
        branches.setdefault(sub.relative_schema_path[0], []).append(sub)
    wrong = [e for e in error.context if e.validator == "const" and list(e.relative_path) == [key]]
    chosen = [
        errs for i, errs in branches.items() if i not in {e.relative_schema_path[0] for e in wrong}
    ]
    if len(chosen) == 1:
        return max(chosen[0], key=relevance)
    allowed = sorted({e.validator_value for e in wrong})
    value = error.instance[key]
    problem = f"unknown {title} {key} {value!r}; expected one of {allowed}"
    return ValidationError(problem, path=[*error.absolute_path, key])


# Validators whose failure is best explained by the failing subschema's description.
_DESCRIBED = ("oneOf", "anyOf", "const", "pattern", "type", "not")


def _most_relevant(errors) -> ValidationError:
    """``jsonschema.exceptions.best_match``, except that it descends into the branch a
    discriminator selects and stops at a failing subschema that describes itself."""
    best = max(errors, key=relevance)
    while True:
        chosen = _discriminated(best)
        if chosen is not None:
            best = chosen
            continue
        described = isinstance(best.schema, dict) and "description" in best.schema
        if not best.context or (described and best.validator in _DESCRIBED):
            return best
        smallest = heapq.nsmallest(2, best.context, key=relevance)
        if len(smallest) == 2 and relevance(smallest[0]) == relevance(smallest[1]):
            return best
        best = smallest[0]


def _problem(error: ValidationError) -> tuple[list, str]:
    """(key path, message) of one error, phrased for a person editing the file."""
    path = list(error.absolute_path)
    schema, value, kind = error.schema, error.instance, error.validator
    title = schema.get("title", "mapping") if isinstance(schema, dict) else "mapping"
    if kind == "required":
        missing = [k for k in error.validator_value if k not in value]
        return [*path, missing[0]], f"{title} needs this key"
    if kind == "additionalProperties":
        allowed = sorted(schema.get("properties", {}))
        extra = sorted(set(value) - set(allowed))
        return [*path, extra[0]], f"key not allowed for a {title} (allowed: {allowed})"
    if kind == "type" and error.validator_value == "object":
        # a short description names what was expected (a segment, ...); a long one is prose
        description = schema.get("description", "")
        what = f"{description}; " if description and len(description) <= 100 else ""
        return path, f"{what}must be a mapping of keys to values, got {value!r}"
    limit = error.validator_value
    if kind == "type":
        # a scalar key's description says what the key means (docs/configuration.md is
        # rendered from it), not what went wrong: name the expected type
        return path, f"expected {limit}, got {value!r}"
    if isinstance(schema, dict) and "description" in schema and kind in _DESCRIBED:
        return path, f"{schema['description']}; got {value!r}"
    words = {
        "minimum": f"must be >= {limit}",
        "exclusiveMinimum": f"must be > {limit}",
        "maximum": f"must be <= {limit}",
        "exclusiveMaximum": f"must be < {limit}",
        "enum": f"must be one of {limit}",
        "type": f"expected {limit}",
        "minItems": f"needs at least {limit} item(s)",
        "maxItems": f"takes at most {limit} item(s)",
        "minProperties": f"needs at least {limit} key(s)",
    }
    if kind in words:
        return path, f"{words[kind]}, got {value!r}"
    return path, error.message


def _non_finite(value, path=()):
    """Key path of the first NaN or infinity in ``value`` (YAML ``.nan``, ``.inf``), or None."""
    if isinstance(value, float) and not math.isfinite(value):
        return list(path)
    items = (
        value.items()
        if isinstance(value, dict)
        else enumerate(value)
        if isinstance(value, list)
        else ()
    )
    for key, item in items:
        found = _non_finite(item, (*path, key))
        if found is not None:
            return found
    return None


def _resolve(schema: dict, name: str) -> tuple[dict, str]:
    """Follow ``$ref``s between the package schemas; (subschema, file stem)."""
    while "$ref" in schema:
        file, _, pointer = schema["$ref"].partition("#")
        name = file.removesuffix(".schema.yaml") if file else name
        schema = _subschema(name, pointer)
    return schema, name


def _set_defaults(instance, schema: dict, name: str) -> None:
    """Fill the defaults of ``properties``, recursively through objects, arrays and ``$ref``s."""
    schema, name = _resolve(schema, name)
    if isinstance(instance, list) and isinstance(schema.get("items"), dict):
        for item in instance:
            _set_defaults(item, schema["items"], name)
    if not isinstance(instance, dict):
        return
    for key, sub in schema.get("properties", {}).items():
        if key not in instance and "default" in sub:
            instance[key] = copy.deepcopy(sub["default"])
        if key in instance:
            _set_defaults(instance[key], sub, name)


def validate(instance, name: str, pointer: str = "", *, source, prefix=(), defaults=False):
    """Validate ``instance`` against the schema ``name`` at JSON ``pointer``.

    Parameters
    ----------
    instance : object
        The parsed YAML (not modified).
    name, pointer : str
        Schema file stem and JSON pointer into it (``"/$defs/protocol"``; "" is the root).
    source : str or Path
        File the instance came from, for the messages.
    prefix : sequence, optional
        Key path of ``instance`` inside ``source`` (messages give the full path).
    defaults : bool, optional
        Fill the schema's defaults into the returned copy.

    Returns
    -------
    object
        A deep copy of ``instance`` (with the defaults when asked).

    Raises
    ------
    InputError
        Naming ``source``, the key path and the problem (the most relevant error).
    """
    validator = _validator(name, pointer)
    errors = list(validator.iter_errors(instance))
    if errors:
        error = _most_relevant(errors)
        path, problem = _problem(error)
        raise InputError(source, problem, format_path([*prefix, *path]) or None)
    bad = _non_finite(instance)
    if bad is not None:
        raise InputError(source, "expected a finite number", format_path([*prefix, *bad]))
    out = copy.deepcopy(instance)
    if defaults:
        _set_defaults(out, _subschema(name, pointer), name)
    return out


def load_yaml(path, name: str, pointer: str = "", *, defaults=False):
    """Read the YAML file ``path`` and validate it (see :func:`validate`).

    Parameters
    ----------
    path : str or Path
        The file.
    name, pointer : str
        Schema file stem and JSON pointer into it.
    defaults : bool, optional
        Fill the schema's defaults.

    Returns
    -------
    object
        The validated content.
    """
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise InputError(path, f"cannot read YAML: {exc}") from None
    return validate(raw, name, pointer, source=path, defaults=defaults)


def defaults(name: str, pointer: str = "") -> dict:
    """The defaults of the ``properties`` of the schema at ``pointer`` (one level)."""
    node = _subschema(name, pointer)
    return {k: copy.deepcopy(v["default"]) for k, v in node["properties"].items() if "default" in v}


def filled_defaults(name: str, pointer: str = "") -> dict:
    """Every default of the schema at ``pointer``, filled into an empty object at every
    depth (nothing is validated: a required key without a default stays absent)."""
    instance: dict = {}
    _set_defaults(instance, _subschema(name, pointer), name)
    return instance


def schema_defaults(name: str, *pointers: str):
    """Class decorator (apply under ``@dataclass``): every annotated field takes its default
    from the ``properties`` of the schema ``name`` at ``pointers``; a field without one is an
    error at import, so the schema stays the complete, single list of defaults."""

    def decorate(cls):
        values = {}
        for pointer in pointers or ("",):
            values.update(defaults(name, pointer))
        for field in cls.__annotations__:
            if field not in values:
                raise TypeError(f"{cls.__name__}.{field}: no default in {name}.schema.yaml")
            setattr(cls, field, values[field])
        return cls

    return decorate
