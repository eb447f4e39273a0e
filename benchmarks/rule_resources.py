"""Time and peak memory of every rule of a study, beside what the workflow requests for it.

    .venv/bin/python benchmarks/rule_resources.py [--config config/config.yaml] [--results DIR]

Every rule writes a Snakemake ``benchmark:`` file, ``{results}/benchmarks/<rule>/...tsv``
(wall time ``s``, ``cpu_time``, peak resident memory ``max_rss`` in MB, ...). This
script reads them and prints, per job, the measured wall and CPU time and peak
memory next to the requests of ``netfem.study.resources`` (``mem_mb``, ``runtime``)
and its expected time, with the ratios a scheduler cares about (memory used /
requested, wall / limit); then per rule the job count and total and mean wall
time; then, from the network runs, the CPU per RVE-step at 350 fibers that the
runs measured — the constant ``resources.CPU_PER_RVE_STEP_S`` should be close to it
(the benchmark files hold the whole process: imports, JIT loading, step 0, output).
"""

from __future__ import annotations

import argparse
import os
from collections import defaultdict
from pathlib import Path

# one reader of Snakemake benchmark files, shared with study_cost.py (same folder, so on sys.path
# when this file runs as a script)
from study_cost import read_benchmark


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default="config/config.yaml")
    p.add_argument("--results", help="results directory (default: the config's results_dir)")
    args = p.parse_args()

    from netfem.study import resources
    from netfem.study.config import load_config

    cfg = load_config(args.config)
    results = Path(args.results or cfg["results_dir"])
    bench = results / "benchmarks"
    files = sorted(bench.rglob("*.tsv"))
    if not files:
        raise SystemExit(f"no benchmark files under {bench} (run the workflow first)")
    print(f"{len(files)} benchmark files under {bench}; this machine: {os.cpu_count()} cores")
    print(f"{'rule':12s} {'job':44s} {'wall s':>8s} {'CPU s':>8s} {'RSS MB':>7s} {'mem_mb':>7s} "
          f"{'RSS/req':>7s} {'limit min':>9s} {'wall/lim':>8s} {'expect s':>8s} {'wall/exp':>8s}")
    per_rule = defaultdict(list)
    cpu_units = []  # (CPU s, RVE-steps × (fibers / 350)^FIBER_TIME_EXPONENT) of network runs
    for f in files:
        rel = f.relative_to(bench)
        if len(rel.parts) == 1:  # a rule with a single job: {results}/benchmarks/<rule>.tsv
            rule, job = rel.stem, rel.stem
        else:
            rule, job = rel.parts[0], str(rel.with_suffix(""))[len(rel.parts[0]) + 1:]
        m = read_benchmark(f)
        if m is None:
            print(f"{rule:12s} {job:44s}  (empty benchmark file: the job has not finished)")
            continue
        per_rule[rule].append(m["wall_s"])
        cols = f"{rule:12s} {job:44s} {m['wall_s']:8.1f} {m['cpu_s']:8.1f} {m['max_rss_mb']:7.0f}"
        if rule == "run_case":
            case = rel.parts[1]
            if case not in cfg["cases"]:
                print(cols + "  (case not in this config)")
                continue
            mem = resources.run_mem_mb(cfg, case)
            lim = resources.run_runtime_min(cfg, case)
            exp = resources.run_expected_s(cfg, case)
            cols += (f" {mem:7d} {m['max_rss_mb'] / mem:7.2f} {lim:9d} {m['wall_s'] / (60 * lim):8.2f}"
                     + (f" {exp:8.0f} {m['wall_s'] / exp:8.2f}" if exp > 0 else ""))
            n_gp, fibers, steps = resources.run_cost(cfg, case)
            if fibers:
                threads = resources.run_threads(cfg, case)
                cpu_units.append((m["cpu_s"], n_gp * steps * (fibers / resources.FIBERS_AT_DENSITY_21)
                                  ** resources.FIBER_TIME_EXPONENT, threads))
        print(cols)
    print("\nper rule: jobs, total wall, mean wall, max wall [s]")
    for rule, ts in sorted(per_rule.items()):
        print(f"  {rule:14s} {len(ts):4d} {sum(ts):10.1f} {sum(ts) / len(ts):9.1f} {max(ts):9.1f}")
    if cpu_units:
        cpu = sum(c for c, _, _ in cpu_units)
        units = sum(u for _, u, _ in cpu_units)
        per = [c / u for c, u, _ in cpu_units]
        print(f"\nnetwork runs: {len(cpu_units)}; CPU per RVE-step at 350 fibers {1e3 * cpu / units:.2f} ms "
              f"(range {1e3 * min(per):.2f}-{1e3 * max(per):.2f}); resources.CPU_PER_RVE_STEP_S = "
              f"{1e3 * resources.CPU_PER_RVE_STEP_S:.2f} ms")


if __name__ == "__main__":
    main()
