"""Copy a finished paper study into docs/paper-study and write the before/after table of the calibration.

    .venv/bin/python tools/paper_study_docs.py RESULTS [--docs docs/paper-study]

Copies RESULTS/claims.md, RESULTS/statistics/statistics.md, RESULTS/calibration/fiber_scale.json and every
RESULTS/figures/*.png into the docs folder, and writes ``calibration.md``: the derived φ and L, the
calibrated acellular composite's tangent modulus at the target strain (mean ± sd over the seeds), and σ11
and ν* at each case's final step (mean ± sd over the seeds) of every case beside the means of the uncalibrated
study (``uncalibrated.md``), with the ratio of the stresses and, where the case's equilibrium does not depend
on the stress scale (every element a network, no cell modulus in kPa), the ratio the scaling identity predicts,
φ / φ_ref, and the identity checked run by run on the reference case, which the study ran at both
scales; ``cost.md``, the RVE work, CPU and memory per case (``benchmarks/study_cost.py``); and
``figures.md``, every figure with its caption from the workflow's report; ``data/``, the reduced study data the
claims, statistics and figures are made from again without a rerun (``netfem.analysis.reduced``); and the
generated findings blocks of docs/paper-study/README.md and the repository's README
(``netfem.analysis.findings_summary``). Every input is read before anything is replaced; each file is written
atomically. The rest of the narrative of docs/paper-study/README.md stays hand-written.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
from pathlib import Path

import numpy as np
import xarray as xr

from netfem.analysis.findings_summary import read_claims, replace_block
from netfem.analysis.reduced import reduced_data, write_reduced_data
from netfem.io import atomic_path

REPO = Path(__file__).resolve().parents[1]


def _study_cost():
    """benchmarks/study_cost.py as a module (benchmarks/ is not a package)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("study_cost", Path(__file__).resolve().parents[1] / "benchmarks"
                                                  / "study_cost.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def figure_gallery(pngs: list[Path], report: Path) -> str:
    """Markdown: every figure (by file name, beside the page) with the caption the Snakemake report gives it
    (``report/<name>.rst``: what is plotted, what is averaged and over what)."""
    lines = ["# The study's figures", "",
             "Each with the caption of the workflow's report (`workflow/report/<name>.rst`).", ""]
    for png in pngs:
        caption = report / f"{png.stem}.rst"
        text = " ".join(caption.read_text().split()) if caption.exists() else "(no caption in the report)"
        # reStructuredText to Markdown for what the captions use: ``literal`` and a bare * (ν*, "* marks p")
        text = text.replace("``", "`").replace("*", "\\*")
        lines += [f"## {png.stem}", "", f"![{png.stem}]({png.name})", "", text, ""]
    return "\n".join(lines)


def _uncalibrated(path: Path) -> dict[str, tuple[float, float]]:
    """{case: (σ11 mean, ν* mean)} from the table of uncalibrated.md."""
    out = {}
    for line in path.read_text().splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) >= 3 and re.match(r"^[a-z0-9_]+$", cells[0]) and cells[0] != "case":
            out[cells[0]] = (float(cells[1].split()[0]), float(cells[2].split()[0]))
    return out


def final_values(ds: xr.Dataset, case: str) -> tuple[np.ndarray, np.ndarray]:
    """σ11 (kPa) and ν* of ``case`` at its last step (the last one any seed reached; steps are NaN-padded to
    the study's longest path) → two arrays, one value per seed that reached it (so one strain for all)."""
    sig = ds["composite_stress_11"].sel(case=case).values  # (seed, step)
    nu = ds["composite_poisson_ratio"].sel(case=case).values
    reached = np.flatnonzero(np.isfinite(sig).any(axis=0))
    if reached.size == 0 or reached[-1] == 0:  # step 0 alone is the undeformed state, not a result
        return np.empty(0), np.empty(0)
    last = reached[-1]
    keep = np.isfinite(sig[:, last])
    return sig[keep, last], nu[keep, last]


def scales_with_phi(ds: xr.Dataset, case: str, phi: float) -> bool:
    """Whether the case's equilibrium is independent of the stress scale, so that its stresses scale with the
    calibrated φ exactly: every element a network (or a rigid or no cell in a network matrix), no pressure law
    with a modulus of its own (``bulk``, K_c in kPa), no Eq. (5) body force (∝ φ^1.5: its length is relative
    to the RVE edge) and the calibrated φ itself (a case with a φ of its own is not calibrated)."""
    c = ds.sel(case=case)
    return (str(c["matrix"].values) == "network" and str(c["cell_model"].values) in ("network", "rigid", "none")
            and str(c["pressure_model"].values) != "bulk" and not bool(c["eq5_correction"].values)
            and bool(np.isclose(float(c["fiber_volume_fraction"].values), phi, rtol=1e-9)))


def _mean_sd(x: np.ndarray, digits: int) -> str:
    if x.size == 0:
        return "–"
    return f"{x.mean():.{digits}g}" + (f" ± {x.std(ddof=1):.2g}" if x.size > 1 else "")


def calibration_table(record: dict, ds: xr.Dataset, before: dict[str, tuple[float, float]]) -> str:
    """Markdown: the calibration's φ, L and reference modulus, and σ11 and ν* of every case at its final step
    (mean ± sd over the seeds) beside the uncalibrated study's means ``before`` ({case: (σ11, ν*)}), with the
    ratio of the stresses and, for the cases whose equilibrium does not depend on the scale, the ratio the
    scaling identity predicts (φ / φ_ref; a rerun at another code revision may differ by its solver moves)."""
    ratio_expected = record["fiber_volume_fraction"] / record["reference_volume_fraction"]
    ref = record["reference_case"]
    lines = [
        "# The calibration of the network's stress scale, and what it changed", "",
        f"φ = {record['fiber_volume_fraction']:.5g} (reference {record['reference_volume_fraction']:g}; "
        f"r_f = {record['fiber_radius_nm']:g} nm), RVE edge L = {record.get('rve_edge_um', float('nan')):.3g} µm "
        f"(was {record.get('rve_edge_reference_um', float('nan')):.3g} µm): `{ref}` at φ_ref had a tangent modulus "
        f"at {record['at_strain']:g} strain of {record['reference_tangent_modulus_mean_kPa']:.4g} ± "
        f"{record['reference_tangent_modulus_sd_kPa']:.3g} kPa (mean ± sd over seeds "
        f"{', '.join(str(s) for s in record['reference_tangent_modulus_kPa'])}); target "
        f"{record['target_tangent_modulus_kPa']:g} kPa.", "",
        f"σ11 and ν* at the case's final step, mean ± sd over the seeds (n), beside the means of the study "
        f"before the calibration ([`uncalibrated.md`](uncalibrated.md)). For a case whose every element is a network, "
        f"whose cell has no modulus of its own in kPa and without the Eq. (5) body force the equilibrium does not "
        f"depend on the stress scale, so its stress ratio is predicted: φ / φ_ref = {ratio_expected:.5g}, and its "
        f"ν* should not move.", "",
        "| case | n | σ11 before (kPa) | σ11 after (kPa) | after / before | predicted | ν* before | ν* after |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for case in ds["case"].values:
        case = str(case)
        s_after, n_after = final_values(ds, case)
        predicted = f"{ratio_expected:.4g}" if scales_with_phi(ds, case, record["fiber_volume_fraction"]) else "–"
        b = before.get(case)
        ratio = f"{s_after.mean() / b[0]:.4g}" if b and s_after.size else "–"
        lines.append(f"| {case} | {s_after.size} | {f'{b[0]:.4g}' if b else '–'} | {_mean_sd(s_after, 4)} | {ratio} "
                     f"| {predicted} | {f'{b[1]:.4g}' if b else '–'} | {_mean_sd(n_after, 4)} |")
    return "\n".join(lines) + "\n"


ROUND_OFF = 1e-9  # relative: a calibrated run that follows its reference run's path agrees to ~1e-12
GP_OFF = (1e-4, 1e-2)  # a Gauss point off by the second of the step's largest stress is on another branch


def identity_check(res: Path, record: dict) -> str:
    """Markdown: the scaling identity on the study's own runs. The reference case was run at φ_ref (the
    calibration's input, ``calibration/runs/<ref>/seed-N.nc``) and again at the calibrated φ (``runs/<ref>/``);
    its equilibrium does not depend on φ, so per seed σ11 must be the reference's × φ/φ_ref and ν* the
    same, at every step, as long as every RVE follows the same path. Per seed: the first step where σ11
    leaves round-off (relative deviation > ``ROUND_OFF``: some RVE of a path-dependent network took another
    branch), the largest relative σ11 deviation and |Δν*| over the steps and at the final step, the Gauss
    points whose stress deviates by more than 1e-4 and 1e-2 of the step's largest at the final step (and the
    most at any step: a point off by 1e-2 is on another branch, the rest follow the macroscopic field), and
    the Newton iterations of both runs. A run of another code revision than its reference carries that
    revision's solver moves too (said under the table)."""
    ref, ratio = record["reference_case"], record["fiber_volume_fraction"] / record["reference_volume_fraction"]
    lines = ["## The scaling identity on the study's own runs", "",
             f"`{ref}` was run at φ_ref = {record['reference_volume_fraction']:g} for the calibration and again at "
             f"φ = {record['fiber_volume_fraction']:.5g} in the study. Its equilibrium does not depend on φ, so σ11 "
             f"must be {ratio:.5g} × the reference's and ν* the same, at every step, while every RVE follows the "
             f"same path; rounding (the stress scale is not a power of two) can tip an RVE of a path-dependent "
             f"network onto another branch, and from then on the two runs are two samples of the same "
             f"equilibrium problem, not one.", "",
             f"| seed | first step off round-off (> {ROUND_OFF:g}) | max rel. Δσ11 (step) | max abs. Δν* | at the "
             f"final step: rel. Δσ11 / abs. Δν* | Gauss points > {GP_OFF[0]:g} / > {GP_OFF[1]:g} of the largest "
             f"stress, final step (most at a step) | Newton iterations, reference → study |",
             "|---|---|---|---|---|---|---|"]
    pairs = [(p, res / "runs" / ref / p.name) for p in sorted((res / "calibration" / "runs" / ref).glob("seed-*.nc"))]
    pairs = [(a, b) for a, b in pairs if b.exists()]
    if not pairs:
        return "\n".join(lines[:3] + [f"No seed of `{ref}` has both runs.", ""])
    notes = []
    for path_ref, path in pairs:
        with xr.open_dataset(path_ref) as a, xr.open_dataset(path) as b:
            s_ref, s = a["composite_stress_11"].values, b["composite_stress_11"].values
            n = min(s_ref.size, s.size)
            steps = np.arange(1, n)
            rel = np.abs(s[1:n] / (ratio * s_ref[1:n]) - 1.0)
            dnu = np.abs(b["composite_poisson_ratio"].values[1:n] - a["composite_poisson_ratio"].values[1:n])
            g_ref, g = ratio * a["gauss_stress"].values[1:n], b["gauss_stress"].values[1:n]  # (step, e, gp, 3, 3)
            scale = np.abs(g_ref).reshape(n - 1, -1).max(axis=1)[:, None, None]
            dev = np.abs(g - g_ref).max(axis=(-2, -1)) / scale  # (step, e, gp)
            off_4, off_2 = ((dev > t).sum(axis=(1, 2)) for t in GP_OFF)
            n_gp = dev[0].size
            it_ref = int(a["newton_iterations_total"].values[1:n].sum())
            it = int(b["newton_iterations_total"].values[1:n].sum())
            if a.attrs.get("netfem_source_revision") != b.attrs.get("netfem_source_revision"):
                notes.append(f"{path.stem}: the study run is of another revision than its reference "
                             f"({b.attrs.get('netfem_source_revision')} against "
                             f"{a.attrs.get('netfem_source_revision')}): the deviation includes its solver moves.")
        off = np.flatnonzero(rel > ROUND_OFF)
        first = str(steps[off[0]]) if off.size else "none"
        worst = int(np.argmax(rel))
        lines.append(f"| {path.stem.removeprefix('seed-')} | {first} | {rel[worst]:.2g} ({steps[worst]}) "
                     f"| {dnu.max():.2g} | {rel[-1]:.2g} / {dnu[-1]:.2g} "
                     f"| {off_4[-1]} ({off_4.max()}) / {off_2[-1]} ({off_2.max()}) of {n_gp} | {it_ref} → {it} |")
    return "\n".join(lines + [""] + notes + ([""] if notes else []))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("results", type=Path)
    p.add_argument("--docs", type=Path, default=Path("docs/paper-study"))
    p.add_argument("--readme", type=Path, default=REPO / "README.md",
                   help="the repository README, whose findings block links to DOCS/claims.md")
    args = p.parse_args()
    res, docs = args.results, args.docs
    record = json.loads((res / "calibration" / "fiber_scale.json").read_text())
    before = _uncalibrated(docs / "uncalibrated.md")
    with xr.open_dataset(res / "study.nc") as ds:
        calibration = calibration_table(record, ds, before)
    calibration += "\n" + identity_check(res, record)
    cost = ("# What the study cost\n\nFrom the run files (RVE work) and the Snakemake benchmark files (CPU, memory, "
            "wall time) of the study: `benchmarks/study_cost.py`.\n\n" + _study_cost().summary(res))
    # every text made (and every input read) before anything in the docs is replaced
    copies = [(res / "claims.md", docs / "claims.md"), (res / "statistics" / "statistics.md", docs / "statistics.md"),
              (res / "calibration" / "fiber_scale.json", docs / "fiber_scale.json")]
    pngs = sorted((res / "figures").glob("*.png"))
    copies += [(png, docs / png.name) for png in pngs]
    gallery = figure_gallery(pngs, Path(__file__).resolve().parents[1] / "workflow" / "report")
    missing = [str(src) for src, _ in copies if not src.exists()]
    if missing:
        raise SystemExit(f"not a finished study: missing {', '.join(missing)}")
    rows = read_claims((res / "claims.md").read_text(encoding="utf-8"))
    readme_link = f"{docs.as_posix()}/claims.md" if not docs.is_absolute() else "docs/paper-study/claims.md"
    blocks = [(path, replace_block(path.read_text(encoding="utf-8"), rows, link))
              for path, link in ((args.readme, readme_link), (docs / "README.md", "claims.md"))]
    data = reduced_data(res / "study.nc", res)
    for src, dst in copies:
        with atomic_path(dst) as tmp:
            shutil.copyfile(src, tmp)
    for name, text in (("calibration.md", calibration), ("cost.md", cost), ("figures.md", gallery)):
        with atomic_path(docs / name) as tmp:
            tmp.write_text(text)
    for path, text in blocks:
        with atomic_path(path) as tmp:
            tmp.write_text(text, encoding="utf-8")
    data = write_reduced_data(data, docs / "data")
    size = sum(f.stat().st_size for f in data) / 2**20
    print(f"wrote calibration.md, cost.md, figures.md, the findings blocks and data/ ({len(data)} files, "
          f"{size:.1f} MiB) and copied the study's claims, statistics and figures into {docs}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
