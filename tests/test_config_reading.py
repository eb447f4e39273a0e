"""One reading of a configuration file for every entry point (netfem.study.config_yaml).

What a reading must give is fixed by the YAML specifications: YAML 1.2's core schema reads ``1e-3`` as
the float 0.001 (a float needs no dot), YAML 1.1 (PyYAML) as text; 1.1 reads ``on``/``yes``/``no``/``off``
as booleans, ``012`` as octal 10, ``1:30`` as 90 (base 60), ``1_000`` as 1000, ``0b101`` as 5 and
``2026-12-22`` as a date, where 1.2 reads text or another number. A scalar the two versions read apart is
refused, naming the line; the floats are read as 1.2 reads them. ``netfem ... --config`` and Snakemake
must then accept and refuse the same files, with the same values.
"""

import subprocess
from pathlib import Path

import pytest
import yaml
from workflow_copy import SNAKEMAKE, copy_workflow

from netfem.study.config import ConfigError, load_config, validate_config, workflow_config
from netfem.study.config_yaml import load_yaml

REPO = Path(__file__).resolve().parents[1]
CI_TEXT = (REPO / "config" / "ci.yaml").read_text()


def _read(tmp_path, text: str, name="c.yaml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return load_yaml(path)


@pytest.mark.parametrize("text, value", [
    ("x: 1e-3", 0.001),       # YAML 1.2 float without a dot
    ("x: 2E5", 200000.0),
    ("x: -1.5e+2", -150.0),
    ("x: 1.0e3", 1000.0),     # PyYAML's 1.1 resolver wants a signed exponent
    ("x: .5", 0.5),
    ("x: 10", 10),            # still an int
    ("x: 0", 0),
    ("x: -7", -7),
    ("x: 0x1F", 31),          # hex: the same in 1.1 and 1.2
    ("x: true", True),
    ("x: False", False),
    ("x: '1e-3'", "1e-3"),    # quoted: text in both
    ("x: 'on'", "on"),
    ("x: on_off", "on_off"),
], ids=lambda v: repr(v))
def test_numbers_and_flags_read_as_yaml_1_2_reads_them(text, value, tmp_path):
    got = _read(tmp_path, text)["x"]
    assert got == value and type(got) is type(value), (text, got)


@pytest.mark.parametrize("text, reading", [
    ("cases:\n  on: {matrix: linear, cell: none}\n", "the boolean True"),   # a case named on
    ("x: yes\n", "the boolean True"),
    ("x: Off\n", "the boolean False"),
    ("x: 012\n", "the octal number 10"),
    ("x: 1_000\n", "digit separators"),
    ("x: 1_000.5\n", "digit separators"),
    ("x: 1:30\n", "base-60"),
    ("x: 0b101\n", "binary"),
    ("x: 2026-12-22\n", "a date"),
], ids=["case named on", "yes", "Off", "leading zero", "int underscores", "float underscores", "base 60", "binary",
        "date"])
def test_scalars_yaml_1_1_and_1_2_read_apart_are_refused_naming_the_line(text, reading, tmp_path):
    with pytest.raises(ConfigError) as err:
        _read(tmp_path, "# a config\n" + text)
    message = str(err.value)
    assert reading in message and "YAML 1.1" in message and str(tmp_path / "c.yaml") in message, message
    assert f"line {1 + text.count(chr(10))}" in message or "line 2" in message, message


def test_a_merge_key_merges_and_may_be_overridden(tmp_path):
    """YAML's merge key: the explicit key wins over the merged one (not a duplicate); a key given twice is."""
    text = ("base: &b {matrix: network, cell: rigid, mesh: m}\n"
            "case: {<<: *b, mesh: n}\n")
    assert _read(tmp_path, text)["case"] == {"matrix": "network", "cell": "rigid", "mesh": "n"}
    with pytest.raises(ConfigError, match=r"duplicate key 'mesh' \(lines 3 and 4\)"):
        _read(tmp_path, "base: &b {mesh: m}\ncase:\n  mesh: n\n  mesh: o\n  <<: *b\n")


def test_a_merge_of_a_scalar_is_an_error_naming_the_file_and_line(tmp_path):
    with pytest.raises(ConfigError) as err:
        _read(tmp_path, "seeds: [1]\ncase:\n  <<: 5\n")
    message = str(err.value)
    assert "not valid YAML" in message and "merging" in message and "line 3" in message, message


def test_a_file_that_is_not_utf8_is_named_with_its_byte_offset(tmp_path):
    path = tmp_path / "latin1.yaml"
    data = b"seeds: [1]\n# stretch \xe9\n"  # Latin-1 e-acute: not UTF-8
    path.write_bytes(data)
    with pytest.raises(ConfigError) as err:
        load_yaml(path)
    assert str(err.value) == f"{path}: not UTF-8 text: byte 0xe9 at offset 21 (line 2); save the file as UTF-8"


@pytest.mark.parametrize("key, text", [
    ("seeds.0", "seeds: [1.0]"),
    ("loading.n_steps", "loading: {final_stretch: 1.1, n_steps: 20.0}"),
    ("network.pool_size", "network: {pool_size: 4.0}"),
    ("resolutions.coarse.n", "resolutions: {coarse: {n: 2.0, m: 1, k: 3}}"),
], ids=["seed", "steps", "pool size", "mesh divisions"])
def test_an_integer_written_as_a_float_is_refused_at_validation(key, text, tmp_path):
    """JSON Schema counts 1.0 as an integer; a config's counts must be written as integers."""
    config = yaml.safe_load(CI_TEXT)
    config.update(yaml.safe_load(text))
    with pytest.raises(ConfigError, match=rf"config key '{key}': .* is not of type 'integer'"):
        validate_config(config)


def test_sweep_values_that_name_one_mesh_are_refused_naming_both():
    config = yaml.safe_load(CI_TEXT)
    base = next(n for n, c in config["cases"].items() if c.get("mesh") and c["cell"] == "rigid")
    config["sweeps"] = {"frac": {"base": base, "vary": {"cell_fraction": [0.05, 0.0504]}}}
    with pytest.raises(ConfigError) as err:
        validate_config(config)
    message = str(err.value)
    assert "sweeps.frac.vary.cell_fraction" in message and "0.0504" in message and "0.05 " in message, message
    config["sweeps"]["frac"]["vary"]["cell_fraction"] = [0.05, 0.051]  # 0.001 apart: two meshes
    validate_config(config)


def _with_dotless_tolerance(path: Path) -> Path:
    """The CI config with ``network.short_fiber_tol: 2e-3`` (text PyYAML alone would read as a string)."""
    config = yaml.safe_load(CI_TEXT)
    config.setdefault("network", {})["short_fiber_tol"] = "__TOL__"
    path.write_text(yaml.safe_dump(config).replace("__TOL__", "2e-3"))
    return path


def test_the_workflow_reading_is_the_command_reading(tmp_path):
    """workflow_config (the Snakefile's) and load_config (`netfem --config`) give the same dict for one file."""
    path = _with_dotless_tolerance(tmp_path / "c.yaml")
    assert workflow_config([str(path)]) == load_config(path)
    assert load_config(path)["network"]["short_fiber_tol"] == 0.002
    assert workflow_config([str(path)], {"seeds": ["2"]})["seeds"] == [2]  # --config text, coerced


def _snakemake_dry_run(tmp_path, configfile: Path):
    copy_workflow(tmp_path)
    target = f"{yaml.safe_load(CI_TEXT)['results_dir']}/networks/pool-1.nc"
    return subprocess.run([str(SNAKEMAKE), target, "-n", "-p", "-j1", "--configfile", configfile.name],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)


def _netfem_reads(path: Path) -> tuple[int, str]:
    proc = subprocess.run([str(SNAKEMAKE.parent / "netfem"), "run", "--config", str(path), "--case", "nowhere",
                           "--seed", "1"], capture_output=True, text=True, timeout=120)
    return proc.returncode, proc.stdout + proc.stderr


def test_snakemake_and_netfem_read_a_dotless_float_alike(tmp_path):
    """`short_fiber_tol: 2e-3` is 0.002 for both: Snakemake passes it to `netfem pool`, and `netfem run
    --config` gets past the configuration (to the unknown case, which is the next thing it checks)."""
    path = _with_dotless_tolerance(tmp_path / "c.yaml")
    proc = _snakemake_dry_run(tmp_path, path)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-2000:]
    assert "--short-fiber-tol 0.002 " in proc.stdout + proc.stderr
    rc, out = _netfem_reads(path)
    assert rc == 2 and "unknown case 'nowhere'" in out, out[-2000:]


@pytest.mark.parametrize("change, message", [
    (lambda t: t + "\nextra:\n  on: 1\n", "'on' is read by YAML 1.1 as the boolean True"),
    (lambda t: t.replace("seeds: [1", "seeds: [1.0", 1), "is not of type 'integer'"),
], ids=["a key named on", "a seed written 1.0"])
def test_snakemake_and_netfem_refuse_alike(change, message, tmp_path):
    assert "seeds: [1" in CI_TEXT
    path = tmp_path / "c.yaml"
    path.write_text(change(CI_TEXT))
    proc = _snakemake_dry_run(tmp_path, path)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0 and message in out and "c.yaml" in out, out[-2000:]
    assert not (tmp_path / "results").exists()
    rc, out = _netfem_reads(path)
    assert rc == 2 and message in out and "c.yaml" in out, out[-2000:]
