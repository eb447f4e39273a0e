"""What a finished study cost: RVE work per case from the run files, CPU and memory from the benchmark files.

    .venv/bin/python benchmarks/study_cost.py [RESULTS] [--jobs 2]

Reads every network run of RESULTS (``runs/<case>/seed-<n>.nc`` and the calibration's
``calibration/runs/<case>/seed-<n>.nc``, netfem.study.layout) and the Snakemake benchmark file of
every job (``benchmarks/<rule>[/<job>].tsv``: ``cpu_time``, ``max_rss``). Prints a Markdown table,
one row per case: seeds, RVEs, RVE factorizations per Gauss point per load step (steps 1..n, the
undeformed step 0 left out) and macroscopic Newton iterations per load step (means over the seeds),
CPU per run and peak memory. Then the totals.

The RVE work counts are deterministic (same code, config and seeds: the same counts). The CPU is not:
it depends on the machine and on what else ran. A run resumed from a checkpoint (``resumed`` in its
file) has a benchmark file of its last attempt only, so its CPU is left out of the CPU figures; the
whole study's CPU is projected from the RVE factorizations of every network run at the CPU per
factorization of the complete ones (the runs' CPU is ≥ 98 % RVE batches, whose cost is dominated by
the factorizations), plus the measured CPU of every other job. ``snakemake -jJ`` wall ≥ that total / J
(ideal packing; the real DAG adds the waits for the calibration and the last run's tail).

The timeline: every benchmarked job as the interval that ends at its log's last timestamp and lasts its
benchmark's wall time; printed are the time any job ran (their union, so the time between two sessions
of an interrupted study is left out), how long fewer than J jobs ran, and the tail: the time from the
last moment J jobs ran to the end.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import re
from collections import defaultdict
from pathlib import Path

import numpy as np
import xarray as xr

RUN_GLOBS = ("runs/*/seed-*.nc", "calibration/runs/*/seed-*.nc")


def read_benchmark(path: Path) -> dict | None:
    """Wall s, CPU s and peak RSS (MB) of a Snakemake benchmark file (its last row), or None if absent."""
    if not path.exists():
        return None
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh, delimiter="\t"))
    if not rows:
        return None
    r = rows[-1]
    num = lambda k: float(r[k]) if r.get(k) not in (None, "", "NA", "-") else float("nan")
    return {"wall_s": num("s"), "cpu_s": num("cpu_time"), "max_rss_mb": num("max_rss")}


def network_runs(results: Path) -> list[dict]:
    """One dict per network run (a run file with RVE work): case, seed, RVEs, steps, work counts, CPU."""
    out = []
    for pattern in RUN_GLOBS:
        for path in sorted(results.glob(pattern)):
            with xr.open_dataset(path) as ds:
                if "rve_factorizations" not in ds or int(ds.attrs.get("n_rves", 0)) == 0:
                    continue  # a continuum run
                rel = path.relative_to(results)
                rule = "calibration_run" if rel.parts[0] == "calibration" else "run_case"
                case, seed = path.parent.name, path.stem
                steps = ds.sizes["step"] - 1
                out.append({
                    "rule": rule, "case": case, "seed": seed, "n_rves": int(ds.attrs["n_rves"]), "steps": steps,
                    "factorizations": float(ds["rve_factorizations"].values[1:].sum()),
                    "newton": int(ds["newton_iterations_total"].values[1:].sum()),
                    "cutbacks": int(ds["cutbacks"].values[1:].sum()) if "cutbacks" in ds else 0,
                    "resumed": str(ds.attrs.get("resumed", "false")).lower() == "true",
                    "threads": int(ds.attrs.get("threads", 1)),
                    "bench": read_benchmark(results / "benchmarks" / rule / case / f"{seed}.tsv"),
                })
    return out


def other_jobs_cpu(results: Path, network: list[dict]) -> tuple[float, int]:
    """Σ CPU s and count of every benchmarked job that is not a network run."""
    skip = {(r["rule"], r["case"], r["seed"]) for r in network}
    total, n = 0.0, 0
    for f in sorted((results / "benchmarks").rglob("*.tsv")):
        rel = f.relative_to(results / "benchmarks")
        key = (rel.parts[0], rel.parts[1] if len(rel.parts) == 3 else "", rel.stem)
        if key in skip:
            continue
        b = read_benchmark(f)
        if b is not None and np.isfinite(b["cpu_s"]):
            total += b["cpu_s"]
            n += 1
    return total, n


_STAMP = re.compile(r"^(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d),(\d{3}) ")


def job_intervals(results: Path) -> list[tuple[str, float, float]]:
    """(job, start, end) in epoch seconds for every benchmarked job with a log: end = the last timestamp
    its log holds (``logs/<rule>[/<job>].log``, netfem's logging format; else the log's mtime), start =
    end − the benchmark's wall time. A job restarted after a kill keeps its last attempt only."""
    out = []
    bench = results / "benchmarks"
    for f in sorted(bench.rglob("*.tsv")):
        rel = f.relative_to(bench)
        log = results / "logs" / rel.with_suffix(".log")
        b = read_benchmark(f)
        if b is None or not log.exists() or not np.isfinite(b["wall_s"]):
            continue
        end = None
        for line in log.read_text(errors="replace").splitlines():
            m = _STAMP.match(line)
            if m:
                end = datetime.datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S").timestamp() + int(m.group(2)) / 1e3
        end = log.stat().st_mtime if end is None else end
        out.append((str(rel.with_suffix("")), end - b["wall_s"], end))
    return out


def occupancy(intervals: list[tuple[str, float, float]], jobs: int) -> dict:
    """How full ``jobs`` slots were over the union of the job intervals: ``active_s`` (time with ≥ 1 job; gaps
    with none, e.g. between sessions, left out), ``short_s`` (time with fewer than ``jobs`` running), ``idle_s``
    (slot-seconds left empty in the active time), ``tail_s`` (the active time after the last moment with
    ``jobs`` running) and ``last`` (the job that ended last)."""
    events = sorted([(s, 1) for _, s, _ in intervals] + [(e, -1) for _, _, e in intervals])
    active = short = idle = 0.0
    running, last_full, prev = 0, None, None
    stretches = []  # (end, duration) of every stretch with ≥ 1 job running
    for t, d in events:
        if prev is not None and running > 0:  # the stretch [prev, t] had ``running`` jobs
            dt = t - prev
            active += dt
            stretches.append((t, dt))
            if running < jobs:
                short += dt
                idle += (jobs - running) * dt
            elif dt > 0:
                last_full = t
        running += d
        prev = t
    last = max(intervals, key=lambda iv: iv[2])[0]
    tail = sum(dt for t, dt in stretches if t > last_full) if last_full is not None else float("nan")
    return {"active_s": active, "short_s": short, "idle_s": idle, "last": last, "tail_s": tail}


def summary(results: Path, jobs: int = 2) -> str:
    """The Markdown cost table of ``results`` and its totals (module docstring)."""
    runs = network_runs(results)
    if not runs:
        raise SystemExit(f"no network run files under {results}")
    complete = [r for r in runs if not r["resumed"] and r["bench"] is not None and np.isfinite(r["bench"]["cpu_s"])]
    by_case = defaultdict(list)
    for r in runs:
        by_case[(r["rule"], r["case"])].append(r)
    lines = ["| case | seeds | RVEs | factorizations per GP per load step | "
             "Newton iterations per load step (cut-back attempts included) | "
             "cut-backs | CPU per run (s) | peak memory (MB) |", "|---|---|---|---|---|---|---|---|"]
    for (rule, case), rs in sorted(by_case.items(), key=lambda kv: (kv[0][0] != "calibration_run", kv[0][1])):
        fact = [r["factorizations"] / (r["n_rves"] * r["steps"]) for r in rs]
        newton = [r["newton"] / r["steps"] for r in rs]
        cpu = [r["bench"]["cpu_s"] for r in rs if r in complete]
        rss = [r["bench"]["max_rss_mb"] for r in rs if r["bench"] is not None and np.isfinite(r["bench"]["max_rss_mb"])]
        name = f"{case} (calibration, φ_ref)" if rule == "calibration_run" else case
        left_out = []  # why a run's CPU is not in the figure
        n_resumed = sum(r["resumed"] for r in rs)
        n_unmeasured = sum(not r["resumed"] and r not in complete for r in rs)
        if n_resumed:
            left_out.append(f"{n_resumed} resumed")
        if n_unmeasured:
            left_out.append(f"{n_unmeasured} without a benchmark")
        cpu_text = "–"
        if cpu:
            cpu_text = f"{np.mean(cpu):.0f}" + (f" ({min(cpu):.0f}–{max(cpu):.0f})" if len(cpu) > 1 else "")
        if left_out:
            cpu_text += f" ({', '.join(left_out)}: left out)"
        rss_text = f"{max(rss):.0f}" if rss else "–"
        lines.append(f"| {name} | {len(rs)} | {rs[0]['n_rves']} "
                     f"| {np.mean(fact):.1f} ({min(fact):.1f}–{max(fact):.1f}) "
                     f"| {np.mean(newton):.2f} | {sum(r['cutbacks'] for r in rs)} | {cpu_text} | {rss_text} |")
    total_fact = sum(r["factorizations"] for r in runs)
    total_rve_steps = sum(r["n_rves"] * r["steps"] for r in runs)
    lines += ["", f"- {len(runs)} network runs ({len(complete)} with the CPU of a whole attempt), "
              f"{total_fact / 1e6:.3g} M RVE factorizations, {total_fact / total_rve_steps:.1f} per Gauss point per "
              f"load step over the study."]
    if complete:
        us = sum(r["bench"]["cpu_s"] for r in complete) / sum(r["factorizations"] for r in complete)
        other, n_other = other_jobs_cpu(results, runs)
        network_cpu = total_fact * us
        threads = sorted({r["threads"] for r in complete})
        lines += [f"- CPU per RVE factorization, whole runs (imports, output and checkpoints included): "
                  f"{1e6 * us:.0f} µs "
                  f"({len(complete)} runs, {'/'.join(map(str, threads))} thread(s) each).",
                  f"- The study's CPU: network runs {network_cpu / 3600:.2f} h (their factorizations at that rate) + "
                  f"{n_other} other jobs {other / 3600:.2f} h (measured) = {(network_cpu + other) / 3600:.2f} h → "
                  f"`snakemake -j{jobs}` ≥ {(network_cpu + other) / jobs / 3600:.2f} h wall (ideal packing)."]
    intervals = job_intervals(results)
    if intervals:
        occ = occupancy(intervals, jobs)
        lines.append(f"- Timeline of the {len(intervals)} benchmarked jobs (each ends at its log's last timestamp and "
                     f"lasted its benchmark's wall time): jobs ran for {occ['active_s'] / 3600:.2f} h (the union of "
                     f"their intervals: time with none running, e.g. between sessions, left out; a pause with the "
                     f"jobs stopped counts as running); fewer than {jobs} ran for {occ['short_s'] / 3600:.2f} h of it "
                     f"({occ['idle_s'] / 3600:.2f} h of an empty slot); "
                     + (f"the end: {occ['tail_s'] / 60:.1f} min with fewer than {jobs} running"
                        if np.isfinite(occ["tail_s"]) else f"never {jobs} at once")
                     + f", the last job `{occ['last']}`.")
    return "\n".join(lines) + "\n"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("results", nargs="?", type=Path, default=Path("results"))
    p.add_argument("--jobs", type=int, default=2, help="snakemake -j for the wall-time bound")
    args = p.parse_args()
    print(summary(args.results, args.jobs), end="")


if __name__ == "__main__":
    main()
