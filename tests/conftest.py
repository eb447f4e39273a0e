"""Shared pytest fixtures, and the opt-in for the real-Slurm tests.

Tests marked ``slurm`` (tests/test_slurm.py) install Slurm and munge with apt-get
and start slurmctld, slurmd and munged on this machine (tests/slurm/start-cluster.sh).
A plain ``pytest`` skips them; ``pytest --slurm`` or ``NETFEM_TEST_SLURM=1`` runs them.
"""

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SLURM_ENV = "NETFEM_TEST_SLURM"
SLURM_SKIP_REASON = (
    "real Slurm test: installs Slurm and munge with apt-get and starts their daemons; "
    f"run it with `pytest --slurm` or {SLURM_ENV}=1")


def pytest_addoption(parser):
    parser.addoption(
        "--slurm", action="store_true", default=False,
        help="also run the tests marked 'slurm': they install Slurm and munge with apt-get "
             "(as root) and start a one-node cluster (tests/slurm/start-cluster.sh); "
             f"the same as {SLURM_ENV}=1")


def slurm_requested(config) -> bool:
    """True when the real-Slurm tests were asked for (--slurm or NETFEM_TEST_SLURM=1)."""
    return bool(config.getoption("--slurm")) or os.environ.get(SLURM_ENV) == "1"


def pytest_collection_modifyitems(config, items):
    if slurm_requested(config):
        return
    skip = pytest.mark.skip(reason=SLURM_SKIP_REASON)
    for item in items:
        if item.get_closest_marker("slurm") is not None:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO
