"""``netfem provenance``: a file's lineage down to the configuration and the pools, every hash re-checked.

    netfem provenance results/study.nc            # the study, its runs, their meshes, pools and calibration
    netfem provenance --record results/runs/*/*.nc results/calibration/fiber_scale.json

Each line names a file, its kind and what was checked: ``ok`` (the recorded content hash of the input equals
the file's), ``DIFFERS`` (it does not: the file was made from another input), ``MISSING`` (the input is gone),
``not recorded`` (a file written before files recorded their inputs). Exit status 1 when anything differs or
is missing.

``--record`` is the one-time step for files written before files carried the ``inputs`` attribute (the
calibrated study's runs need not be rerun): it checks each such file against the inputs it names, as far as
their contents allow, records their content hashes, and says what it could not check. A run's mesh is checked
against the coordinates, connectivity and regions the run holds; its calibration against the calibration
record it holds; its pool only by seed (a run does not store its networks). A calibration's reference runs
are checked by recomputing its reference moduli from them. A study is not recorded: `netfem aggregate` remakes
it in seconds.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
from pathlib import Path

log = logging.getLogger("netfem.provenance")


def register(sub) -> None:
    p = sub.add_parser("provenance", help="print a file's lineage and re-check every content hash",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("files", nargs="+", metavar="FILE", help="a study, run, pool, mesh or calibration file")
    p.add_argument("--record", action="store_true",
                   help="for files written before files recorded their inputs: check them against the inputs "
                        "they name and record the inputs' content hashes (rewrites the file's attributes)")
    p.set_defaults(func=run)


class _Walk:
    """Prints the lineage tree; remembers files already shown and whether anything failed."""

    def __init__(self) -> None:
        from netfem.study.lineage import HashCache

        self.hashes = HashCache()
        self.shown: set[Path] = set()
        self.failed = False

    def line(self, depth: int, text: str) -> None:
        print("  " * depth + text)

    def input(self, depth: int, role: str, path: str | os.PathLike, recorded: str | None) -> bool:
        """One input: its recorded hash against the file's. Returns True when the file is there to descend."""
        path = Path(path)
        if not path.is_file():
            self.failed = True
            self.line(depth, f"{role}  {path}  MISSING")
            return False
        actual = self.hashes(path)
        if recorded is None:
            state = f"not recorded (sha256 {actual[:12]})"
        elif recorded == actual:
            state = f"ok (sha256 {actual[:12]})"
        else:
            self.failed = True
            state = f"DIFFERS: recorded {recorded[:12]}, the file has {actual[:12]}"
        seen = path.resolve() in self.shown
        self.line(depth, f"{role}  {path}  {state}" + ("  (its inputs shown above)" if seen else ""))
        return not seen

    def file(self, path: Path, depth: int = 0) -> None:
        from netfem.io import file_kind

        self.shown.add(path.resolve())
        kind = file_kind(path)
        if depth == 0:
            if kind is None:
                raise ValueError(f"{path}: not a netfem study, run, pool, mesh or calibration file")
            self.line(0, f"{path}  {kind}  sha256 {self.hashes(path)[:12]}")
        if kind == "study":
            self._study(path, depth)
        elif kind == "run":
            self._run(path, depth)
        elif kind == "calibration":
            self._calibration(path, depth)

    def _study(self, path: Path, depth: int) -> None:
        import xarray as xr

        from netfem.analysis.dataset import check_study_content
        from netfem.provenance import config_sha256
        from netfem.study import layout
        from netfem.study.lineage import parse_run_role, recorded_inputs

        with xr.open_dataset(path) as ds:
            ds.load()
        try:
            check_study_content(ds, path)
            self.line(depth + 1, "content  as written (content_sha256 checked)")
        except ValueError as err:
            self.failed = True
            self.line(depth + 1, f"content  DIFFERS: {err}")
        config = json.loads(ds.attrs["config"])
        same = config_sha256(config) == ds.attrs.get("config_sha256")
        self.failed |= not same
        self.line(depth + 1, f"config  sha256 {ds.attrs.get('config_sha256', '')[:12]}  "
                             + ("ok (the config attribute)" if same else "DIFFERS from the config attribute"))
        record = recorded_inputs(ds.attrs, path) or {}
        if not record:
            self.line(depth + 1, "runs  not recorded (a study made before studies recorded their runs: "
                                 "rebuild it with `snakemake -R aggregate`)")
        results = path.parent
        for role, sha in sorted(record.items()):
            case, seed = parse_run_role(role)
            run_path = Path(layout.under(str(results), layout.run(case, seed)))
            if self.input(depth + 1, f"run {layout.run_name(case, seed)}", run_path, sha):
                self.file(run_path, depth + 2)

    def _run(self, path: Path, depth: int) -> None:
        import netCDF4

        from netfem.study.lineage import recorded_inputs

        with netCDF4.Dataset(path) as nc:
            attrs = {k: nc.getncattr(k) for k in nc.ncattrs()}
        record = recorded_inputs(attrs, path)
        for role, input_path in _run_input_files(path, attrs, record).items():
            recorded = None if record is None else record.get(role)
            if self.input(depth + 1, role, input_path, recorded) and role == "fiber_scale":
                self.file(Path(input_path), depth + 2)

    def _calibration(self, path: Path, depth: int) -> None:
        from netfem.study.lineage import INPUTS_ATTR, pool_role, run_role

        record = json.loads(path.read_text(encoding="utf-8"))
        inputs = record.get(INPUTS_ATTR) or {}
        runs, pools = _calibration_input_files(path, record)
        for run_path in runs:
            role = run_role(record.get("reference_case", ""), _run_seed(run_path))
            if self.input(depth + 1, "reference run", run_path, inputs.get(role)):
                self.file(Path(run_path), depth + 2)
        for pool_path in pools:
            self.input(depth + 1, "pool", pool_path, inputs.get(pool_role(pool_path)))


def _run_input_files(path: Path, attrs: dict, record: dict | None) -> dict[str, str]:
    """{role: path} of a run's inputs: where the workflow's layout puts them when the run lies in a results
    directory (``RESULTS/runs/CASE/seed-N.nc``, ``RESULTS/calibration/runs/...``: a copied or moved study is
    checked against its own files), else the paths the run recorded."""
    from netfem.study import layout

    recorded = {role: attrs[attr] for role, attr in (("mesh", "mesh_file"), ("pool", "pool_file"),
                                                     ("fiber_scale", "fiber_scale_file")) if attr in attrs}
    roles = sorted(set(recorded) | set(record or {}))
    root = path.parent.parent.parent if path.parent.parent.name == layout.RUNS else None
    if root is not None and root.name == layout.CALIBRATION:
        root = root.parent
    if root is None:
        return recorded
    spec = json.loads(attrs["case_spec"])
    where = {"mesh": layout.mesh(str(spec.get("mesh"))), "pool": layout.pool(attrs["seed"]),
             "fiber_scale": layout.fiber_scale()}
    return {role: layout.under(str(root), where[role]) for role in roles if role in where}


def _calibration_input_files(path: Path, record: dict) -> tuple[list[str], list[str]]:
    """The reference runs and pools of a calibration file: where the layout puts them when the file lies in a
    results directory (``RESULTS/calibration/fiber_scale.json``), else the (working-directory relative) paths
    it recorded."""
    from netfem.study import layout

    runs = list(record.get("reference_runs", []))
    pools = list(record.get("reference_pools", []))
    if path.name != Path(layout.fiber_scale()).name or path.parent.name != layout.CALIBRATION:
        return runs, pools
    root = str(path.parent.parent)
    case = record.get("reference_case", "")
    runs = [layout.under(root, layout.calibration_run(case, layout.run_seed(p))) for p in runs]
    pools = [str(Path(layout.under(root, layout.NETWORKS)) / Path(p).name) for p in pools]
    return runs, pools


def _run_seed(path) -> str:
    import netCDF4

    try:
        with netCDF4.Dataset(path) as nc:
            return str(nc.getncattr("seed"))
    except (OSError, AttributeError):
        return "?"


# ---------------------------------------------------------------------------------------------- --record

def _rewrite_attrs(path: Path, attrs: dict[str, str]) -> None:
    """Set global attributes of the netCDF file ``path`` atomically (a copy is edited, then renamed onto it)."""
    import netCDF4

    from netfem.io import atomic_path

    with atomic_path(path, suffix=path.suffix, kind="run") as tmp:
        shutil.copyfile(path, tmp)
        with netCDF4.Dataset(tmp, "a") as nc:
            for key, value in attrs.items():
                nc.setncattr(key, value)


def _record_run(path: Path) -> list[str]:
    """Check an old run file against the inputs it names and record their hashes; what could not be checked."""
    import numpy as np
    import xarray as xr

    from netfem.provenance import canonical_json, without_provenance
    from netfem.study.lineage import INPUTS_ATTR, file_sha256, mesh_sha256

    with xr.open_dataset(path) as ds:
        ds.load()
    if INPUTS_ATTR in ds.attrs:
        return ["already records its inputs: nothing to do"]
    record, unchecked = {}, []
    files = _run_input_files(path, ds.attrs, None)
    for role, input_path in files.items():
        if not Path(input_path).is_file():
            raise FileNotFoundError(f"{path}: its {role} {input_path} is gone: nothing to check it against")
    if "mesh" in files:
        from netfem.mesh.io import read_mesh

        mesh = read_mesh(files["mesh"])
        held = {"reference_coordinates": mesh.nodes, "connectivity": mesh.hexes, "element_region": mesh.element_region}
        for name, values in held.items():
            if name not in ds or not np.array_equal(ds[name].values, values):
                raise ValueError(f"{path}: its {name} differs from the mesh {files['mesh']} it names: it was "
                                 "not made from that mesh; rerun it")
        record["mesh"] = mesh_sha256(mesh)
    if "pool" in files:
        import netCDF4

        pool = files["pool"]
        with netCDF4.Dataset(pool) as nc:
            held = str(nc.getncattr("seed"))
        if held != str(ds.attrs["seed"]):
            raise ValueError(f"{path}: it is a run of seed {ds.attrs['seed']}, but the pool it names ({pool}) is of "
                             f"seed {held}; rerun it")
        record["pool"] = file_sha256(pool)
        unchecked.append(f"pool {pool}: checked by seed only (a run does not store its networks)")
    if "fiber_scale" in files:
        scale = Path(files["fiber_scale"])
        held = without_provenance(json.loads(ds.attrs["fiber_scale_calibration"]))
        now = without_provenance(json.loads(scale.read_text(encoding="utf-8")))
        now.pop(INPUTS_ATTR, None)
        now.pop("reference_case_spec", None)   # fields a recorded calibration gains (see _record_calibration)
        if held != now:
            differ = sorted(k for k in set(held) | set(now) if held.get(k) != now.get(k))
            raise ValueError(f"{path}: the calibration it holds differs from {scale} in {', '.join(differ)}: it was "
                             "made under another calibration; rerun it")
        record["fiber_scale"] = file_sha256(scale)
    _rewrite_attrs(path, {INPUTS_ATTR: canonical_json(record)})
    return unchecked


def _record_calibration(path: Path) -> list[str]:
    """An old calibration file: recompute its reference moduli from the runs it names, then record their hashes
    and the reference spec."""
    import xarray as xr

    from netfem.io import atomic_path
    from netfem.provenance import content_sha256
    from netfem.study.calibration import tangent_modulus_at
    from netfem.study.lineage import INPUTS_ATTR, file_sha256, pool_role, run_role

    record = json.loads(path.read_text(encoding="utf-8"))
    if INPUTS_ATTR in record:
        return ["already records its inputs: nothing to do"]
    inputs, specs = {}, set()
    runs, pools = _calibration_input_files(path, record)
    for run_path in runs:
        run = xr.load_dataset(run_path)
        seed = str(run.attrs["seed"])
        modulus = tangent_modulus_at(run["engineering_strain"].values, run["composite_stress_11"].values,
                                     record["at_strain"])
        if modulus != record["reference_tangent_modulus_kPa"].get(seed):
            raise ValueError(f"{path}: its reference modulus of seed {seed} is not the one {run_path} gives "
                             f"({record['reference_tangent_modulus_kPa'].get(seed)!r} recorded, {modulus!r} now): "
                             "it was made from other runs; rerun the calibration")
        inputs[run_role(record["reference_case"], seed)] = content_sha256(run)
        specs.add(run.attrs["case_spec"])
    if len(specs) != 1:
        raise ValueError(f"{path}: its reference runs hold {len(specs)} different case specs; rerun the calibration")
    unchecked = []
    for pool in pools:
        inputs[pool_role(pool)] = file_sha256(pool)
    if not pools:
        unchecked.append("pools: the file does not name them (their hashes are recorded by the runs)")
    record[INPUTS_ATTR] = inputs
    record["reference_case_spec"] = json.loads(specs.pop())
    with atomic_path(path, suffix=".json", kind="calibration") as tmp:
        Path(tmp).write_text(json.dumps(record, indent=2, sort_keys=True) + "\n")
    return unchecked


def run(args) -> int:
    from netfem.io import file_kind

    paths = [Path(p) for p in args.files]
    for path in paths:
        if not path.is_file():
            raise FileNotFoundError(f"no such file: {path}")
    if args.record:
        # calibrations first: a run records the hash of the calibration file as it will stay
        order = sorted(paths, key=lambda p: file_kind(p) != "calibration")
        for path in order:
            kind = file_kind(path)
            if kind == "run":
                notes = _record_run(path)
            elif kind == "calibration":
                notes = _record_calibration(path)
            else:
                raise ValueError(f"{path}: a {kind or 'file of no netfem kind'}; --record takes run and calibration "
                                 "files (a study is remade by `netfem aggregate`)")
            print(f"{path}: recorded" + "".join(f"\n  could not check: {n}" for n in notes))
        return 0
    walk = _Walk()
    for path in paths:
        walk.file(path)
    return 1 if walk.failed else 0
