"""From a validated configuration to fully resolved case and mesh specifications.

A ``CaseSpec`` carries every number a run needs, so a run depends on nothing
but its spec (and, for network cases, its pool and seed). Snakemake passes the
spec to ``netfem run`` as JSON, which also makes a changed parameter rerun the
case.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, replace

from netfem.study.config import ConfigError

#: Default physical edge ℓ of the macroscopic unit cube for the Eq. (5) body force, μm (why 20:
#: netfem.fem.eq5 docstring; the force takes ℓ from the case, so the default lives here only).
EQ5_MACRO_LENGTH_UM = 20.0

MATRIX_MODELS = ("linear", "neohookean", "network")
CELL_MODELS = ("none", "rigid", "network", "hookean")
LOADINGS = ("uniaxial", "cell_contraction", "active_cell")

#: (matrix, cell, loading) combinations whose solver exists in this version; ``snakemake all``
#: requests only these (the others are described in the config, run when they land).
RUNNABLE = {
    ("linear", "none", "uniaxial"), ("linear", "rigid", "uniaxial"),
    ("neohookean", "none", "uniaxial"), ("neohookean", "rigid", "uniaxial"),
    # FE², netfem.study.multiscale
    ("network", "none", "uniaxial"), ("network", "rigid", "uniaxial"), ("network", "network", "uniaxial"),
    # a contracting cell (netfem.fem.loading): in a continuum matrix, and in the FE² network matrix
    ("linear", "rigid", "cell_contraction"), ("neohookean", "rigid", "cell_contraction"),
    ("linear", "hookean", "active_cell"), ("neohookean", "hookean", "active_cell"),
    ("network", "rigid", "cell_contraction"), ("network", "network", "active_cell"),
}


MESH_GEOMETRIES = ("cell_in_box", "large_box")


@dataclass(frozen=True)
class MeshSpec:
    """A mesh: its geometry, cell volume fraction and block divisions.

    ``cell_in_box`` (netfem.mesh.sphere_in_box): the eighth cell ball in the unit cube at ``cell_fraction``.
    ``large_box`` (netfem.mesh.radial.large_box_mesh): a cell of radius 1/``box_ratio`` in the unit cube, graded
    radially; its cell fraction is (π/6)/box_ratio³."""

    name: str
    cell_fraction: float
    n: int
    m: int
    k: int
    geometry: str = "cell_in_box"
    box_ratio: float | None = None


@dataclass(frozen=True)
class CaseSpec:
    """Everything one simulation needs. Units: kPa, nN, nm; stretch dimensionless."""

    name: str
    matrix: str                  # "linear" | "neohookean" | "network"
    cell: str                    # "none" | "rigid" | "network"
    mesh: str | None             # mesh name; None: continuum constitutive law only
    final_stretch: float | None  # uniaxial loading's λ1 at the last step (None for the other loadings)
    n_steps: int
    # Material constants: each model reads only its own (``reads``); the others may be None.
    G_m_kPa: float | None = None
    nu_m: float | None = None
    A_matrix_nN: float | None = None
    A_cell_nN: float | None = None
    B: float | None = None
    fiber_radius_nm: float | None = None
    fiber_volume_fraction: float | None = None  # network case: None = the study's calibrated φ, resolved at run time
    cell_pressure: str = "none"  # "none" | "incompressible" | "bulk"
    K_cell_kPa: float | None = None
    eq5_correction: bool = False
    eq5_macro_length_um: float = EQ5_MACRO_LENGTH_UM  # ℓ: the macroscopic unit length, μm
    bending_scale: float = 0.0   # network: crosslink bending, × EI/ℓ (netfem.rve.bending); 0 = the paper's truss
    loading: str = "uniaxial"    # "uniaxial" (the paper's) | "cell_contraction" | "active_cell"
    contraction: float | None = None        # cell_contraction: ε_c, dimensionless
    active_stress_kPa: float | None = None  # active_cell: T_a, kPa
    outer: str = "fixed"         # cell_contraction, active_cell: outer faces "fixed" | "free"
    G_cell_kPa: float | None = None         # hookean cell
    nu_cell: float | None = None
    newton_rtol: float | None = None        # the macroscopic Newton's relative residual tolerance; None: the solver's
    threads: int = 1             # how the run is computed, not what: never part of its identity
    sweep: str = ""              # the sweep that generated this case ("" for a case of `cases`)

    @property
    def is_network(self) -> bool:
        return self.matrix == "network"

    @property
    def deterministic(self) -> bool:
        """Continuum cases have no random input: one seed suffices."""
        return not self.is_network

    @property
    def runnable(self) -> bool:
        return (self.matrix, self.cell, self.loading) in RUNNABLE

    @property
    def calibrated(self) -> bool:
        """The case takes the study's calibrated fiber volume fraction (netfem.study.calibration)."""
        return self.is_network and self.fiber_volume_fraction is None

    def with_fiber_scale(self, record: dict) -> "CaseSpec":
        """This spec with φ from a calibration record (``read_fiber_scale``); a spec that is not
        calibrated is returned unchanged. Raises ValueError when the record's fiber radius differs
        from the spec's (φ is only meaningful at the radius it was derived for), or when its φ is beyond
        the bound of ``fiber_volume_fraction`` (:func:`check_spec`)."""
        if not self.calibrated:
            return self
        if float(record["fiber_radius_nm"]) != self.fiber_radius_nm:
            raise ValueError(f"case '{self.name}': the calibration was made at r_f = {record['fiber_radius_nm']} nm, "
                             f"the case has {self.fiber_radius_nm} nm; rerun the calibration")
        # a calibration may derive a φ beyond the bound a configuration may give (a target set too high)
        return check_spec(replace(self, fiber_volume_fraction=float(record["fiber_volume_fraction"])),
                          source=f"case '{self.name}' with the calibrated fiber scale:")

    def stretches(self):
        """Applied stretch λ1 at steps 0..n_steps (step 0 undeformed), equal increments."""
        import numpy as np

        return 1.0 + (self.final_stretch - 1.0) * np.arange(self.n_steps + 1) / self.n_steps

    def reads(self) -> tuple[str, ...]:
        """The fields this case's model reads: its identity. A continuum matrix reads G_m and ν_m (Eqs. 8-9);
        a network reads A, B, r_f, φ and the Eq. (5) switch (with its length where it is on) and the bending
        scale where it is not 0 (a truss case's identity is what it was before the option), a network cell
        also A_cell and its pressure model (with K_c for ``bulk``). The thread count is never read for a
        number (each RVE is solved by one thread, start to end)."""
        keys = ["name", "matrix", "cell", "mesh", "n_steps", "sweep"]
        if self.loading == "uniaxial":   # the paper's loading: its spec is what it was before loadings were named
            keys.append("final_stretch")
        else:
            keys += ["loading", "outer", "contraction" if self.loading == "cell_contraction" else "active_stress_kPa"]
        if self.cell == "hookean":
            keys += ["G_cell_kPa", "nu_cell"]
        if self.newton_rtol is not None:   # a case at the solver's tolerance keeps the spec it had before the key
            keys.append("newton_rtol")
        if not self.is_network:
            return tuple(keys + ["G_m_kPa", "nu_m"])
        keys += ["A_matrix_nN", "B", "fiber_radius_nm", "fiber_volume_fraction", "eq5_correction"]
        if self.eq5_correction:
            keys.append("eq5_macro_length_um")
        if self.bending_scale != 0:
            keys.append("bending_scale")
        if self.cell == "network":
            keys += ["A_cell_nN", "cell_pressure"] + (["K_cell_kPa"] if self.cell_pressure == "bulk" else [])
        return tuple(keys)

    def canonical(self) -> "CaseSpec":
        """This spec with every field it does not read at its default: ``from_json(to_json())``."""
        defaults = CaseSpec(name=self.name, matrix=self.matrix, cell=self.cell, mesh=self.mesh,
                            final_stretch=self.final_stretch if "final_stretch" in self.reads() else None,
                            n_steps=self.n_steps)
        return replace(defaults, **{k: getattr(self, k) for k in self.reads()})

    def to_json(self) -> str:
        """Canonical JSON of what the case reads (the workflow's ``--spec``, so Snakemake reruns a case
        exactly when a number it uses changes: a parameter it does not read, or the thread count, leaves
        its spec unchanged)."""
        data = asdict(self)
        return json.dumps({k: data[k] for k in self.reads()}, sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> "CaseSpec":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise ConfigError(f"case spec is not valid JSON: {err}") from err
        if isinstance(data, dict) and data.get("loading", "uniaxial") != "uniaxial":
            data.setdefault("final_stretch", None)   # not read by a contraction: absent from its spec
        try:
            return cls(**data)
        except TypeError as err:
            raise ConfigError(f"case spec: {err}") from err


#: The configuration key whose schema (with its bounds, ``netfem.limits``) each number of a spec is checked
#: against by :func:`check_spec`: ``netfem run --spec`` takes the same values as a configuration.
SPEC_SCHEMA_KEYS = {
    "final_stretch": "loading.final_stretch", "n_steps": "loading.n_steps",
    "G_m_kPa": "continuum.G_m_kPa", "nu_m": "continuum.nu_m",
    "A_matrix_nN": "cases.*.A_matrix_nN", "A_cell_nN": "cases.*.A_cell_nN", "B": "cases.*.B",
    "fiber_radius_nm": "fiber.radius_nm", "fiber_volume_fraction": "cases.*.fiber_volume_fraction",
    "K_cell_kPa": "cases.*.K_cell_kPa", "eq5_macro_length_um": "cases.*.eq5_macro_length_um",
    "bending_scale": "cases.*.bending_scale", "threads": "run.threads",
    "contraction": "cases.*.contraction", "active_stress_kPa": "cases.*.active_stress_kPa",
    "G_cell_kPa": "cases.*.G_cell_kPa", "nu_cell": "cases.*.nu_cell", "loading": "cases.*.loading",
    "outer": "cases.*.outer", "newton_rtol": "cases.*.newton_rtol",
}


def _subschema(schema: dict, key: str) -> dict:
    """The schema of configuration ``key`` (dotted; ``*`` for any name of a mapping)."""
    node = schema
    for part in key.split("."):
        node = node["additionalProperties"] if part == "*" else node["properties"][part]
    return node


def check_spec(spec: CaseSpec, source: str = "case spec") -> CaseSpec:
    """``spec`` when every number it reads (and its thread count) is finite and within the bounds the
    configuration schema gives the same quantity (``SPEC_SCHEMA_KEYS``), else ConfigError naming the
    field, its configuration key and the bound. A spec written by the workflow passed the schema already;
    one given by hand to ``netfem run --spec`` is checked here."""
    import math

    import jsonschema

    from netfem.study.config import load_schema

    schema = load_schema()
    for field in (*spec.reads(), "threads"):
        value = getattr(spec, field)
        if field not in SPEC_SCHEMA_KEYS or value is None:
            continue  # not a number, or a network's φ left to the calibration
        key = SPEC_SCHEMA_KEYS[field]
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(f"{source} key '{field}': {value!r} is not a finite number (checked as config key "
                              f"'{key}')")
        try:
            jsonschema.validate(value, _subschema(schema, key), cls=jsonschema.Draft202012Validator)
        except jsonschema.ValidationError as err:
            raise ConfigError(f"{source} key '{field}': {err.message} (checked as config key '{key}'; the bounds: "
                              "netfem.limits)") from None
    return spec


def mesh_spec(config: dict, name: str) -> MeshSpec:
    if name not in config["meshes"]:
        raise ConfigError(f"unknown mesh '{name}' (known: {', '.join(sorted(config['meshes']))})")
    m = config["meshes"][name]
    res = config["resolutions"][m["resolution"]]
    geometry = m.get("geometry", "cell_in_box")
    if geometry == "large_box":
        import math

        ratio = float(m["box_ratio"])
        return MeshSpec(name=name, cell_fraction=math.pi / 6 / ratio**3, n=res["n"], m=res["m"], k=res["k"],
                        geometry=geometry, box_ratio=ratio)
    return MeshSpec(name=name, cell_fraction=float(m["cell_fraction"]), n=res["n"], m=res["m"], k=res["k"])


def case_spec(config: dict, name: str) -> CaseSpec:
    """Resolve case ``name`` of a validated ``config`` into a ``CaseSpec``."""
    if name not in config["cases"]:
        raise ConfigError(f"unknown case '{name}' (known: {', '.join(sorted(config['cases']))})")
    c = config["cases"][name]
    fiber = config["fiber"]
    return CaseSpec(
        name=name,
        matrix=c["matrix"],
        cell=c["cell"],
        mesh=c.get("mesh"),
        final_stretch=float(config["loading"]["final_stretch"]),
        n_steps=int(config["loading"]["n_steps"]),
        G_m_kPa=float(config["continuum"]["G_m_kPa"]),
        nu_m=float(config["continuum"]["nu_m"]),
        A_matrix_nN=float(c.get("A_matrix_nN", fiber["A_nN"])),
        A_cell_nN=float(c.get("A_cell_nN", fiber["A_nN"])),
        B=float(c.get("B", fiber["B"])),
        fiber_radius_nm=float(fiber["radius_nm"]),
        fiber_volume_fraction=_volume_fraction(config, c),
        cell_pressure=c.get("cell_pressure", "none"),
        K_cell_kPa=c.get("K_cell_kPa"),
        eq5_correction=bool(c.get("eq5_correction", False)),
        eq5_macro_length_um=float(c.get("eq5_macro_length_um", EQ5_MACRO_LENGTH_UM)),
        bending_scale=float(c.get("bending_scale", 0.0)),
        loading=c.get("loading", "uniaxial"),
        contraction=c.get("contraction"),
        active_stress_kPa=c.get("active_stress_kPa"),
        outer=c.get("outer", "fixed"),
        G_cell_kPa=c.get("G_cell_kPa"),
        nu_cell=c.get("nu_cell"),
        newton_rtol=c.get("newton_rtol"),
        threads=int(config["run"]["threads"]),
        sweep=c.get("sweep", ""),
    )


def _volume_fraction(config: dict, case: dict) -> float | None:
    """φ of a case: its own, else None for a network case of a calibrated study (resolved at run time from
    the calibration file), else ``fiber.volume_fraction``."""
    if "fiber_volume_fraction" in case:
        return float(case["fiber_volume_fraction"])
    if case["matrix"] == "network" and config["fiber"].get("calibration") is not None:
        return None
    return float(config["fiber"]["volume_fraction"])


def calibration_case(config: dict) -> str | None:
    """Name of the case the fiber-scale calibration runs (None: the study is not calibrated)."""
    calibration = config["fiber"].get("calibration")
    return None if calibration is None else calibration["case"]


def reference_spec(config: dict) -> CaseSpec:
    """The calibration case at the reference φ (``fiber.volume_fraction``): the spec of its calibration runs."""
    name = calibration_case(config)
    if name is None:
        raise ConfigError("the study has no fiber.calibration")
    return replace(case_spec(config, name), fiber_volume_fraction=float(config["fiber"]["volume_fraction"]))


def runnable_spec(config: dict, name: str, results: str | None = None) -> CaseSpec:
    """``case_spec`` with a calibrated φ resolved, for running a case outside the workflow (benchmarks, a
    notebook): from ``{results}/calibration/fiber_scale.json`` when it exists, else the reference φ
    (``fiber.volume_fraction``) — the same equilibria for an all-network case, its stresses scaled by the
    ratio of the two (netfem.study.calibration), and the same cost."""
    from pathlib import Path

    spec = case_spec(config, name)
    if not spec.calibrated:
        return spec
    from netfem.study import layout

    path = Path(results or config["results_dir"]) / layout.fiber_scale()
    if path.is_file():
        from netfem.study.calibration import read_fiber_scale

        return spec.with_fiber_scale(read_fiber_scale(path))
    return replace(spec, fiber_volume_fraction=float(config["fiber"]["volume_fraction"]))


def case_seeds(config: dict, name: str) -> list[int]:
    """Seeds a case runs with: all pool seeds for network cases, the first for continuum."""
    spec = case_spec(config, name)
    return list(config["seeds"][:1]) if spec.deterministic else list(config["seeds"])


def requested_cases(config: dict, runnable_only: bool = True) -> list[str]:
    """Case names ``snakemake all`` builds: ``request`` if given, else every case; runnable ones only."""
    names = config.get("request") or list(config["cases"])
    if runnable_only:
        names = [n for n in names if case_spec(config, n).runnable]
    return names


def meshes_needed(config: dict, cases: list[str]) -> list[str]:
    return sorted({config["cases"][c]["mesh"] for c in cases if config["cases"][c].get("mesh")})
