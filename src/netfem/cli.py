"""The ``netfem`` command line: one sub-command per module of ``netfem.commands``.

Each module in ``netfem/commands/`` defines ``register(subparsers)``, which adds
its parser and sets ``func`` (called with the parsed arguments, returning an
exit code). This file only parses, sets up logging and dispatches.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import sys

import netfem
import netfem.commands


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="netfem",
        description="Multiscale fiber-network finite elements (Lai et al. 2013 reproduction).",
    )
    parser.add_argument("--version", action="version", version=f"netfem {netfem.__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(netfem.commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"netfem.commands.{info.name}")
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    from netfem.io import command_inputs

    try:
        # the files the command reads may not be overwritten by it (netfem.io, "What a command may not overwrite")
        with command_inputs():
            return int(args.func(args) or 0)
    except (ValueError, OSError) as err:
        # Bad input, or an operating-system error (a read-only or full disk, a directory where a file should be):
        # a clear one-line message naming the problem and the path, no traceback.
        logging.getLogger("netfem").error("%s", err)
        return 2


if __name__ == "__main__":
    sys.exit(main())
