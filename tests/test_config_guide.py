"""docs/configuration.md is the guide rendered from the schemas (smpvisco.core.config_guide):
the committed file equals a fresh rendering, every key has a description, and the renderer
lists what a small schema of known content holds."""

from __future__ import annotations

from pathlib import Path

import pytest

from smpvisco.core import config_guide, schema
from smpvisco.core.errors import InputError

REPO = Path(__file__).resolve().parents[1]
GUIDE = REPO / "docs/configuration.md"


def test_committed_guide_is_the_rendered_one():
    rendered = config_guide.render_guide(*config_guide.load_schemas(REPO))
    assert GUIDE.read_text() == rendered, "docs/configuration.md is stale: run `make docs`"


def test_every_key_has_a_description():
    missing = config_guide.missing_descriptions(*config_guide.load_schemas(REPO))
    assert not missing, f"schema keys without a description: {missing}"


def test_every_top_level_key_has_a_section():
    config_schema, _ = config_guide.load_schemas(REPO)
    text = GUIDE.read_text()
    for key in config_schema["properties"]:
        assert f"\n## `{key}`\n" in text


# A config schema referring to a second file: nested mappings, a required key, a free-name
# mapping, a list of discriminated kinds and a $ref whose own description and default win.
OTHER = {
    "$defs": {
        "step": {
            "type": "object",
            "discriminator": {"propertyName": "kind"},
            "oneOf": [
                {"$ref": "#/$defs/wait"},
                {
                    "type": "object",
                    "description": "a ramp",
                    "properties": {"kind": {"const": "ramp"}, "rate": {"type": "number"}},
                },
            ],
        },
        "wait": {
            "type": "object",
            "description": "a wait",
            "required": ["kind", "seconds"],
            "properties": {
                "kind": {"const": "wait"},
                "seconds": {"type": "number", "minimum": 0, "description": "how long (s)"},
            },
        },
        "speed": {"type": "number", "exclusiveMinimum": 0, "default": 1.0, "description": "x"},
    }
}
ROOT = {
    "description": "a toy",
    "required": ["a"],
    "properties": {
        "a": {
            "type": "object",
            "description": "section a",
            "properties": {
                "n": {"type": "integer", "minimum": 2, "default": 3, "description": "count"},
                "mode": {"enum": ["x", None], "description": "mode"},
                "speed": {"$ref": "other.schema.yaml#/$defs/speed", "default": 2.0},
            },
        },
        "names": {
            "type": "object",
            "description": "free names",
            "additionalProperties": {"type": "string"},
        },
        "steps": {
            "type": "array",
            "description": "the steps",
            "items": {"$ref": "other.schema.yaml#/$defs/step"},
        },
    },
}


def test_rows_of_a_small_schema():
    rows = {r[0]: r[1:] for r in config_guide.guide_rows(ROOT, {"other.schema.yaml": OTHER})}
    assert rows["a"] == ("mapping", "*required*", "section a")
    assert rows["a.n"] == ("integer (>= 2)", "`3`", "count")
    assert rows["a.mode"] == ('one of `"x"`, `null`', "*absent*", "mode")
    # the referring key's default wins over the referred schema's; its type and meaning stay
    assert rows["a.speed"] == ("number (> 0)", "`2.0`", "x")
    assert rows["names.<name>"] == ("string", "*absent*", None)
    assert rows["steps[kind=wait].seconds"] == ("number (>= 0)", "*required*", "how long (s)")
    assert rows["steps[kind=ramp]"][2] == "a ramp"
    assert "steps[kind=wait].kind" not in rows  # the kind is in the path
    assert config_guide.missing_descriptions(ROOT, {"other.schema.yaml": OTHER}) == [
        "names.<name>",
        "steps[kind=ramp].rate",
    ]


def test_markdown_cells_escape_pipes():
    text = config_guide.render_guide(
        {"properties": {"k": {"type": "number", "description": "|v - t| <= tol"}}}, {}
    )
    assert "| `k` | number | *absent* | \\|v - t\\| <= tol |" in text


def test_a_described_key_of_the_wrong_type_names_the_type():
    """Descriptions say what a key means, so a type error says what was expected instead."""
    section = {
        "protocol": {"initial_temperature_C": 1, "segments": [{"kind": "hold", "duration_s": 1}]},
        "stepping": {"grow": "fast"},
    }
    with pytest.raises(InputError, match=r"stepping\.grow: expected number, got 'fast'"):
        schema.validate(section, "membrane", "/$defs/membrane", source="m.yaml")
