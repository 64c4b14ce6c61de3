#!/usr/bin/env python3
"""Generates ``src/neurosym/messages.py`` from the wire schemas in ``proto/schema/*.json``.

The Rust types in ``proto/src`` are the source of truth; ``proto/schema`` is generated from them
(``NEUROSYM_UPDATE_SCHEMA=1 cargo test -p neurosym-proto``), and this script turns the schemas into
Python dataclasses, so the Python messages follow the Rust ones. ``tests/test_schema.py`` runs it
in memory and fails when the committed module differs (run this script to update it).

Mapping (JSON Schema as schemars writes it → Python):

- an object with ``properties`` → a ``@dataclass``: required fields first (in ``required``
  order), then the optional ones (schema default, else ``None``);
- ``oneOf`` of string ``const``s → a ``str`` ``Enum``; ``oneOf`` of one-key objects (``Horizon``)
  → a dataclass with one optional field per variant, exactly one of them set;
- ``[T, "null"]`` and ``anyOf [T, null]`` → ``T | None``;
- an array whose innermost items are numbers → a ``numpy.ndarray`` (float64, or int64 for
  integers) with one axis per nesting level; other arrays → ``list``;
- a property with no type (a free-form manifest) → ``Any``;
- ``Warning`` is ``ForecastWarning`` (the builtin keeps its name).

Usage: ``python3 tools/gen_messages.py [--check]`` (from any directory).
"""

import argparse
import json
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
PACKAGE = HERE.parent
SCHEMA_DIR = PACKAGE.parent.parent / "proto" / "schema"
OUT = PACKAGE / "src" / "neurosym" / "messages.py"

# The wire messages in the order the module lists them (each a top-level schema file).
ROOTS = ["snapshot", "forecast", "error_reply", "observation", "qtc_labels", "model_list",
         "health", "stats"]

HEADER = '''"""The service's wire messages as typed dataclasses, generated from proto/schema/*.json.

Do not edit: run ``python3 clients/python/tools/gen_messages.py`` after the schemas change
(``tests/test_schema.py`` fails while this module and the schemas differ). Every message has
``to_json()`` (a dict ready for ``json.dumps``) and ``from_json(dict)``; numeric arrays decode
to ``numpy`` arrays (for example ``AgentForecast.samples``: K × horizon × 2). The module is
long (one dataclass per message of every schema) and repetitive by design: it is generated, and
never edited by hand.
"""

# fmt: off
# ruff: noqa: E501 (schema defaults and descriptions are kept whole)
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._wire import Spec, WireEnum, WireMessage


'''


def load_schemas(schema_dir):
    """{root name: schema} and the merged $defs (a def shared by two files must be equal)."""
    roots, defs = {}, {}
    for name in ROOTS:
        schema = json.loads((schema_dir / f"{name}.json").read_text())
        for key, body in schema.get("$defs", {}).items():
            if key in defs and defs[key] != body:
                raise SystemExit(f"$defs/{key} differs between schema files")
            defs[key] = body
        roots[schema["title"]] = schema
    return roots, defs


# Schema names that would shadow a Python builtin.
RENAMES = {"Warning": "ForecastWarning"}


def ref_name(ref):
    name = ref.rsplit("/", 1)[-1]
    return RENAMES.get(name, name)


def nullable(prop):
    """(the non-null part of prop, whether null is allowed)."""
    for key in ("anyOf", "oneOf"):
        alts = prop.get(key)
        if alts and any(a.get("type") == "null" for a in alts):
            rest = [a for a in alts if a.get("type") != "null"]
            if len(rest) == 1:
                return dict(rest[0], description=prop.get("description")), True
    types = prop.get("type")
    if isinstance(types, list) and "null" in types:
        rest = [t for t in types if t != "null"]
        return dict(prop, type=rest[0] if len(rest) == 1 else rest), True
    return prop, False


def numeric_shape(prop):
    """(shape, leaf type) when prop is arrays nested around numbers, else None. The shape has one
    entry per axis: the fixed length (``minItems == maxItems``), else ``None``."""
    shape = []
    while prop.get("type") == "array":
        fixed = prop.get("minItems")
        shape.append(fixed if fixed is not None and fixed == prop.get("maxItems") else None)
        items = prop.get("items", {})
        if "prefixItems" in items:
            leaves = {i.get("type") for i in items["prefixItems"]}
            if not leaves <= {"number", "integer"}:
                return None
            n = len(items["prefixItems"])
            shape.append(n)
            return tuple(shape), "integer" if leaves == {"integer"} else "number"
        prop = items
    if shape and prop.get("type") in ("number", "integer"):
        return tuple(shape), prop["type"]
    return None


def spec_of(prop):
    """(python annotation, Spec expression) of a property schema."""
    inner, is_null = nullable(prop)
    ann, spec = plain_spec(inner)
    if is_null:
        return f"{ann} | None", f"Spec.optional({spec})"
    return ann, spec


def plain_spec(prop):
    if "$ref" in prop:
        name = ref_name(prop["$ref"])
        return name, f"Spec.ref(lambda: {name})"
    numeric = numeric_shape(prop)
    if numeric:
        shape, leaf = numeric
        dtype = "np.int64" if leaf == "integer" else "np.float64"
        return "np.ndarray", f"Spec.array({shape!r}, {dtype})"
    kind = prop.get("type")
    if kind == "array":
        ann, spec = spec_of(prop.get("items", {}))
        return f"list[{ann}]", f"Spec.list({spec})"
    simple = {"string": ("str", "Spec.STR"), "number": ("float", "Spec.FLOAT"),
              "integer": ("int", "Spec.INT"), "boolean": ("bool", "Spec.BOOL")}
    if kind in simple:
        return simple[kind]
    if kind is None:
        return "Any", "Spec.ANY"
    raise SystemExit(f"unsupported schema: {prop}")


def default_expr(prop, ann):
    """The dataclass default of an optional field."""
    if "default" not in prop or prop["default"] is None:
        return "None"
    value = prop["default"]
    if "$ref" in prop and isinstance(value, str):
        return f"{ref_name(prop['$ref'])}({value!r})"
    if isinstance(value, list):
        if value:
            raise SystemExit(f"non-empty list default {value}")
        if ann == "np.ndarray":
            raise SystemExit("array default")
        return "field(default_factory=list)"
    if isinstance(value, dict):
        name = ref_name(prop["$ref"])
        return f"field(default_factory=lambda: {name}.from_json({value!r}))"
    return repr(value)


def docstring(text, indent):
    text = (text or "").strip().replace('"""', "'''")
    pad = " " * indent
    lines = text.splitlines() or [""]
    if len(lines) == 1:
        return f'{pad}"""{lines[0]}"""\n'
    body = "\n".join((pad + line) if line else "" for line in lines[1:])
    return f'{pad}"""{lines[0]}\n{body}\n{pad}"""\n'


def gen_enum(name, schema):
    """A ``WireEnum`` (its ``from_json`` is the runtime's, shared by every enum)."""
    out = [f"class {name}(WireEnum):\n", docstring(schema.get("description"), 4)]
    for alt in schema["oneOf"]:
        out.append(f"    {alt['const'].upper()} = {alt['const']!r}\n")
        out.append(docstring(alt.get("description"), 4))
    out.append("\n\n")
    return "".join(out)


def gen_variants(name, schema):
    """A oneOf of one-key objects: one optional field per variant, exactly one set."""
    out = ["@dataclass\n", f"class {name}(WireMessage):\n"]
    doc = schema.get("description", "")
    doc += "\n\nExactly one field is set."
    out.append(docstring(doc, 4))
    specs = []
    for alt in schema["oneOf"]:
        (key, prop), = alt["properties"].items()
        ann, spec = spec_of(prop)
        out.append(f"    {key}: {ann} | None = None\n")
        out.append(docstring(alt.get("description"), 4))
        specs.append(f"        {key!r}: {spec},\n")
    out.append("\n    __wire__ = {\n" + "".join(specs) + "    }\n")
    out.append("    __one_of__ = True\n\n\n")
    return "".join(out)


def gen_object(name, schema):
    props = schema.get("properties", {})
    required = schema.get("required", [])
    order = required + [k for k in props if k not in required]
    has_array = any(spec_of(p)[0].startswith("np.ndarray") for p in props.values())
    # numpy arrays have no single truth value, so such messages compare by identity
    deco = "@dataclass(eq=False)\n" if has_array else "@dataclass\n"
    out = [deco, f"class {name}(WireMessage):\n", docstring(schema.get("description"), 4)]
    specs = []
    for key in order:
        prop = props[key]
        ann, spec = spec_of(prop)
        if key in required:
            out.append(f"    {key}: {ann}\n")
        else:
            if "default" not in prop or prop["default"] is None:
                ann = ann if ann.endswith("| None") or ann == "Any" else f"{ann} | None"
            out.append(f"    {key}: {ann} = {default_expr(prop, ann)}\n")
        out.append(docstring(prop.get("description"), 4))
        specs.append(f"        {key!r}: {spec},\n")
    out.append("\n    __wire__ = {\n" + "".join(specs) + "    }\n\n\n")
    return "".join(out)


def is_enum(schema):
    alts = schema.get("oneOf")
    return bool(alts) and all("const" in a for a in alts)


def gen_class(name, schema):
    alts = schema.get("oneOf")
    if is_enum(schema):
        return gen_enum(name, schema)
    if alts and all(a.get("type") == "object" for a in alts):
        return gen_variants(name, schema)
    return gen_object(name, schema)


def generate(schema_dir=SCHEMA_DIR):
    roots, defs = load_schemas(schema_dir)
    parts = [HEADER]
    # enums first: field defaults name their members
    names = sorted(defs, key=lambda n: (not is_enum(defs[n]), n))
    for name in names:
        parts.append(gen_class(RENAMES.get(name, name), defs[name]))
    for title, schema in roots.items():
        parts.append(gen_class(title, schema))
    exported = sorted([RENAMES.get(n, n) for n in names] + list(roots))
    parts.append("__all__ = [\n" + "".join(f"    {n!r},\n" for n in exported) + "]\n")
    return "".join(parts).rstrip() + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="exit 1 when the module is out of date")
    p.add_argument("--schema-dir", type=pathlib.Path, default=SCHEMA_DIR)
    args = p.parse_args(argv)
    text = generate(args.schema_dir)
    if args.check:
        if OUT.read_text() != text:
            print(f"{OUT} is out of date: run {pathlib.Path(__file__).name}", file=sys.stderr)
            return 1
        return 0
    OUT.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
