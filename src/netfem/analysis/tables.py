"""CSV and Markdown tables of statistics results.

A *row* is a mapping ``{column: value}`` or any object with ``as_dict()``
(the result dataclasses of ``netfem.analysis.statistics``).  Callers label a
result by merging it into a dict, e.g.
``{"matrix": "network", "quantity": "nu*", "comparison": "15% vs 0%", **r.as_dict()}``.

* CSV (``write_table_csv``) keeps every column at full precision
  (``repr(float)`` round-trips exactly) for machines.
* Markdown (``markdown_table``) is for people: each ``mean*`` with its
  ``half_width*`` becomes "m ± hw", ``diff`` with ``ci_low``/``ci_high``
  becomes "d [lo, hi]", ``effect_size`` with ``effect_ci_low``/``_high``
  likewise (beside ``effect_measure``, which names it), ``p_value`` carries a
  "*" when significant, and bookkeeping columns are hidden.

Files are written through ``netfem.io.atomic_path``.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from netfem.io import atomic_path

__all__ = ["rows_as_dicts", "write_table_csv", "markdown_table", "write_table_markdown"]

# Hidden from the Markdown table by default (still in the CSV).
_HIDDEN = frozenset({
    "lo", "hi", "sd", "se", "level", "equal_var", "significant", "n_comparisons",
    "ms_between", "ss_between", "ss_within", "k", "n_total",
    "paired", "sd_diff", "n_pairs", "n_blocks",
    "ms_treatment", "ms_block", "ms_error", "ss_treatment", "ss_block", "ss_error",
})
_DIFF = ("diff", "ci_low", "ci_high")
_EFFECT = ("effect_measure", "effect_size", "effect_ci_low", "effect_ci_high")
_MEAN_SUFFIXES = ("", "_a", "_b")


def rows_as_dicts(rows: Iterable[Any]) -> list[dict[str, Any]]:
    """Normalise rows (mappings or objects with ``as_dict()``) to plain dicts."""
    out = []
    for i, r in enumerate(rows):
        if isinstance(r, Mapping):
            out.append(dict(r))
        elif hasattr(r, "as_dict"):
            out.append(dict(r.as_dict()))
        else:
            raise ValueError(f"rows[{i}] is neither a mapping nor has as_dict(): {type(r).__name__}")
    return out


def _columns(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Union of the rows' keys in order of first appearance."""
    cols: dict[str, None] = {}
    for r in rows:
        for k in r:
            cols.setdefault(str(k), None)
    return list(cols)


def _csv_cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)  # shortest string that round-trips
    if hasattr(v, "item") and callable(v.item):  # numpy scalar
        return _csv_cell(v.item())
    return str(v)


def write_table_csv(rows: Iterable[Any], path: str | os.PathLike) -> None:
    """Write ``rows`` to ``path`` as CSV (header = union of keys), atomically.

    Missing values are empty cells; floats are written with ``repr`` (exact
    round trip), booleans as ``true``/``false``.
    """
    rows = rows_as_dicts(rows)
    cols = _columns(rows)
    with atomic_path(path, suffix=".csv") as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(cols)
            for r in rows:
                w.writerow([_csv_cell(r.get(c)) for c in cols])


def _num(v: Any, digits: int) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if hasattr(v, "item") and callable(v.item):
        v = v.item()
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "n/a"
        return f"{v:.{digits}g}"
    return str(v).replace("|", "\\|")


def _with_ci(r: Mapping[str, Any], key: str, partners: Sequence[str], digits: int, fmt: str) -> str:
    """``r[key]`` merged with its interval columns by ``fmt``; the value alone where the row has no
    interval (an untestable comparison), "" where it has no value."""
    if r.get(key) is None:
        return ""
    if any(r.get(p) is None for p in partners):
        return _num(r[key], digits)
    return fmt.format(_num(r[key], digits), *(_num(r[p], digits) for p in partners))


def _is_sig(r: Mapping[str, Any], alpha: float) -> bool:
    if "significant" in r and r["significant"] is not None:
        return bool(r["significant"])
    p = r.get("p_value")
    lvl = r.get("level")
    a = 1.0 - float(lvl) if lvl is not None else alpha
    return p is not None and not math.isnan(float(p)) and float(p) < a


def markdown_table(
    rows: Iterable[Any],
    columns: Sequence[str] | None = None,
    digits: int = 4,
    alpha: float = 0.05,
) -> str:
    """A GitHub-flavoured Markdown table of ``rows`` for people to read.

    ``columns`` selects raw keys (default: all but bookkeeping ones); among the
    selected keys ``mean{s}`` + ``half_width{s}`` (s in "", "_a", "_b") merge
    into "mean{s} ± CI", ``diff`` + ``ci_low`` + ``ci_high`` into
    "diff [CI]", ``effect_size`` + ``effect_ci_low`` + ``effect_ci_high`` into
    "effect [CI]", and ``p_value`` gets " *" when the row is significant (its
    ``significant`` flag, else p < 1 − its ``level``, else p < ``alpha``).
    Numbers show ``digits`` significant digits (p-values 3); NaN shows "n/a".
    """
    rows = rows_as_dicts(rows)
    if not rows:
        raise ValueError("rows is empty: nothing to tabulate")
    if columns is not None:
        keys = list(columns)
    else:
        # labels first, then means, the difference, the effect size, and the test (stable order within each)
        def rank(c: str) -> int:
            if c in _DIFF:
                return 2
            if c in _EFFECT:
                return 3
            if all(isinstance(r.get(c), str) for r in rows if r.get(c) is not None):
                return 0
            if c.startswith(("mean", "half_width")):
                return 1
            return 4
        keys = sorted((c for c in _columns(rows) if c not in _HIDDEN), key=rank)
    all_keys = set(_columns(rows))
    level = next((r["level"] for r in rows if r.get("level") is not None), None)
    ci_name = f"{round(100 * float(level))}% CI" if level is not None else "CI"

    # display columns: (header, function row -> str)
    display: list[tuple[str, Any]] = []
    consumed: set[str] = set()
    for k in keys:
        if k in consumed:
            continue
        suffix = next((s for s in _MEAN_SUFFIXES if k == f"mean{s}"), None)
        if suffix is not None and f"half_width{suffix}" in all_keys:
            hw = f"half_width{suffix}"
            consumed.update({k, hw})
            display.append((f"{k} ± {ci_name}", lambda r, k=k, hw=hw: _with_ci(r, k, (hw,), digits, "{} ± {}")))
        elif k == "diff" and {"ci_low", "ci_high"} <= all_keys:
            consumed.update({"diff", "ci_low", "ci_high"})
            display.append((f"diff [{ci_name}]",
                            lambda r: _with_ci(r, "diff", ("ci_low", "ci_high"), digits, "{} [{}, {}]")))
        elif k == "effect_size" and {"effect_ci_low", "effect_ci_high"} <= all_keys:
            consumed.update({"effect_size", "effect_ci_low", "effect_ci_high"})
            display.append((f"effect [{ci_name}]",
                            lambda r: _with_ci(r, "effect_size", ("effect_ci_low", "effect_ci_high"), 3,
                                               "{} [{}, {}]")))
        elif k == "p_value":
            consumed.add(k)
            display.append((
                "p",
                lambda r: "" if r.get("p_value") is None else
                _num(r["p_value"], 3) + (" *" if _is_sig(r, alpha) else ""),
            ))
        elif k == "p_unadjusted":
            consumed.add(k)
            display.append(("p (unadjusted)", lambda r: _num(r.get("p_unadjusted"), 3)))
        elif k == "p_sphericity":
            consumed.add(k)
            display.append(("p (sphericity assumed)", lambda r: _num(r.get("p_sphericity"), 3)))
        else:
            consumed.add(k)
            display.append((k, lambda r, k=k: _num(r.get(k), digits)))

    header = "| " + " | ".join(h.replace("|", "\\|") for h, _ in display) + " |"
    sep = "|" + "|".join("---" for _ in display) + "|"
    body = ["| " + " | ".join(f(r) for _, f in display) + " |" for r in rows]
    return "\n".join([header, sep, *body]) + "\n"


def write_table_markdown(
    rows: Iterable[Any],
    path: str | os.PathLike,
    title: str | None = None,
    caption: str | None = None,
    **kwargs: Any,
) -> None:
    """Write ``markdown_table(rows, **kwargs)`` to ``path`` atomically.

    An optional ``# title`` and caption paragraph precede the table; a legend
    of the significance star follows it.
    """
    rows = rows_as_dicts(rows)
    level = next((r["level"] for r in rows if r.get("level") is not None), None)
    alpha = 1.0 - float(level) if level is not None else float(kwargs.get("alpha", 0.05))
    parts = []
    if title:
        parts.append(f"# {title}\n")
    if caption:
        parts.append(f"{caption}\n")
    parts.append(markdown_table(rows, **kwargs))
    parts.append(f"\\* p < {alpha:.3g} (two-tailed); p of a pairwise comparison after an ANOVA "
                 "is Bonferroni-adjusted.\n")
    with atomic_path(path, suffix=".md") as tmp:
        tmp.write_text("\n".join(parts), encoding="utf-8")
