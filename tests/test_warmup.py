"""The Numba warm-up (rule numba_cache, `netfem warmup`): every kernel is compiled once per environment
and later processes load it from the on-disk cache instead of compiling it again."""

import json
import subprocess
import sys

import pytest


@pytest.mark.slow
def test_a_second_warm_up_compiles_nothing(tmp_path):
    records = []
    for k in range(2):  # the first may compile (a fresh cache) or load; the second must only load
        out = tmp_path / f"warmup-{k}.json"
        proc = subprocess.run([sys.executable, "-m", "netfem", "warmup", "--out", str(out)], capture_output=True,
                              text=True, timeout=900)
        assert proc.returncode == 0, proc.stderr[-3000:]
        assert "numba kernels:" in proc.stderr  # logged, so a first run is not silent
        records.append(json.loads(out.read_text()))
    first, second = records
    assert first["kernels"] >= 20 and first["loaded"] + first["compiled"] > 0
    assert second["compiled"] == 0 and second["loaded"] > 0, second
