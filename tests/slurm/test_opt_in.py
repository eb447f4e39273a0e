"""The real-Slurm tests run only when asked for.

tests/conftest.py skips every test marked ``slurm`` unless pytest is given ``--slurm``
or the environment holds NETFEM_TEST_SLURM=1, so that a plain ``pytest`` installs no
system packages and starts no daemons. Checked on a throw-away suite that uses that
conftest, and on tests/test_slurm.py itself (every one of its tests carries the mark).
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parents[1]
REPO = TESTS.parent
PROBE = '''
import pytest


@pytest.mark.slurm
def test_needs_slurm():
    pass


def test_plain():
    pass
'''


def _pytest(args, cwd, slurm_env=None):
    """Run pytest in a subprocess without the caller's opt-in (or with the given one)."""
    env = {k: v for k, v in os.environ.items() if k not in ("NETFEM_TEST_SLURM", "PYTEST_ADDOPTS")}
    if slurm_env is not None:
        env["NETFEM_TEST_SLURM"] = slurm_env
    return subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", *args],
                          cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("args, slurm_env, asked", [
    ((), None, False),
    ((), "0", False),
    (("--slurm",), None, True),
    ((), "1", True),
])
def test_slurm_marked_tests_run_only_when_asked_for(tmp_path, args, slurm_env, asked):
    (tmp_path / "conftest.py").write_text((TESTS / "conftest.py").read_text())
    (tmp_path / "test_probe.py").write_text(PROBE)
    (tmp_path / "pytest.ini").write_text("[pytest]\nmarkers =\n    slurm: the probe\n")
    proc = _pytest(["-rs", *args], tmp_path, slurm_env)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    if asked:
        assert "2 passed" in out and "skipped" not in out, out
    else:
        assert "1 passed, 1 skipped" in out, out
        skip_line = next(line for line in out.splitlines() if line.startswith("SKIPPED"))
        assert "test_probe.py" in skip_line, skip_line  # the slurm-marked test, not the plain one
        assert "pytest --slurm" in skip_line and "NETFEM_TEST_SLURM=1" in skip_line, skip_line


def test_every_test_of_the_slurm_module_is_marked():
    """Without the mark a test of tests/test_slurm.py would start the cluster in a plain run."""
    everything = _pytest(["--collect-only", "-q", "tests/test_slurm.py"], REPO)
    unmarked = _pytest(["--collect-only", "-q", "-m", "not slurm", "tests/test_slurm.py"], REPO)
    assert everything.returncode == 0, everything.stdout + everything.stderr
    n_tests = sum("::" in line for line in everything.stdout.splitlines())
    assert n_tests >= 3, everything.stdout
    assert unmarked.returncode == 5, unmarked.stdout + unmarked.stderr  # pytest: no tests collected
    assert f"no tests collected ({n_tests} deselected)" in unmarked.stdout, unmarked.stdout
