"""``netfem aggregate``: every run of a study → ``results/study.nc``."""

from __future__ import annotations

import json
import logging

from netfem.study import layout

# heavy modules (xarray, scipy, numba) are imported inside the commands: `netfem --help` stays light

log = logging.getLogger("netfem.aggregate")


def load_study_config(args) -> dict:
    """The validated config from ``--config FILE`` or ``--config-json TEXT`` (as Snakemake passes it)."""
    from netfem.study.config import load_config, validate_config

    if args.config_json is not None:
        try:
            return validate_config(json.loads(args.config_json))
        except json.JSONDecodeError as err:
            raise ValueError(f"--config-json is not valid JSON: {err}") from err
    return load_config(args.config)


def add_config_arguments(p) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("--config", default="config/config.yaml", help="study configuration (YAML)")
    g.add_argument("--config-json", default=None, help="validated configuration as JSON (used by the rules)")


def register(sub) -> None:
    p = sub.add_parser("aggregate", help="combine every run into one xarray dataset")
    add_config_arguments(p)
    p.add_argument("--results", default=None,
                   help=f"results directory holding {layout.RUNS}/ (default: the configuration's results_dir)")
    p.add_argument("--out", default=None, help=f"output netCDF file (default RESULTS/{layout.study()})")
    p.set_defaults(func=run)


def history_command(args, config: dict) -> str:
    """The command line for the dataset's ``history``: ``netfem aggregate`` with its arguments, the
    ``--config-json`` text replaced by its hash (the configuration itself is the ``config`` attribute)."""
    import shlex

    from netfem.provenance import config_sha256

    source = (["--config-json", f"<configuration, sha256 {config_sha256(config)}>"] if args.config_json is not None
              else ["--config", str(args.config)])
    return shlex.join(["netfem", "aggregate", *source, "--results", str(args.results), "--out", str(args.out)])


def run(args) -> int:
    from netfem.analysis.dataset import aggregate_runs, write_study
    from netfem.study.cases import requested_cases

    config = load_study_config(args)
    # the inputs and the output where the configuration's results_dir puts them, as `netfem run --config` does
    if args.results is None:
        args.results = config["results_dir"]
    if args.out is None:
        args.out = layout.under(args.results, layout.study())
    cases = requested_cases(config)
    ds = aggregate_runs(config, cases, args.results, command=history_command(args, config))
    write_study(ds, args.out)
    log.info("wrote %s: %d cases × %d seeds × %d steps", args.out, ds.sizes["case"], ds.sizes["seed"],
             ds.sizes["step"])
    return 0
