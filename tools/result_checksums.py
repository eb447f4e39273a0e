"""Checksums of a study's results, to tell bit for bit whether a change moved a number.

    python tools/result_checksums.py RESULTS                 # print the checksums as JSON
    python tools/result_checksums.py RESULTS --write FILE    # record them (with this machine's platform)
    python tools/result_checksums.py RESULTS --check FILE    # compare with a record (exit codes below)

One SHA-256 per variable of every netCDF file under RESULTS (runs, calibration runs, pools,
study.nc), over its dtype, shape and bytes, leaving out what ``compare_results.py`` leaves out
(variables tagged as wall-clock measurements, provenance attributes such as the source revision
and the history); one per file over the remaining global attributes; one per CSV table of
RESULTS/statistics. Floating-point bits depend on the platform (NumPy's SIMD dispatch, the
versions of NumPy, SciPy, Numba and llvmlite), so a record names the platform it was made on. A check
compares on every platform: on the recorded one a difference is a failure (exit 1); on another one
a difference may come from the platform alone, so it is reported with the fingerprint fields that
differ (exit 3), and identical checksums pass there too (exit 0).

Refactors must not change a checksum; a solver change that moves numbers rewrites the record
(``--write``) in the same commit and says what moved.
"""

from __future__ import annotations

import hashlib
import json
import platform
import sys
from pathlib import Path

import numpy as np
import xarray as xr

from netfem.provenance import update_with_values

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare_results import PROVENANCE, WALL_CLOCK_NOTE, _attr  # noqa: E402


def platform_fingerprint() -> dict:
    """What the floating-point bits of a run depend on besides the code and the inputs."""
    import llvmlite
    import numba
    import scipy
    from numpy._core._multiarray_umath import __cpu_features__

    cpu = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    simd = sorted(k for k, v in __cpu_features__.items() if v)
    return {"machine": platform.machine(), "cpu": cpu, "cpu_features": simd, "numpy": np.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__, "llvmlite": llvmlite.__version__}


def platform_differences(recorded: dict, here: dict) -> list[str]:
    """The fingerprint fields (:func:`platform_fingerprint`) that differ between a record's platform and
    this one, one ``"field: recorded -> here"`` line each (empty: the same platform); for the CPU
    features, the ones only one side has."""
    lines = []
    for key in sorted(set(recorded) | set(here)):
        a, b = recorded.get(key), here.get(key)
        if a == b:
            continue
        if isinstance(a, list) and isinstance(b, list):
            only_a, only_b = sorted(set(a) - set(b)), sorted(set(b) - set(a))
            lines.append(f"{key}: only recorded {only_a}, only here {only_b}")
        else:
            lines.append(f"{key}: {a!r} -> {b!r}")
    return lines


def compare_with_record(record: dict, results: Path) -> tuple[list[str], list[str]]:
    """(the files that differ from ``record`` as :func:`differences` lines, the platform's differences from
    the record's as :func:`platform_differences` lines): always compared, whatever the platform."""
    diff = differences(record["files"], checksums(results))
    return diff, platform_differences(record["platform"], platform_fingerprint())


def _digest(values: np.ndarray) -> str:
    h = hashlib.sha256()
    h.update(f"{values.dtype.str}{values.shape}".encode())
    update_with_values(h, values)
    return h.hexdigest()


def file_checksums(path: Path) -> dict:
    """{"attrs": sha, "variables": {name: sha}} of one netCDF file (module docstring)."""
    with xr.open_dataset(path) as ds:
        attrs = json.dumps({k: _attr(ds.attrs[k]) for k in sorted(set(ds.attrs) - PROVENANCE)}, sort_keys=True)
        variables = {}
        for name in sorted(ds.variables):
            if ds[name].attrs.get("measurement") == WALL_CLOCK_NOTE or name == "netfem_source_revision":
                continue
            variables[str(name)] = _digest(ds[name].values)
    return {"attrs": hashlib.sha256(attrs.encode()).hexdigest(), "variables": variables}


def checksums(results: Path) -> dict:
    """{relative path: checksums} of every netCDF file and statistics table under ``results``."""
    results = Path(results)
    out = {}
    for p in sorted(results.rglob("*.nc")):
        if not p.name.startswith("."):
            out[str(p.relative_to(results))] = file_checksums(p)
    for p in sorted((results / "statistics").glob("*.csv")):
        out[str(p.relative_to(results))] = {"text": hashlib.sha256(p.read_bytes()).hexdigest()}
    return out


def differences(expected: dict, actual: dict) -> list[str]:
    """What differs between two ``checksums`` results, one line per file (empty: identical)."""
    lines = []
    for rel in sorted(set(expected) | set(actual)):
        if rel not in actual:
            lines.append(f"{rel}: missing")
        elif rel not in expected:
            lines.append(f"{rel}: not in the record")
        elif expected[rel] != actual[rel]:
            e, a = expected[rel], actual[rel]
            what = [k for k in ("attrs", "text") if e.get(k) != a.get(k)]
            ev, av = e.get("variables", {}), a.get("variables", {})
            what += sorted(k for k in set(ev) | set(av) if ev.get(k) != av.get(k))
            lines.append(f"{rel}: {', '.join(what)}")
    return lines


def main(argv: list[str]) -> int:
    if not argv or argv[0].startswith("-") or len(argv) not in (1, 3) or (len(argv) == 3 and argv[1] not in
                                                                          ("--write", "--check")):
        print(__doc__)
        return 2
    sums = checksums(Path(argv[0]))
    if len(argv) == 1:
        print(json.dumps(sums, indent=1, sort_keys=True))
        return 0
    record = Path(argv[2])
    if argv[1] == "--write":
        record.write_text(json.dumps({"platform": platform_fingerprint(), "files": sums}, indent=1,
                                     sort_keys=True) + "\n", encoding="utf-8")
        print(f"wrote {len(sums)} files' checksums to {record}")
        return 0
    rec = json.loads(record.read_text(encoding="utf-8"))
    diff = differences(rec["files"], sums)
    other = platform_differences(rec["platform"], platform_fingerprint())
    for line in diff:
        print(f"DIFFERS {line}")
    print(f"{len(sums) - len(diff)} of {len(set(sums) | set(rec['files']))} files identical to the record")
    if diff and other:
        # not a verdict on the code: the bits may have moved with the platform alone
        print("the record was made on another platform, which may explain the differences:")
        for line in other:
            print(f"PLATFORM {line}")
        return 3
    return 1 if diff else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
