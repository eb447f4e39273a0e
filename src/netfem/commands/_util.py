"""Small helpers shared by the sub-commands."""

from __future__ import annotations

import json
import math
import sys

from netfem.study import layout


#: Key of a printed JSON object that lists, as dotted paths, the values that were NaN or infinite and are
#: printed as null: JSON has no such numbers (``Infinity`` and ``NaN`` are not JSON, and strict readers
#: refuse them), so the document stays valid and says where a number was not finite.
NON_FINITE_KEY = "non_finite_as_null"


def finite_json(obj, path: str = "") -> tuple[object, list[str]]:
    """(``obj`` with every NaN or infinite float replaced by None, the dotted paths of those values)."""
    if isinstance(obj, float):  # numpy's float64 too
        return (obj, []) if math.isfinite(obj) else (None, [path or "<value>"])
    if isinstance(obj, dict):
        pairs = [(k, finite_json(v, f"{path}.{k}" if path else str(k))) for k, v in obj.items()]
        return {k: v for k, (v, _) in pairs}, [p for _, (_, found) in pairs for p in found]
    if isinstance(obj, (list, tuple)):
        items = [finite_json(v, f"{path}.{i}" if path else str(i)) for i, v in enumerate(obj)]
        return [v for v, _ in items], [p for _, found in items for p in found]
    return obj, []


def print_json(obj) -> None:
    """Print ``obj`` as strict JSON: a NaN or an infinity is printed as null and, in an object, its path
    listed under ``NON_FINITE_KEY`` (``json.dumps`` alone would print ``NaN``/``Infinity``, not JSON)."""
    clean, found = finite_json(obj)
    if found and isinstance(clean, dict):
        clean[NON_FINITE_KEY] = found
    json.dump(clean, sys.stdout, indent=2, sort_keys=True, allow_nan=False)
    sys.stdout.write("\n")


def check_range(value, name: str, high: float, bound: str, low: float = 0.0, low_inclusive: bool = False,
                unit: str = "") -> float:
    """``value`` when it is a finite number in (``low``, ``high``] (``[low, high]`` with ``low_inclusive``),
    else ValueError naming the argument ``name``, the interval (in ``unit``) and the constant ``bound`` of
    netfem.limits that gives ``high`` (whose comment says why). A NaN fails every comparison: refused."""
    above = value >= low if low_inclusive else value > low
    if not (above and value <= high):
        interval = f"{'[' if low_inclusive else '('}{low:g}, {high:g}]{' ' + unit if unit else ''}"
        raise ValueError(f"{name} must be in {interval} (netfem.limits.{bound}), got {value!r}")
    return value


def add_study_argument(parser) -> None:
    parser.add_argument("--study", default=layout.under(layout.DEFAULT_RESULTS, layout.study()),
                        help="study dataset from `netfem aggregate`")


def add_results_argument(parser) -> None:
    parser.add_argument("--results", default=None,
                        help="results directory holding the run files (a contraction study's measures read them); "
                             "default: the study dataset's directory")


def results_of(args):
    """The results directory of ``add_results_argument``: given, else the directory of ``--study``."""
    from pathlib import Path

    return Path(args.results) if args.results is not None else Path(args.study).parent


def load_study(path):
    """The study dataset in memory; FileNotFoundError (a clean CLI error) naming a missing file."""
    from pathlib import Path

    import xarray as xr

    from netfem.io import note_input

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"study dataset not found: {path}")
    note_input(path, "study dataset")
    try:
        with xr.open_dataset(path) as ds:
            ds.load()
    except Exception as err:  # netCDF4/HDF5 raise OSError, RuntimeError, KeyError, ... on a truncated file
        detail = (str(err).splitlines() or [""])[0]
        raise ValueError(f"{path}: not a readable study dataset, damaged or incomplete ({type(err).__name__}: "
                         f"{detail}); rebuild it with `snakemake -R aggregate` (or `netfem aggregate`)") from None
    from netfem.analysis.dataset import check_study_content

    check_study_content(ds, path)
    return ds
