"""The CF check of a netCDF file, shared by the tests: the IOOS compliance checker's CF suite (PyPI
``compliance-checker``; its units from ``cf-units``, whose wheel bundles UDUNITS-2; the CF standard-name table
bundled in the package, so no download) at the CF version the file's ``Conventions`` attribute names."""

from __future__ import annotations

import netCDF4

#: The priorities of the checker's results (compliance_checker.base.BaseCheck): errors, warnings, suggestions.
PRIORITIES = {3: "high", 2: "medium", 1: "low"}


def conventions_version(path) -> str:
    with netCDF4.Dataset(path) as nc:
        conventions = nc.getncattr("Conventions")
    assert conventions.startswith("CF-"), (path, conventions)
    return conventions[len("CF-"):]


def cf_failures(path) -> set[tuple[str, str, str]]:
    """{(priority, check, message)} of every failed check of the compliance checker's CF suite at the
    file's own CF version."""
    from compliance_checker.runner import CheckSuite

    suite = CheckSuite()
    suite.load_all_available_checkers()
    name = f"cf:{conventions_version(path)}"
    ds = suite.load_dataset(str(path))
    try:
        groups, errors = suite.run_all(ds, [name], skip_checks=[])[name]
    finally:
        ds.close()
    assert not errors, (path, errors)                                   # a check that crashed checked nothing
    failures = set()
    for result in groups:
        value = result.value
        passed = value[0] == value[1] if isinstance(value, tuple) else bool(value)
        if not passed:
            failures |= {(PRIORITIES[result.weight], result.name, m) for m in (result.msgs or [""])}
    return failures
