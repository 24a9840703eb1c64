"""The configuration guide (docs/configuration.md), rendered from the schemas.

``render_guide`` walks ``workflow/schemas/config.schema.yaml`` key by key, follows its
``$ref``s into the package's schemas (protocol, step control, membrane) and writes one
table row per key: dotted path, type with bounds, default and the key's ``description``.
A mapping of free names (protocol families, mesh names) appears as ``<name>``, the items
of a list as ``[]`` and each kind of a discriminated list item as ``[kind=...]``.
``missing_descriptions`` lists the rows without a meaning, so that a test can demand one
for every key. ``python -m smpvisco.core.config_guide OUT`` writes the guide.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import yaml

from smpvisco.core.schema import SCHEMA_DIR

CONFIG_SCHEMA = Path("workflow/schemas/config.schema.yaml")
HEADER = (
    "# Configuration keys\n\n"
    "<!-- Generated from the schemas by `make docs` (python -m smpvisco.core.config_guide);"
    " edit the schemas' descriptions, not this file. -->\n\n"
    "Every key a config may set, as `dotted.path`, with its type, its default and what it "
    "means. A config with `base: null` stands on these defaults; `config.yaml` (the "
    "paper's reproduction) sets the paper's values over them, and a config given with "
    "`--configfile` is merged over `config.yaml` unless it says `base: null`. `<name>` "
    "stands for a name of your choice, `[]` for the items of a list, `[kind=...]` for one "
    "kind of list item. *required*: no default, the key must be given; *absent*: no "
    "default, the key is simply not set.\n"
)
_TYPE_NAMES = {"object": "mapping", "array": "list", "null": "null"}
_BOUNDS = (
    ("minimum", ">="),
    ("exclusiveMinimum", ">"),
    ("maximum", "<="),
    ("exclusiveMaximum", "<"),
)


def _resolve(node: dict, file: str, schemas: dict[str, dict]) -> tuple[dict, str]:
    """``node`` with its ``$ref`` (and the target's) followed; the node's own keys win.
    ``file`` is the schema file ``node`` lives in, ``schemas`` the files by name."""
    layers = []
    while "$ref" in node:
        layers.append(node)
        target, _, pointer = node["$ref"].partition("#")
        if target:
            file = Path(target).name
        node = schemas[file]
        for part in [p for p in pointer.split("/") if p]:
            node = node[part]
    merged = dict(node)
    for layer in reversed(layers):
        merged.update({k: v for k, v in layer.items() if k != "$ref"})
    return merged, file


def _type(node: dict, file: str, schemas: dict[str, dict]) -> str:
    node, file = _resolve(node, file, schemas)
    if "const" in node:
        return f"`{json.dumps(node['const'])}`"
    if "enum" in node:
        return "one of " + ", ".join(f"`{json.dumps(v)}`" for v in node["enum"])
    for combine in ("oneOf", "anyOf"):
        if combine in node and "discriminator" not in node:
            return " or ".join(_type(sub, file, schemas) for sub in node[combine])
    if "allOf" in node and "type" not in node:
        inner = _type(node["allOf"][0], file, schemas)
        return inner + _bounds(node)
    kinds = node.get("type", "object" if "properties" in node or "oneOf" in node else "any")
    if "title" in node and kinds != "object":
        return node["title"]  # a named scalar form ("{parameter}" placeholder)
    kinds = kinds if isinstance(kinds, list) else [kinds]
    words = []
    for kind in kinds:
        if kind == "array" and isinstance(node.get("items"), dict):
            words.append("list of " + _type(node["items"], file, schemas))
        elif kind == "string" and "pattern" in node:
            words.append(f"string matching `{node['pattern']}`")
        else:
            words.append(_TYPE_NAMES.get(kind, kind))
    return " or ".join(words) + _bounds(node)


def _bounds(node: dict) -> str:
    parts = [f"{sign} {node[key]}" for key, sign in _BOUNDS if key in node]
    if "minItems" in node and node.get("minItems") == node.get("maxItems"):
        parts.append(f"{node['minItems']} items")
    else:
        parts += [f"{node[key]}+ items" for key in ("minItems",) if key in node]
        parts += [f"at most {node[key]} items" for key in ("maxItems",) if key in node]
    if "minLength" in node:
        parts.append("not empty" if node["minLength"] == 1 else f"{node['minLength']}+ chars")
    return f" ({', '.join(parts)})" if parts else ""


def _default(node: dict, required: bool) -> str:
    if "default" in node:
        return f"`{json.dumps(node['default'], ensure_ascii=False)}`"
    return "*required*" if required else "*absent*"


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _rows(node, path, file, schemas, required=False):
    """(path, type, default, description) of ``node`` and everything below it."""
    own, file = _resolve(node, file, schemas)
    rows = [(path, _type(node, file, schemas), _default(own, required), own.get("description"))]
    return rows + _children(own, path, file, schemas)


def _children(node, path, file, schemas):
    rows = []
    needed = set(node.get("required", ()))
    for key, sub in node.get("properties", {}).items():
        rows += _rows(sub, f"{path}.{key}" if path else key, file, schemas, key in needed)
    extra = node.get("additionalProperties")
    if isinstance(extra, dict):
        rows += _rows(extra, f"{path}.<name>" if path else "<name>", file, schemas)
    items = node.get("items")
    if isinstance(items, dict):
        resolved, items_file = _resolve(items, file, schemas)
        if "discriminator" in resolved:
            rows += _branches(resolved, f"{path}[]", items_file, schemas)
        elif resolved.get("properties") or isinstance(resolved.get("additionalProperties"), dict):
            rows += _children(resolved, f"{path}[]", items_file, schemas)
    return rows


def _branches(node, path, file, schemas):
    """One group of rows per kind of a discriminated ``oneOf`` (the discriminator key is in
    the path, not a row of its own)."""
    key = node["discriminator"]["propertyName"]
    rows = []
    for branch in node["oneOf"]:
        resolved, branch_file = _resolve(branch, file, schemas)
        kind = resolved["properties"][key]["const"]
        kind_path = f"{path[:-2]}[{key}={kind}]"
        rows.append((kind_path, "mapping", "—", resolved.get("description")))
        body = {**resolved, "properties": dict(resolved["properties"])}
        del body["properties"][key]
        rows += _children(body, kind_path, branch_file, schemas)
    return rows


def guide_rows(config_schema: dict, schemas: dict[str, dict]) -> list[tuple]:
    """Every key of ``config_schema`` as (dotted path, type, default, description);
    ``schemas`` holds the package's schema files it refers to, by file name."""
    files = {**schemas, CONFIG_SCHEMA.name: config_schema}
    return _children(config_schema, "", CONFIG_SCHEMA.name, files)


def missing_descriptions(config_schema: dict, schemas: dict[str, dict]) -> list[str]:
    """Dotted paths of the keys whose schema has no ``description``."""
    return [row[0] for row in guide_rows(config_schema, schemas) if not row[3]]


def render_guide(config_schema: dict, schemas: dict[str, dict]) -> str:
    """The markdown guide: one section per top-level key, one table row per key."""
    rows = guide_rows(config_schema, schemas)
    out = [HEADER, "\n" + _cell(config_schema.get("description", "")) + "\n"]
    for top in config_schema["properties"]:
        section = [r for r in rows if r[0] == top or r[0].startswith((f"{top}.", f"{top}["))]
        out.append(f"\n## `{top}`\n\n")
        out.append("| key | type | default | meaning |\n|---|---|---|---|\n")
        for path, kind, default, description in section:
            cells = (f"`{path}`", _cell(kind), _cell(default), _cell(description or ""))
            out.append("| " + " | ".join(cells) + " |\n")
    return "".join(out)


def load_schemas(root: Path) -> tuple[dict, dict[str, dict]]:
    """The workflow's config schema under ``root`` and the package's schemas by file name."""
    config_schema = yaml.safe_load((root / CONFIG_SCHEMA).read_text())
    schemas = {p.name: yaml.safe_load(p.read_text()) for p in sorted(SCHEMA_DIR.glob("*.yaml"))}
    return config_schema, schemas


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m smpvisco.core.config_guide")
    parser.add_argument("out", type=Path, help="markdown file to write (docs/configuration.md)")
    parser.add_argument("--root", type=Path, default=Path("."), help="the project folder")
    args = parser.parse_args(argv)
    args.out.write_text(render_guide(*load_schemas(args.root)))


if __name__ == "__main__":
    main()
