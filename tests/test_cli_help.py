"""The command line's help: every sub-command's ``--help`` works, and building the parser imports none
of the heavy libraries (they are imported inside the commands that need them)."""

import subprocess
import sys

import pytest

from netfem.cli import build_parser

HEAVY = ("scipy", "xarray", "matplotlib", "numba", "netCDF4", "gmsh", "meshio", "jsonschema")


def _subcommands() -> list[str]:
    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return sorted(action.choices)


def test_building_the_parser_imports_no_heavy_library():
    code = ("import sys; from netfem.cli import build_parser; build_parser(); "
            f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "", f"imported at start: {proc.stdout.strip()}"


def test_top_level_help_lists_every_subcommand():
    proc = subprocess.run([sys.executable, "-m", "netfem", "--help"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    for name in _subcommands():
        assert name in proc.stdout


@pytest.mark.parametrize("name", _subcommands())
def test_every_subcommand_help(name):
    proc = subprocess.run([sys.executable, "-m", "netfem", name, "--help"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f"usage: netfem {name}"), proc.stdout[:200]
