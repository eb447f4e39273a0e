"""Small helpers shared by the sub-commands."""

from __future__ import annotations

import json
import sys

from netfem.study import layout


def print_json(obj) -> None:
    json.dump(obj, sys.stdout, indent=2, sort_keys=True)
    sys.stdout.write("\n")


def add_study_argument(parser) -> None:
    parser.add_argument("--study", default=layout.under(layout.DEFAULT_RESULTS, layout.study()),
                        help="study dataset from `netfem aggregate`")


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
