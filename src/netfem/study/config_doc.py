"""The configuration reference (``config/README.md``), generated from the schema.

    python -m netfem.study.config_doc > config/README.md

``tests/test_config.py`` checks that the file in the repository equals what this writes, so every key
of ``config.schema.yaml`` is documented and nothing documented is gone from the schema.
"""

from __future__ import annotations

import json

from netfem.study.config import load_schema

HEADER = """# Configuration reference

Every key of a study configuration (`config/config.yaml`: the paper's study; `config/ci.yaml`: the
reduced one), generated from the schema `src/netfem/study/config.schema.yaml` (also
`workflow/schemas/config.schema.yaml`) by `python -m netfem.study.config_doc > config/README.md`;
a test keeps the two equal. Unknown keys are errors; defaults are filled in by the validation
(`netfem.study.config.validate_config`), which also checks what a schema cannot (a case naming a
missing mesh, a calibration strain that is not a load step, ...). `name.*` stands for any name
(a mesh, a case, a sweep).

`snakemake` and `netfem ... --config` read a configuration file the same way
(`netfem.study.config_yaml`): UTF-8 text (otherwise the first bad byte's offset is named), numbers as
YAML 1.2 reads them (`1e-3` is 0.001), a key given twice an error naming both lines, and a refusal of
every plain scalar that YAML 1.1 reads as something else than YAML 1.2: `on`/`off`/`yes`/`no` (quote
a name, write `true`/`false` for a flag), `012`, `1_000`, `1:30`, `0b101` and dates. Integers (seeds,
steps, sizes, divisions) must be written as integers: `20.0` is refused. Sweep values whose mesh names
coincide (fractions closer than 0.001) are refused, naming both.

"""


def _type(node: dict) -> str:
    if "enum" in node:
        return " \\| ".join(f"`{v}`" for v in node["enum"])
    t = node.get("type", "")
    if isinstance(t, list):
        t = " or ".join(t)
    if t == "array" and "items" in node:
        return f"list of {_type(node['items'])}"
    return t


def _range(node: dict) -> str:
    parts = []
    for key, sym in (("minimum", "≥"), ("exclusiveMinimum", ">"), ("maximum", "≤"), ("exclusiveMaximum", "<"),
                     ("minItems", "items ≥"), ("minLength", "length ≥"), ("minProperties", "entries ≥")):
        if key in node:
            parts.append(f"{sym} {node[key]}")
    if node.get("uniqueItems"):
        parts.append("unique")
    if "pattern" in node.get("propertyNames", {}):
        parts.append(f"names `{node['propertyNames']['pattern']}`")
    items = node.get("items", {})
    for key, sym in (("minimum", "≥"), ("exclusiveMinimum", ">"), ("maximum", "≤"), ("exclusiveMaximum", "<")):
        if key in items:
            parts.append(f"each {sym} {items[key]}")
    return ", ".join(parts)


def _rows(node: dict, path: str, required: set[str], out: list[tuple]) -> None:
    for name, child in node.get("properties", {}).items():
        key = f"{path}.{name}" if path else name
        default = json.dumps(child["default"], ensure_ascii=False) if "default" in child else ""
        desc = " ".join(str(child.get("description", "")).split()).replace("|", "\\|")
        out.append((key, _type(child), "yes" if name in required else "", default, _range(child), desc))
        _rows(child, key, set(child.get("required", [])), out)
    extra = node.get("additionalProperties")
    if isinstance(extra, dict):
        key = f"{path}.*"
        out.append((key, _type(extra), "", "", _range(extra), " ".join(str(extra.get("description", "")).split())))
        _rows(extra, key, set(extra.get("required", [])), out)


def config_reference() -> str:
    """The Markdown reference of every configuration key."""
    schema = load_schema()
    rows: list[tuple] = []
    _rows(schema, "", set(schema.get("required", [])), rows)
    lines = [HEADER.rstrip("\n"), "",
             "| key | type | required | default | range | meaning |", "|---|---|---|---|---|---|"]
    for key, typ, req, default, rng, desc in rows:
        lines.append(f"| `{key}` | {typ} | {req} | {f'`{default}`' if default else ''} | {rng} | {desc} |")
    lines += ["", BOUNDS_HEADER.rstrip("\n"), "", "| bound | value | why |", "|---|---|---|"]
    for name, value, reason in bound_reasons():
        reason = reason.replace("|", "\\|")
        lines.append(f"| `{name}` | {value} | {reason} |")
    return "\n".join(lines) + "\n"


BOUNDS_HEADER = """## Bounds

The upper bounds of the ranges above (and several lower ones) are the constants of `src/netfem/limits.py`,
which `netfem.study.config.load_schema` puts into the schema; the commands check the same constants on
their arguments (`netfem pool`, `mesh`, `rve`, `calibrate`) and `netfem run --spec` on a case spec
(`netfem.study.cases.check_spec`). A bound catches a typo or a value where the model means nothing; the
paper's values and `config/*.yaml` are well inside every one.
"""


def bound_reasons() -> list[tuple[str, str, str]]:
    """(name, value, reason) of every constant of ``netfem.limits``, the reason its ``#:`` comment."""
    import inspect
    import re

    from netfem import limits

    found, comment = [], []
    for line in inspect.getsource(limits).splitlines():
        if line.startswith("#:"):
            comment.append(line[2:].strip())
            continue
        match = re.match(r"([A-Z][A-Z0-9_]*) = ", line)
        if match and comment:
            found.append((match.group(1), repr(getattr(limits, match.group(1))), " ".join(comment)))
        comment = []
    return found


if __name__ == "__main__":
    print(config_reference(), end="")
