"""Read a configuration file: YAML, read the way its author wrote it.

PyYAML implements YAML 1.1, where several plain scalars mean something other than what most authors
mean, and other than what YAML 1.2 (the version current tools read) makes of them: ``on`` and ``no``
are booleans, ``012`` is the octal number 10, ``1:30`` is 90, ``1_000`` is 1000, ``2026-12-22`` is a
date, and ``1e-3`` (no dot) is the text "1e-3". A configuration read one way by one tool and another
way by the next is a silent error, so this loader reads the YAML 1.2 float forms as numbers and
refuses every plain scalar on which the two versions disagree, saying how to write what was meant.
A key given twice in one mapping is an error (YAML leaves the last value, silently), and a file
that is not UTF-8 is named with the offset of its first bad byte.

Every entry point reads a configuration through :func:`load_yaml`: ``netfem ... --config`` and the
Snakemake workflow alike (``netfem.study.config.workflow_config``).
"""

from __future__ import annotations

import re
from pathlib import Path

import yaml

__all__ = ["load_yaml", "YAML12_FLOAT"]

# YAML 1.2 core schema: a float needs no dot ("1e-3", "2E5"); PyYAML's 1.1 resolver reads these as text.
YAML12_FLOAT = re.compile(r"^[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?$")

_BOOL_12 = {"true", "True", "TRUE", "false", "False", "FALSE"}
_INT_12 = re.compile(r"^[-+]?(?:0|[1-9][0-9]*)$|^0x[0-9a-fA-F]+$")


def _config_error(message: str) -> Exception:
    from netfem.study.config import ConfigError  # the one error type of a bad configuration

    return ConfigError(message)


def _where(node) -> str:
    return f"line {node.start_mark.line + 1}"


def _refuse(node, meaning: str, advice: str):
    raise _config_error(f"{_where(node)}: '{node.value}' is read by YAML 1.1 as {meaning}, and as something "
                        f"else by YAML 1.2; {advice}")


class _ConfigLoader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 floats, unique keys, and a refusal of the scalars 1.1 and 1.2 read apart."""


# Appended after PyYAML's own resolvers, so "10" stays an int and only the dot-less floats reach this one.
for _first in "-+.0123456789":
    _ConfigLoader.add_implicit_resolver("tag:yaml.org,2002:float", YAML12_FLOAT, [_first])


def _construct_bool(loader, node):
    if node.value not in _BOOL_12:
        _refuse(node, f"the boolean {loader.bool_values[node.value.lower()]}",
                "write true or false for a flag, or quote the text ('" + node.value + "') for a name")
    return yaml.SafeLoader.construct_yaml_bool(loader, node)


def _refuse_yaml11_number(node):
    """The number forms of YAML 1.1 alone, ints and floats alike: digit separators and base 60."""
    if "_" in node.value:
        _refuse(node, "a number with digit separators", "write it without underscores")
    if ":" in node.value:
        _refuse(node, "a base-60 number", "quote it if it is text")


def _construct_int(loader, node):
    value = node.value
    _refuse_yaml11_number(node)
    if value.lstrip("+-").startswith("0b"):
        _refuse(node, "a binary number", "write it in decimal")
    if not _INT_12.match(value):  # a leading zero: octal in 1.1, decimal in 1.2
        _refuse(node, f"the octal number {yaml.SafeLoader.construct_yaml_int(loader, node)}",
                "write it without the leading zero")
    return yaml.SafeLoader.construct_yaml_int(loader, node)


def _construct_float(loader, node):
    _refuse_yaml11_number(node)
    return yaml.SafeLoader.construct_yaml_float(loader, node)


def _construct_timestamp(loader, node):
    _refuse(node, "a date", "quote it ('" + node.value + "') if it is text")


def _construct_unique_mapping(loader, node, deep=False):
    """A mapping in which a key given twice is an error naming both lines (merged keys, ``<<: *x``,
    may be overridden: that is what a merge is for)."""
    seen: dict = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise _config_error(f"duplicate key '{key}' (lines {seen[key] + 1} and {key_node.start_mark.line + 1})"
                                "; a second value would silently replace the first")
        seen[key] = key_node.start_mark.line
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_ConfigLoader.add_constructor("tag:yaml.org,2002:bool", _construct_bool)
_ConfigLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)
_ConfigLoader.add_constructor("tag:yaml.org,2002:float", _construct_float)
_ConfigLoader.add_constructor("tag:yaml.org,2002:timestamp", _construct_timestamp)
_ConfigLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_unique_mapping)


def _decoded(path: Path, data: bytes) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data[:err.start].count(b"\n") + 1
        raise _config_error(f"{path}: not UTF-8 text: byte 0x{data[err.start]:02x} at offset {err.start} "
                            f"(line {line}); save the file as UTF-8") from None


def _one_line(err: yaml.YAMLError) -> str:
    """A YAML error on one line, with the lines it names (PyYAML's text spans several and names no file)."""
    if not isinstance(err, yaml.MarkedYAMLError):
        return " ".join(str(err).split())
    parts = []
    if err.problem_mark is not None:
        parts.append(f"line {err.problem_mark.line + 1}, column {err.problem_mark.column + 1}:")
    parts.append(str(err.problem or err.context or "").strip())
    if err.context and err.problem:
        where = f", line {err.context_mark.line + 1}" if err.context_mark is not None else ""
        parts.append(f"({err.context}{where})")
    return " ".join(parts)


def load_yaml(path: str | Path):
    """The YAML document in ``path``, read as above.

    Raises
    ------
    ConfigError
        naming the file (and the line, or the byte offset) for invalid YAML, a key given twice, a scalar
        YAML 1.1 and 1.2 read apart, or text that is not UTF-8.
    """
    path = Path(path)
    text = _decoded(path, path.read_bytes())
    from netfem.study.config import ConfigError

    try:
        return yaml.load(text, Loader=_ConfigLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not valid YAML: {_one_line(err)}") from None
    except ConfigError as err:
        raise ConfigError(f"{path}: {err}") from None
