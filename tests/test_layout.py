"""netfem.study.layout is where every file of a study lives: the workflow declares no path that is not one
of its patterns, the commands default to its paths, it round-trips a run's case and seed, and the
figures' registry (which figures a study makes) covers every figure that `netfem figures` writes."""

import ast
import re
from pathlib import Path

import pytest
from workflow_copy import copy_workflow, dry_run

from netfem.analysis.figures.registry import FIGURES, figures_for
from netfem.study import layout
from netfem.study.cases import case_seeds, requested_cases
from netfem.study.config import load_config

REPO = Path(__file__).resolve().parents[1]
RULES = ("mesh", "network_pool", "pool_stats", "numba_cache", "calibration_run", "calibrate", "run_case",
         "aggregate", "statistics", "figures", "claims")

#: Every pattern of the layout, its wildcards named (what the dry run's paths must be instances of).
PATTERNS = {
    "mesh": [layout.mesh("{mesh}", ext) for ext in ("msh", "vtu")],
    "pool": [layout.pool("{seed}")],
    "pool_stats": [layout.pool_stats(ext) for ext in ("png", "json")],
    "numba_cache": [layout.numba_cache()],
    "calibration_run": [layout.calibration_run("{case}", "{seed}")],
    "fiber_scale": [layout.fiber_scale()],
    "run": [layout.run("{case}", "{seed}", ext) for ext in ("nc", "xdmf")],
    "study": [layout.study()],
    "statistics": [layout.statistics(role) for role in layout.STATISTICS_FILES],
    "figure": [layout.figure("{figure}", ext) for ext in layout.FIGURE_FORMATS],
    "claims": [layout.claims()],
    "log": [layout.log("{rule}"), layout.log("{rule}", "{job}")],
    "benchmark": [layout.benchmark("{rule}"), layout.benchmark("{rule}", "{job}")],
}


def _regex(pattern: str) -> re.Pattern:
    """A layout pattern as a regex: each {wildcard} one path component (a job's name may hold several)."""
    parts = re.split(r"\{(\w+)\}", pattern)
    return re.compile("".join(re.escape(p) if i % 2 == 0 else f"(?P<{p}>{'.+' if p == 'job' else '[^/]+'})"
                              for i, p in enumerate(parts)))


def _which_pattern(relative: str) -> tuple[str, dict] | None:
    for kind, patterns in PATTERNS.items():
        for pattern in patterns:
            match = _regex(pattern).fullmatch(relative)
            if match:
                return kind, match.groupdict()
    return None


@pytest.fixture(scope="module")
def ci_dry_run(tmp_path_factory):
    """The files every job of the reduced study's dry run declares (outputs, logs, benchmarks), relative to
    its results directory."""
    proc = dry_run(copy_workflow(tmp_path_factory.mktemp("layout-dry-run")), "config/ci.yaml")
    assert proc.returncode == 0, proc.stderr[-3000:]
    cfg = load_config(REPO / "config" / "ci.yaml")
    results = cfg["results_dir"] + "/"
    declared = set()
    for line in (proc.stdout + proc.stderr).splitlines():
        key, _, value = line.strip().partition(": ")
        if key in ("output", "log", "benchmark"):
            for path in value.split(", "):
                assert path.startswith(results), path
                declared.add(path[len(results):])
    assert declared
    return cfg, declared


@pytest.mark.slow
def test_every_path_the_workflow_declares_is_a_layout_path(ci_dry_run):
    cfg, declared = ci_dry_run
    seen = set()
    for path in sorted(declared):
        found = _which_pattern(path)
        assert found is not None, f"{path}: not a path of netfem.study.layout"
        kind, wildcards = found
        seen.add(kind)
        if "figure" in wildcards:
            assert wildcards["figure"] in FIGURES, path
        if "rule" in wildcards:
            assert wildcards["rule"] in RULES, path
        if "case" in wildcards:
            assert wildcards["case"] in cfg["cases"] and int(wildcards["seed"]) in cfg["seeds"], path
    # and the layout has no pattern the reduced study (which exercises every rule) leaves unused
    assert seen == set(PATTERNS)
    # the figures declared are the ones the registry says the requested cases support
    figures = {_which_pattern(p)[1]["figure"] for p in declared if _which_pattern(p)[0] == "figure"}
    assert figures == set(figures_for(cfg, requested_cases(cfg)))


@pytest.mark.slow
def test_every_run_of_the_plan_is_declared_where_the_layout_puts_it(ci_dry_run):
    cfg, declared = ci_dry_run
    for case in requested_cases(cfg):
        for seed in case_seeds(cfg, case):
            assert layout.run(case, seed) in declared
            assert layout.log("run_case", layout.run_name(case, seed)) in declared
    for seed in cfg["seeds"]:
        assert layout.pool(seed) in declared


def test_a_run_path_gives_back_its_case_and_seed():
    cfg = load_config(REPO / "config" / "config.yaml")
    for results in ("results", "results/ci", "/abs/dir"):
        for case in cfg["cases"]:
            for seed in (1, 3, 12):
                for path in (layout.under(results, layout.run(case, seed)), layout.calibration_run(case, seed)):
                    assert layout.parse_run(path) == (case, seed), path
                    assert layout.run_seed(path) == seed
    for other in ("runs/a/seed-1.xdmf", "seed-1.nc", "runs/a/seed-x.nc", layout.pool(1), layout.study()):
        assert layout.parse_run(other) is None, other
    assert layout.run_seed("seed-7.nc") == 7  # a run file's name alone still names its seed


def test_the_files_beside_a_run_and_the_analysis_reader_use_the_layout():
    from netfem.analysis.dataset import run_file
    from netfem.study.checkpoint import checkpoint_path

    run = Path(layout.under("results", layout.run("c", 2)))
    assert run_file(Path("results"), "c", 2) == run
    assert layout.paraview_series(run) == Path(layout.under("results", layout.run("c", 2, "xdmf")))
    assert checkpoint_path(run) == layout.checkpoint(run) == run.with_name("seed-2.nc.checkpoint.npz")


def test_the_figure_registry_covers_every_figure_netfem_figures_writes():
    from netfem.cli import build_parser

    # the paper's study and the contraction study make every figure netfem figures can make, and none of the
    # other's; the reduced ones a subset of their full study's
    made = {}
    for name in ("config.yaml", "ci.yaml", "contraction.yaml", "ci-contraction.yaml"):
        cfg = load_config(REPO / "config" / name)
        made[name] = set(figures_for(cfg, requested_cases(cfg)))
    assert made["config.yaml"] | made["contraction.yaml"] == set(FIGURES)
    assert not made["config.yaml"] & made["contraction.yaml"]
    assert made["ci.yaml"] <= made["config.yaml"] and made["ci-contraction.yaml"] <= made["contraction.yaml"]
    assert made["contraction.yaml"] == {"fig_contraction_profiles", "fig_contraction_alignment",
                                        "fig_contraction_stress", "fig_contraction_traction"}
    # `netfem figures --only` offers exactly the registry's names, and each can go into the report
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices["figures"]
    only = next(a for a in sub._actions if a.dest == "only")
    assert set(only.choices) == set(FIGURES)
    for name in FIGURES:
        assert (REPO / "workflow" / "report" / f"{name}.rst").is_file(), name


def test_the_commands_default_to_layout_paths():
    from netfem.cli import build_parser

    parser = build_parser()
    under = lambda relative: layout.under(layout.DEFAULT_RESULTS, relative)
    assert parser.parse_args(["aggregate"]).out is None       # RESULTS/study.nc, RESULTS the config's results_dir
    assert parser.parse_args(["claims"]).out == under(layout.claims())
    assert parser.parse_args(["claims"]).study == under(layout.study())
    assert parser.parse_args(["stats"]).out_dir == under(layout.STATISTICS)
    assert parser.parse_args(["figures"]).out_dir == under(layout.FIGURES)
    assert parser.parse_args(["pool-stats", "p.nc"]).out == under(layout.pool_stats("png"))
    assert str(parser.parse_args(["mesh", "--name", "m", "--cell-fraction", "0.1", "--n", "2", "--m", "1",
                                  "--k", "3"]).out_dir) == under(layout.MESHES)


# What a results path looks like when spelled by hand: the names layout.py owns (a file name with one of the
# study's extensions, a pool or seed stem, a directory of the results), in a literal without its {fields}.
SPELLED = re.compile(r"\w\.(nc|msh|vtu|xdmf|tsv|log|json|csv|md|png|pdf)\b|(?<![\w-])(pool|seed)-(?![a-z])"
                     r"|network_pools|(^|/)(runs|meshes|networks|logs|benchmarks|calibration"
                     r"|statistics|figures)/")


def _spells_a_path(literal: str) -> bool:
    return SPELLED.search(re.sub(r"\{[^{}]*\}", "", literal)) is not None


def _code_strings(path: Path) -> list[tuple[int, str]]:
    """String constants of a Python file, docstrings left out (they document usage)."""
    tree = ast.parse(path.read_text())
    docstrings = {id(node.body[0].value) for node in ast.walk(tree)
                  if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef)) and node.body
                  and isinstance(node.body[0], ast.Expr) and isinstance(node.body[0].value, ast.Constant)}
    return [(n.lineno, n.value) for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docstrings]


def test_no_path_is_spelled_outside_the_layout():
    """The rules, the commands (but rve, which writes no study file) and the study reader name files only
    through netfem.study.layout."""
    offending = []
    for smk in [REPO / "workflow" / "Snakefile", *sorted((REPO / "workflow" / "rules").glob("*.smk"))]:
        for k, line in enumerate(smk.read_text().splitlines(), 1):
            code = line.split("#", 1)[0]
            for literal in re.findall(r"\"[^\"]*\"|'[^']*'", code):
                if _spells_a_path(literal):
                    offending.append(f"{smk.relative_to(REPO)}:{k}: {literal}")
    sources = [p for p in sorted((REPO / "src" / "netfem" / "commands").glob("*.py")) if p.name != "rve.py"]
    for source in sources + [REPO / "src" / "netfem" / "analysis" / "dataset.py"]:
        for k, text in _code_strings(source):
            if _spells_a_path(text):
                offending.append(f"{source.relative_to(REPO)}:{k}: {text!r}")
    assert not offending, "\n".join(offending)
