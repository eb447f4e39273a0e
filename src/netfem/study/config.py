"""Load and validate a study configuration.

Two layers: the JSON schema (``config.schema.yaml``, also at
``workflow/schemas/config.schema.yaml``) checks every key, type and range and
fills defaults; ``check_config`` then checks what a schema cannot (a case that
names a missing mesh, a requested case that does not exist, ...). Both raise
``ConfigError`` whose message names the offending key, before any job runs.
"""

from __future__ import annotations

import copy
import logging
from importlib import resources
from pathlib import Path

import jsonschema
import numpy as np
import yaml

from netfem.io import note_input
from netfem.study.config_yaml import load_yaml

__all__ = ["ConfigError", "load_schema", "load_yaml", "validate_config", "load_config", "workflow_config",
           "coerce_command_line_strings", "expand_sweeps", "check_config", "check_calibration", "study_kind",
           "STUDY_KINDS"]

SCHEMA_NAME = "config.schema.yaml"

log = logging.getLogger("netfem.config")


class ConfigError(ValueError):
    """A configuration error; the message names the offending key."""


def load_schema() -> dict:
    """The configuration schema, with the bounds the commands check (``netfem.limits``) put in."""
    from netfem import limits

    schema = yaml.safe_load(resources.files("netfem.study").joinpath(SCHEMA_NAME).read_text())
    props = schema["properties"]
    props["seeds"]["items"]["maximum"] = limits.MAX_SEED
    _bound(props["loading"], {"n_steps": limits.MAX_LOAD_STEPS, "final_stretch": limits.MAX_FINAL_STRETCH})
    _bound(props["continuum"], {"G_m_kPa": limits.MAX_MATRIX_SHEAR_MODULUS_KPA})
    props["continuum"]["properties"]["nu_m"]["exclusiveMaximum"] = limits.NU_M_BELOW
    fiber = props["fiber"]
    _bound(fiber, {"A_nN": limits.MAX_FIBER_A_NN, "B": limits.MAX_FIBER_B, "radius_nm": limits.MAX_FIBER_RADIUS_NM,
                   "volume_fraction": limits.MAX_FIBER_VOLUME_FRACTION})
    # the calibration's strain is a load step's, so at most the largest final stretch's strain
    _bound(fiber["properties"]["calibration"], {"target_tangent_modulus_kPa": limits.MAX_CALIBRATION_TARGET_KPA,
                                                "at_strain": limits.MAX_FINAL_STRETCH - 1.0})
    _bound(props["network"], {"pool_size": limits.MAX_POOL_SIZE, "seed_density": limits.MAX_SEED_DENSITY})
    _bound(props["resolutions"]["additionalProperties"], dict.fromkeys(("n", "m", "k"), limits.MAX_MESH_DIVISIONS))
    _bound(props["meshes"]["additionalProperties"], {"cell_fraction": limits.MAX_CELL_FRACTION,
                                                     "box_ratio": limits.MAX_BOX_RATIO})
    props["meshes"]["additionalProperties"]["properties"]["box_ratio"]["minimum"] = limits.MIN_BOX_RATIO
    props["cases"]["additionalProperties"]["properties"]["nu_cell"]["exclusiveMaximum"] = limits.NU_M_BELOW
    _bound(props["cases"]["additionalProperties"], _case_bounds())
    props["cases"]["additionalProperties"]["properties"]["newton_rtol"]["minimum"] = limits.MIN_NEWTON_RTOL
    vary = props["sweeps"]["additionalProperties"]["properties"]["vary"]["properties"]
    for key, bound in {**_case_bounds(), "cell_fraction": limits.MAX_CELL_FRACTION}.items():
        if key in vary:
            vary[key]["items"]["maximum"] = bound
    return schema


def _case_bounds() -> dict:
    """The upper bound (``netfem.limits``) of each bounded number of a case, by key."""
    from netfem import limits

    return {"A_matrix_nN": limits.MAX_FIBER_A_NN, "A_cell_nN": limits.MAX_FIBER_A_NN, "B": limits.MAX_FIBER_B,
            "fiber_volume_fraction": limits.MAX_FIBER_VOLUME_FRACTION, "K_cell_kPa": limits.MAX_CELL_BULK_MODULUS_KPA,
            "eq5_macro_length_um": limits.MAX_EQ5_MACRO_LENGTH_UM, "bending_scale": limits.MAX_BENDING_SCALE,
            "contraction": limits.MAX_CONTRACTION, "active_stress_kPa": limits.MAX_ACTIVE_STRESS_KPA,
            "G_cell_kPa": limits.MAX_CELL_SHEAR_MODULUS_KPA, "newton_rtol": limits.MAX_NEWTON_RTOL}


def _bound(node: dict, maxima: dict) -> None:
    """Give each property of the schema ``node`` named in ``maxima`` its (inclusive) ``maximum``."""
    for key, bound in maxima.items():
        node["properties"][key]["maximum"] = bound


def _non_finite(node, path: str = "") -> list[str]:
    """Keys whose value is a NaN or an infinity (a schema's bounds let NaN through: NaN > 0 is False,
    and so is NaN <= 0)."""
    import math

    if isinstance(node, dict):
        return [k for key, v in node.items() for k in _non_finite(v, f"{path}.{key}" if path else str(key))]
    if isinstance(node, list):
        return [k for i, v in enumerate(node) for k in _non_finite(v, f"{path}.{i}")]
    if isinstance(node, float) and not math.isfinite(node):
        return [f"config key '{path}': {node!r} is not a finite number"]
    return []


def _strict_integers(validator_class):
    """JSON Schema counts 1.0 as an integer; a seed, a pool size or a step count written 1.0 is refused
    here, at validation, rather than truncated or rejected when a job runs."""
    def is_integer(checker, instance):
        return isinstance(instance, int) and not isinstance(instance, bool)

    return jsonschema.validators.extend(
        validator_class, type_checker=validator_class.TYPE_CHECKER.redefine("integer", is_integer))


def _with_defaults(validator_class):
    """A validator that also fills ``default:`` values (as Snakemake's ``validate`` does)."""
    validator_class = _strict_integers(validator_class)
    validate_properties = validator_class.VALIDATORS["properties"]

    def set_defaults(validator, properties, instance, schema):
        if isinstance(instance, dict):
            for prop, subschema in properties.items():
                if "default" in subschema and prop not in instance:
                    instance[prop] = copy.deepcopy(subschema["default"])
        yield from validate_properties(validator, properties, instance, schema)

    return jsonschema.validators.extend(validator_class, {"properties": set_defaults})


def _key_path(error: jsonschema.ValidationError) -> str:
    parts = [str(p) for p in error.absolute_path]
    if error.validator == "additionalProperties" and isinstance(error.instance, dict):
        allowed = set(error.schema.get("properties", {}))
        extra = sorted(k for k in error.instance if k not in allowed)
        if extra:
            parts.append(extra[0])
    elif error.validator == "required":
        # message is "'x' is a required property"
        parts.append(error.message.split("'")[1])
    return ".".join(parts) if parts else "<top level>"


def _error_message(err: jsonschema.ValidationError) -> str:
    if err.validator == "additionalProperties":
        return f"unknown config key '{_key_path(err)}'"
    if err.validator == "required":
        return f"missing config key '{_key_path(err)}'"
    return f"config key '{_key_path(err)}': {err.message}"


def _number_from_text(text: str, expected) -> int | float | None:
    """``text`` as the number the schema expects (``expected``: its ``type``), or None."""
    kinds = expected if isinstance(expected, list) else [expected]
    try:
        if "integer" in kinds and text.strip().lstrip("+-").isdigit():
            return int(text)
        if "number" in kinds:
            return float(text)
    except ValueError:
        return None
    return None


def coerce_command_line_strings(config: dict) -> dict:
    """Turn strings into the numbers the schema expects there (in place), and return ``config``.

    Snakemake's ``--config key=value`` passes nested values as text (``--config 'loading={n_steps: 10}'``
    gives the string "10"); only a string where the schema wants a number or an integer, and that reads as
    one, is converted, so every other type error is still reported.
    """
    schema = load_schema()
    validator = _with_defaults(jsonschema.Draft202012Validator)(schema)
    for _ in range(1000):  # one conversion per pass; bounded
        for err in validator.iter_errors(copy.deepcopy(config)):
            if err.validator != "type" or not isinstance(err.instance, str) or not err.absolute_path:
                continue
            value = _number_from_text(err.instance, err.validator_value)
            if value is None:
                continue
            *parents, last = list(err.absolute_path)
            node = config
            for key in parents:
                node = node[key]
            node[last] = value
            break
        else:
            return config
    return config


def validate_config(config: dict) -> dict:
    """Validate ``config`` (in place: defaults are filled) and return it.

    Raises
    ------
    ConfigError
        naming every offending key, e.g. ``config key 'cases.foo.matrix': 'steel' is not one of ...``
        (several problems: one per line).
    """
    if not isinstance(config, dict):
        raise ConfigError(f"the configuration must be a mapping, got {type(config).__name__}")
    schema = load_schema()
    cls = _with_defaults(jsonschema.Draft202012Validator)
    errors = sorted(cls(schema).iter_errors(config), key=lambda e: list(map(str, e.absolute_path)))
    messages = list(dict.fromkeys(_non_finite(config) + [_error_message(e) for e in errors]))
    if messages:
        if len(messages) == 1:
            raise ConfigError(messages[0])
        raise ConfigError(f"{len(messages)} problems in the configuration:\n  - " + "\n  - ".join(messages))
    expand_sweeps(config)
    check_config(config)
    return config


def expand_sweeps(config: dict) -> None:
    """Add the cases (and meshes) of every ``sweeps`` entry to ``config`` (in place; idempotent)."""
    import itertools

    for name, sweep in config.get("sweeps", {}).items():
        key = f"sweeps.{name}"
        base = sweep["base"]
        if base not in config["cases"]:
            raise ConfigError(f"config key '{key}.base': unknown case '{base}'")
        keys = list(sweep["vary"])
        values = [sweep["vary"][k] for k in keys]
        if sweep.get("mode", "grid") == "zip":
            if len({len(v) for v in values}) != 1:
                raise ConfigError(f"config key '{key}.vary': mode zip needs lists of equal length")
            combos = list(zip(*values))
        else:
            combos = list(itertools.product(*values))
        base_case = config["cases"][base]
        for i, combo in enumerate(combos):
            case = {k: v for k, v in base_case.items() if k != "sweep"}
            case["sweep"] = name
            for k, v in zip(keys, combo):
                if k == "cell_fraction":
                    mesh = base_case.get("mesh")
                    if mesh is None:
                        raise ConfigError(f"config key '{key}.vary.cell_fraction': base case '{base}' has no mesh")
                    if mesh not in config["meshes"]:
                        raise ConfigError(f"config key 'cases.{base}.mesh': unknown mesh '{mesh}' (known: "
                                          f"{', '.join(sorted(config['meshes']))})")
                    if config["meshes"][mesh].get("geometry", "cell_in_box") != "cell_in_box":
                        raise ConfigError(f"config key '{key}.vary.cell_fraction': base case '{base}' is on mesh "
                                          f"'{mesh}' of geometry {config['meshes'][mesh]['geometry']}, which has no "
                                          "cell_fraction (vary its box_ratio with meshes of their own)")
                    mesh_name = f"{mesh}_c{round(1000 * v):03d}"
                    wanted = {"cell_fraction": v, "resolution": config["meshes"][mesh]["resolution"]}
                    have = config["meshes"].setdefault(mesh_name, wanted)
                    if have != wanted:  # two fractions that round to one name would share one mesh
                        raise ConfigError(
                            f"config key '{key}.vary.cell_fraction': the value {v!r} names its mesh '{mesh_name}', "
                            f"which already exists with cell_fraction {have['cell_fraction']!r} (resolution "
                            f"{have['resolution']!r}); mesh names keep the fraction to 0.001, so sweep values must "
                            "differ by at least that")
                    case["mesh"] = mesh_name
                else:
                    case[k] = v
            case_name = f"{name}_{i:03d}"
            existing = config["cases"].get(case_name)
            if existing is not None and existing.get("sweep") != name:
                raise ConfigError(f"config key '{key}': generated case '{case_name}' clashes with a case of `cases`")
            config["cases"][case_name] = case


def check_config(config: dict) -> None:
    """Cross-reference checks the schema cannot express."""
    resolutions = config.get("resolutions", {})
    for name, mesh in config["meshes"].items():
        if mesh["resolution"] not in resolutions:
            raise ConfigError(
                f"config key 'meshes.{name}.resolution': unknown resolution '{mesh['resolution']}' "
                f"(known: {', '.join(sorted(resolutions)) or 'none'})"
            )
        large = mesh.get("geometry", "cell_in_box") == "large_box"
        needed, other = ("box_ratio", "cell_fraction") if large else ("cell_fraction", "box_ratio")
        if needed not in mesh:
            raise ConfigError(f"missing config key 'meshes.{name}.{needed}' (required for geometry "
                              f"{mesh.get('geometry', 'cell_in_box')})")
        if other in mesh:
            raise ConfigError(f"config key 'meshes.{name}.{other}': only meaningful for geometry "
                              f"{'large_box' if other == 'box_ratio' else 'cell_in_box'}")
    for name, case in config["cases"].items():
        key = f"cases.{name}"
        mesh = case.get("mesh")
        continuum_no_cell = case["matrix"] != "network" and case["cell"] == "none"
        if mesh is None and not continuum_no_cell:
            raise ConfigError(f"missing config key '{key}.mesh' (required unless a continuum case has no cell)")
        if mesh is not None and mesh not in config["meshes"]:
            raise ConfigError(
                f"config key '{key}.mesh': unknown mesh '{mesh}' (known: {', '.join(sorted(config['meshes']))})"
            )
        if case["cell"] == "network" and case["matrix"] != "network":
            raise ConfigError(f"config key '{key}.cell': a network cell needs a network matrix")
        if case["cell"] != "network":
            for k in ("A_cell_nN", "cell_pressure", "K_cell_kPa"):
                if k in case:
                    raise ConfigError(f"config key '{key}.{k}': only meaningful for cell: network")
        if case["matrix"] != "network":
            for k in ("A_matrix_nN", "eq5_correction", "B", "fiber_volume_fraction", "bending_scale"):
                if k in case:
                    raise ConfigError(f"config key '{key}.{k}': only meaningful for matrix: network")
        if case.get("bending_scale", 0) != 0 and case.get("eq5_correction", False):
            # Eq. (5)'s Q integrates the fibers' axial forces at the crossings (netfem.rve.crossings), not the springs'
            raise ConfigError(f"config key '{key}.bending_scale': crosslink bending is not implemented together "
                              "with eq5_correction (the correction counts only the fibers' axial forces)")
        if "eq5_macro_length_um" in case and not case.get("eq5_correction", False):
            raise ConfigError(f"config key '{key}.eq5_macro_length_um': only meaningful with eq5_correction: true")
        if case.get("eq5_correction", False) and "eq5_macro_length_um" not in case:
            # the paper gives no macroscopic length; at the library default (20 um, l/L ~ 3.4) the staggered
            # Eq. (5) force has no stable state beyond ~4 % strain (README), so a study must choose it
            raise ConfigError(f"missing config key '{key}.eq5_macro_length_um' (required with eq5_correction: "
                              "true: the macroscopic unit length in um, e.g. 5.0; README, Reproduction notes)")
        _check_case_loading(key, case, config)
        pressure = case.get("cell_pressure", "none")
        if pressure == "bulk" and "K_cell_kPa" not in case:
            raise ConfigError(f"missing config key '{key}.K_cell_kPa' (required for cell_pressure: bulk)")
        if pressure != "bulk" and "K_cell_kPa" in case:
            raise ConfigError(f"config key '{key}.K_cell_kPa': only meaningful for cell_pressure: bulk")
    for i, name in enumerate(config.get("request", [])):
        if name not in config["cases"]:
            raise ConfigError(f"config key 'request[{i}]': unknown case '{name}'")
    study_kind(config)
    calibration = config.get("fiber", {}).get("calibration")
    if calibration is not None:
        check_calibration(config, calibration)


#: The kinds of study, each with its own analysis (claims, statistics, figures): ``paper`` (the paper's
#: uniaxial stretch, netfem.analysis.claims) and ``contraction`` (a contracting cell, docs/contraction-study,
#: netfem.analysis.contraction_findings).
STUDY_KINDS = ("paper", "contraction")


def study_kind(config: dict) -> str:
    """The kind of study the ``cases`` of ``config`` (sweep-generated ones included) make: ``paper`` when every
    case is stretched uniaxially, ``contraction`` when none is. ConfigError naming the cases of both kinds
    otherwise: the two analyses answer different questions of different loadings, and one study's claims,
    statistics and figures are one kind's, so a study mixing them would lose half its cases silently."""
    loadings = {name: case.get("loading", "uniaxial") for name, case in config.get("cases", {}).items()}
    uniaxial = [name for name, loading in loadings.items() if loading == "uniaxial"]
    other = [name for name, loading in loadings.items() if loading != "uniaxial"]
    if uniaxial and other:
        raise ConfigError(f"config key 'cases': cases {', '.join(uniaxial)} are stretched uniaxially (the paper's "
                          f"study) and cases {', '.join(other)} load a contracting cell (a contraction study); a "
                          "study is one or the other (each has its own analysis): put them in two configurations")
    return "paper" if uniaxial or not other else "contraction"


#: the case keys each loading reads beyond the study's load steps (and which cells it takes)
LOADING_KEYS = {"uniaxial": (), "cell_contraction": ("contraction", "outer"), "active_cell": ("active_stress_kPa", "outer")}


def _check_case_loading(key: str, case: dict, config: dict) -> None:
    """A case's loading and its cell: cell_contraction pulls a rigid cell in, active_cell loads a deformable
    (network or Hookean) cell; a Hookean cell needs its moduli and a continuum matrix."""
    loading = case.get("loading", "uniaxial")
    for k in ("contraction", "active_stress_kPa", "outer"):
        if k in case and k not in LOADING_KEYS[loading]:
            raise ConfigError(f"config key '{key}.{k}': only meaningful for loading "
                              f"{' or '.join(n for n, keys in LOADING_KEYS.items() if k in keys)}")
    required = {"cell_contraction": "contraction", "active_cell": "active_stress_kPa"}.get(loading)
    if required is not None and required not in case:
        raise ConfigError(f"missing config key '{key}.{required}' (required for loading {loading})")
    if loading == "cell_contraction" and case["cell"] != "rigid":
        raise ConfigError(f"config key '{key}.cell': loading cell_contraction moves a rigid cell's surface; the "
                          f"case has cell {case['cell']}")
    if loading == "active_cell" and case["cell"] not in ("network", "hookean"):
        raise ConfigError(f"config key '{key}.cell': loading active_cell needs a deformable cell (network or "
                          f"hookean); the case has cell {case['cell']}")
    if loading == "active_cell" and case.get("cell_pressure", "none") != "none":
        raise ConfigError(f"config key '{key}.cell_pressure': an active cell's pressure is prescribed (p = -T_a); "
                          "it cannot also be solved for")
    if loading != "uniaxial" and "mesh" in case:
        mesh = config["meshes"].get(case["mesh"], {})
        if mesh.get("geometry", "cell_in_box") != "large_box":
            log.warning("case %s: loading %s on mesh '%s' of geometry cell_in_box: the unit cube's faces are "
                        "close to the cell (use a large_box mesh for the far field)", key, loading, case["mesh"])
    hookean = case["cell"] == "hookean"
    for k in ("G_cell_kPa", "nu_cell"):
        if hookean and k not in case:
            raise ConfigError(f"missing config key '{key}.{k}' (required for cell: hookean)")
        if not hookean and k in case:
            raise ConfigError(f"config key '{key}.{k}': only meaningful for cell: hookean")
    if hookean and case["matrix"] == "network":
        raise ConfigError(f"config key '{key}.cell': a Hookean cell in a network matrix is not implemented (the "
                          "FE² solver takes network or rigid cells)")


def check_calibration(config: dict, calibration: dict) -> None:
    """The fiber-scale calibration (``fiber.calibration``): a finite positive target, a strain that
    ends a load step, an acellular network case that takes the study's φ."""
    import math

    key = "fiber.calibration"
    target = calibration["target_tangent_modulus_kPa"]
    if not (math.isfinite(target) and target > 0):
        raise ConfigError(f"config key '{key}.target_tangent_modulus_kPa': must be a positive finite modulus "
                          f"in kPa, got {target!r}")
    at = calibration["at_strain"]
    final = float(config["loading"]["final_stretch"]) - 1.0
    n_steps = int(config["loading"]["n_steps"])
    if not math.isfinite(at) or not (0 < at <= final * (1 + 1e-12)):
        raise ConfigError(f"config key '{key}.at_strain': {at!r} is outside the loading path (0, {final:g}]")
    from netfem.study.calibration import load_step_of_strain  # the criterion `netfem calibrate` applies

    try:
        load_step_of_strain(final * np.arange(n_steps + 1) / n_steps, at)
    except ValueError:
        raise ConfigError(f"config key '{key}.at_strain': {at:g} is not the strain of a load step "
                          f"(steps of {final / n_steps:g} up to {final:g}): the tangent needs the step ending "
                          "there") from None
    case = calibration["case"]
    if case not in config["cases"]:
        raise ConfigError(f"config key '{key}.case': unknown case '{case}' (known: "
                          f"{', '.join(sorted(config['cases']))})")
    c = config["cases"][case]
    if c["matrix"] != "network" or c["cell"] != "none":
        raise ConfigError(f"config key '{key}.case': '{case}' must be an acellular network case "
                          f"(matrix: network, cell: none), it has matrix {c['matrix']}, cell {c['cell']}")
    if "fiber_volume_fraction" in c:
        raise ConfigError(f"config key 'cases.{case}.fiber_volume_fraction': the calibration case takes the "
                          "study's calibrated φ; remove the key or calibrate with another case")
    if c.get("eq5_correction", False):
        # the Eq. (5) force scales with l/L, and L with φ^(-1/2): its equilibrium is not proportional to φ
        raise ConfigError(f"config key 'cases.{case}.eq5_correction': the calibration case must not use the Eq. (5) "
                          "correction (its stresses would not scale with φ, which the calibration rests on)")
    if c.get("bending_scale", 0) != 0:
        # the springs' stiffness k_p / (A L) is proportional to φ (netfem.rve.bending): the equilibrium moves with φ
        raise ConfigError(f"config key 'cases.{case}.bending_scale': the calibration case must be the paper's truss "
                          "(with bending its stresses would not scale with φ, which the calibration rests on)")


def load_config(path: str | Path) -> dict:
    """Read a YAML configuration file and validate it."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"configuration file not found: {path}")
    note_input(path, "configuration")
    config = load_yaml(path)
    try:
        return validate_config(config)
    except ConfigError as err:
        raise ConfigError(f"{path}: {err}") from None


def _merge(into: dict, update: dict) -> dict:
    """``update`` merged into ``into`` recursively (in place), as Snakemake merges config files."""
    for key, value in update.items():
        if isinstance(value, dict) and isinstance(into.get(key), dict):
            _merge(into[key], value)
        else:
            into[key] = copy.deepcopy(value)
    return into


def workflow_config(configfiles: list, overrides: dict | None = None) -> dict:
    """The workflow's configuration, read exactly as ``netfem ... --config`` reads one file.

    Snakemake has read ``configfiles`` already, with its own YAML loader (YAML 1.1: ``1e-3`` is text, ``on``
    is true, a key given twice keeps the last value). The Snakefile replaces that reading with this one:
    each file through :func:`load_yaml`, merged in order as Snakemake merges them, then the
    ``--config key=value`` ``overrides`` (whose nested values Snakemake passes as text: a string where the
    schema wants a number becomes that number), then validated. Errors name the file.
    """
    config: dict = {}
    for path in configfiles:
        document = load_yaml(path)
        if not isinstance(document, dict):
            raise ConfigError(f"{path}: the configuration must be a mapping, got {type(document).__name__}")
        _merge(config, document)
    if overrides:
        _merge(config, coerce_command_line_strings(copy.deepcopy(dict(overrides))))
    try:
        return validate_config(config)
    except ConfigError as err:
        where = ", ".join(map(str, configfiles)) + (" with --config overrides" if overrides else "")
        raise ConfigError(f"{where}: {err}") from None
