"""The reduced study on a real Slurm cluster equals the local run, bit for bit.

A one-node Slurm (Debian's slurmctld, slurmd, munge) is started on this machine
by tests/slurm/start-cluster.sh. The reduced study (config/ci.yaml, target
``all``) then runs twice, each in its own temporary copy of the workflow:

- locally: ``snakemake -j2 --configfile config/ci.yaml``;
- on Slurm: ``snakemake --profile workflow/profiles/slurm --configfile config/ci.yaml``
  (snakemake-executor-plugin-slurm).

The tests assert that every job of the DAG ran as its own Slurm job (submitted
with sbatch, recorded by Slurm's job-completion log, granted its rule's threads,
memory and time) and that every file the jobs wrote equals the local run's:
byte for byte, except run files (netCDF) whose only differing variables are the
ones their writer tags as wall-clock measurements (netfem.study.output.WALL_CLOCK);
the rules' logs are not compared (they report timings). The executor changes
where a job runs, never what it computes.

Every test here is marked ``slurm`` and runs only when asked for, with
``pytest --slurm`` or NETFEM_TEST_SLURM=1 (tests/conftest.py): a plain ``pytest``
installs no system packages and starts no daemons. When asked for, the tests are
skipped, with the reason, where Slurm cannot be started (not root, no apt-get,
a foreign slurm.conf); NETFEM_REQUIRE_SLURM=1 turns that skip into a failure.
"""

import json
import os
import re
import subprocess
import time
from pathlib import Path

import pytest
from workflow_copy import SNAKEMAKE, copy_workflow

from netfem.provenance import PROVENANCE_VARIABLES, content_attributes, without_provenance

pytestmark = pytest.mark.slurm

REPO = Path(__file__).resolve().parents[1]
START = REPO / "tests" / "slurm" / "start-cluster.sh"
STOP = REPO / "tests" / "slurm" / "stop-cluster.sh"
CONFIG = ["--configfile", "config/ci.yaml"]
# A rule without an action (the `all` target only collects inputs) has nothing
# to submit: Snakemake completes it in the main process.
ACTIONLESS_RULES = {"all"}


def _local_rules() -> set[str]:
    """The rules the Snakefile declares `localrules` (seconds-long jobs run on the submitting host)."""
    text = (REPO / "workflow" / "Snakefile").read_text()
    block = re.search(r"^localrules:\n((?:[ \t]+\w+,?\n)+)", text, re.M)
    return set(re.findall(r"\w+", block.group(1))) if block else set()


#: Jobs that run on the host, not through sbatch: the action-less target and the declared local rules.
HOST_RULES = ACTIONLESS_RULES | _local_rules()
TIMEOUT = 1800  # s per Snakemake run; the reduced study takes well under that
# On top of the profile, for this private one-job-at-a-time cluster: keep every
# job's Slurm log (the evidence below) and poll squeue every second after a job
# ends instead of the profile's 10 s, which suits a shared slurmctld. The
# plugin still backs off by 10 s per poll while nothing finishes.
SLURM_TEST_OPTIONS = ["--slurm-keep-successful-logs",
                      "--slurm-init-seconds-before-status-checks", "1",
                      "--seconds-between-status-checks", "1"]


def _cluster_answers() -> bool:
    try:
        proc = subprocess.run(["sinfo", "--noheader", "--format=%t"], capture_output=True,
                              text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return proc.returncode == 0 and proc.stdout.split()[:1] in (["idle"], ["mix"], ["alloc"])


@pytest.fixture(scope="module")
def slurm_cluster():
    """A running one-node cluster; yields the path of its job-completion log."""
    was_up = _cluster_answers()
    proc = subprocess.run(["bash", str(START)], capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        reason = (proc.stderr.strip().splitlines() or ["no message"])[-1]
        if proc.returncode == 2 and os.environ.get("NETFEM_REQUIRE_SLURM") != "1":
            pytest.skip(f"Slurm cannot be started on this machine: {reason}")
        pytest.fail(f"start-cluster.sh failed (exit {proc.returncode}):\n{proc.stderr[-4000:]}")
    config = subprocess.run(["scontrol", "show", "config"], capture_output=True, text=True,
                            check=True, timeout=30).stdout
    jobcomp = re.search(r"^JobCompLoc\s*=\s*(\S+)", config, re.M)
    assert jobcomp, "the cluster keeps no job-completion log (JobCompLoc unset)"
    yield Path(jobcomp.group(1))
    if not was_up:  # leave a cluster that was already running as it was
        subprocess.run(["bash", str(STOP)], capture_output=True, timeout=120)


def test_start_cluster_is_idempotent(slurm_cluster):
    """A second start finds the cluster up and restarts nothing (same slurmctld/slurmd PIDs)."""
    pids = {name: Path(f"/run/{name}.pid").read_text() for name in ("slurmctld", "slurmd")}
    proc = subprocess.run(["bash", str(START)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert {name: Path(f"/run/{name}.pid").read_text() for name in pids} == pids
    assert _cluster_answers()


# What _workflow_copy puts in a run directory (plus Snakemake's own state and our log).
WORKFLOW_COPY = {"workflow", "config", "src", ".snakemake", "snakemake.out"}


def _workflow_copy(work: Path) -> Path:
    work.mkdir()  # a new directory: WORKFLOW_COPY lists all it holds
    return copy_workflow(work)


def _dag_jobs(work: Path) -> set:
    """(rule, ((wildcard, value), ...)) of every job of the DAG, from the dry run's job
    blocks (`--dag` labels omit wildcards a job shares with its inputs)."""
    proc = subprocess.run([str(SNAKEMAKE), "--dry-run", *CONFIG], cwd=work, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-4000:]
    out = proc.stdout + proc.stderr
    jobs = []
    for block in re.split(r"^(?=(?:local)?rule \w+:$)", out, flags=re.M)[1:]:
        rule = re.match(r"(?:local)?rule (\w+):", block).group(1)
        wildcards = re.search(r"^\s+wildcards: (.*)$", block.split("\n\n")[0], re.M)
        pairs = wildcards.group(1).split(", ") if wildcards else []
        jobs.append((rule, tuple(sorted(tuple(p.split("=", 1)) for p in pairs))))
    total = re.search(r"^total\s+(\d+)$", out, re.M)
    assert total and int(total.group(1)) == len(jobs) == len(set(jobs)), out[-3000:]
    return set(jobs)


def _run(what: str, cmd: list, work: Path) -> float:
    """Run Snakemake in ``work`` (output to work/snakemake.out); its wall time in s."""
    t0 = time.monotonic()
    with open(work / "snakemake.out", "w") as log:
        try:
            proc = subprocess.run(cmd, cwd=work, stdout=log, stderr=subprocess.STDOUT, timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            # a killed Snakemake leaves its Slurm jobs behind: cancel them by the run's job name
            run_id = re.search(r"SLURM run ID: (\S+)", (work / "snakemake.out").read_text())
            if run_id:
                subprocess.run(["scancel", "--name", run_id.group(1)], timeout=60)
            pytest.fail(f"{what} run did not finish within {TIMEOUT} s")
    if proc.returncode != 0:
        out = (work / "snakemake.out").read_text()
        pytest.fail(f"{what} run failed (exit {proc.returncode}):\n{out[-8000:]}")
    return time.monotonic() - t0


@pytest.fixture(scope="module")
def studies(slurm_cluster, tmp_path_factory):
    """The reduced study run on Slurm and locally, each in its own copy of the workflow."""
    base = tmp_path_factory.mktemp("slurm-study")
    local = _workflow_copy(base / "local")
    slurm = _workflow_copy(base / "slurm")
    expected = _dag_jobs(slurm)
    # One after the other: the study is CPU-bound, so running both at once
    # would save little and would double the load under the jobs' time limits.
    seconds_slurm = _run("Slurm", [str(SNAKEMAKE), "--profile", "workflow/profiles/slurm", *CONFIG,
                                   *SLURM_TEST_OPTIONS], slurm)
    seconds_local = _run("local", [str(SNAKEMAKE), "-j2", *CONFIG], local)
    print(f"\nreduced study, {len(expected)} DAG jobs: Slurm {seconds_slurm:.0f} s, "
          f"local -j2 {seconds_local:.0f} s ({os.cpu_count()} CPUs, load average "
          f"{os.getloadavg()[0]:.1f} at the end)")
    return {"local": local, "slurm": slurm, "expected": expected, "jobcomp": slurm_cluster}


def _target_job(log_text: str):
    """The job a Slurm job ran, from the `--target-jobs rule:k=v,...` of its Snakemake call."""
    match = re.search(r"--target-jobs (\S+)", log_text)
    assert match, "no --target-jobs in the Slurm job log"
    rule, _, wildcards = match.group(1).strip("'\"").partition(":")
    return rule, tuple(sorted(tuple(w.split("=", 1)) for w in wildcards.split(",") if w))


def _declared_resources(log_text: str) -> dict:
    """threads, mem_mb and runtime [min] of the job, as Snakemake printed it inside the Slurm job."""
    # the rule block of the innermost Snakemake, the one that ran the job
    block = log_text[[m.start() for m in re.finditer(r"^(local)?rule \w+:$", log_text, re.M)][-1]:]
    threads = re.search(r"^\s+threads: (\d+)$", block, re.M)  # printed only when > 1
    return {"threads": int(threads.group(1)) if threads else 1,
            "mem_mb": int(re.search(r"\bmem_mb=(\d+)", block).group(1)),
            "runtime": int(re.search(r"\bruntime=(\d+)", block).group(1))}


def _megabytes(tres_mem: str) -> int:
    """A TRES memory amount ("506M", "2G") in MB as sbatch --mem counts them (MiB)."""
    return int(float(tres_mem[:-1]) * {"M": 1, "G": 1024, "T": 1024**2}[tres_mem[-1]])


def _minutes(limit: str) -> int:
    """Slurm's time limit ("5", "MM:SS", "HH:MM:SS" or "D-HH:MM:SS") in whole minutes."""
    days, _, clock = limit.rpartition("-")
    parts = [int(p) for p in clock.split(":")]
    if len(parts) == 1:
        return int(days or 0) * 1440 + parts[0]
    h, m, sec = ([0] * (3 - len(parts)) + parts)
    return int(days or 0) * 1440 + h * 60 + m + (sec > 0)


def _jobcomp_records(path: Path, workdir: Path, run_id: str) -> dict:
    """JobId -> record of the Slurm jobs of this run, from the jobcomp/filetxt log."""
    records = {}
    for line in path.read_text().splitlines():
        fields = dict(re.findall(r"(\w+)=(\S*)", line))
        if fields.get("Name") == run_id and fields.get("WorkDir") == str(workdir):
            records[fields["JobId"]] = fields
    return records


@pytest.mark.workflow
@pytest.mark.slow
def test_every_job_went_through_sbatch(studies):
    slurm = studies["slurm"]
    out = (slurm / "snakemake.out").read_text()
    run_id = re.search(r"SLURM run ID: (\S+)", out)
    assert run_id, "the Slurm executor did not start"
    run_id = run_id.group(1)

    # Each Slurm job's own log (written by slurmd to sbatch --output) names the
    # job it ran and shows that job's rule finishing inside the allocation.
    ran, logs = {}, {}
    for log in sorted((slurm / ".snakemake" / "slurm_logs").rglob("*.log")):
        text = log.read_text()
        rule, wildcards = _target_job(text)
        assert f"Finished jobid: 0 (Rule: {rule})" in text, f"{rule} did not finish in {log}"
        assert log.stem not in ran, f"Slurm job {log.stem} logged twice"
        ran[log.stem] = (rule, wildcards)
        logs[log.stem] = text
    submitted = set(re.findall(r"has been submitted with SLURM jobid (\d+)", out))
    assert set(ran) == submitted, "Slurm job logs do not match the sbatch submissions"

    # Slurm itself recorded each of them as a completed job of this run, with
    # the threads, memory and time limit its rule declares (what a scheduler packs by).
    records = _jobcomp_records(studies["jobcomp"], slurm, run_id)
    assert set(records) == submitted, f"jobcomp log has {sorted(records)}, sbatch gave {sorted(submitted)}"
    for job_id, rec in records.items():
        assert (rec["JobState"], rec["ExitCode"]) == ("COMPLETED", "0:0"), (job_id, rec)
        declared = _declared_resources(logs[job_id])
        tres = dict(item.split("=", 1) for item in rec["Tres"].split(","))
        granted = {"threads": int(tres["cpu"]), "mem_mb": _megabytes(tres["mem"]),
                   "runtime": _minutes(rec["TimeLimit"])}
        assert granted == declared, f"Slurm job {job_id} ({ran[job_id][0]}): {granted} != {declared}"

    # The same set as the DAG: one Slurm job per job, none run on the host except the action-less
    # target and the declared local rules (and those do run on the host).
    expected = {job for job in studies["expected"] if job[0] not in HOST_RULES}
    assert len(ran) == len(set(ran.values())), "a job was submitted twice"
    assert set(ran.values()) == expected
    local_rules = set(re.findall(r"^localrule (\w+):", out, re.M))
    assert local_rules <= HOST_RULES, f"ran on the host, not in Slurm: {local_rules - HOST_RULES}"
    assert {"aggregate", "claims", "figures"} <= local_rules  # localrules took effect


def _describe_difference(a: Path, b: Path) -> str:
    """For a failure message: what differs between two versions of an output."""
    if a.suffix == ".pdf":
        def undated(p):
            return re.sub(rb"/CreationDate \(D:[^)]*\)", b"", p.read_bytes())
        if undated(a) == undated(b):
            return "only the PDF /CreationDate (matplotlib: savefig(metadata={'CreationDate': None}))"
    if a.suffix != ".nc":
        return "bytes differ"
    import xarray as xr

    with xr.open_dataset(a) as da, xr.open_dataset(b) as db:
        notes = [f"global attr {k}: {da.attrs.get(k)!r} != {db.attrs.get(k)!r}"
                 for k in sorted(set(da.attrs) | set(db.attrs)) if da.attrs.get(k) != db.attrs.get(k)]
        for name in sorted(set(da.variables) | set(db.variables)):
            if name not in da.variables or name not in db.variables:
                notes.append(f"variable {name} only in one file")
            elif not da[name].identical(db[name]):
                notes.append(f"variable {name} differs")
    return "; ".join(notes) or "decoded contents identical (container bytes differ)"


def _summary(work: Path) -> tuple[list, set]:
    """(outputs, log files) of the DAG's jobs, from `snakemake --summary`."""
    proc = subprocess.run([str(SNAKEMAKE), "--summary", *CONFIG], cwd=work, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-4000:]
    rows = [line.split("\t") for line in proc.stdout.splitlines()[1:] if line.strip()]
    assert rows, "the DAG has no outputs"
    logs = {log.strip() for row in rows for log in row[3].split(",") if log.strip() not in ("", "-")}
    return sorted(row[0] for row in rows), logs


def _written_files(work: Path, logs: set) -> list:
    """Every file the jobs wrote outside .snakemake/ except the rules' logs (wall times):
    the declared outputs and any side file (e.g. a ParaView series beside a run)."""
    return sorted(str(p.relative_to(work)) for p in work.rglob("*")
                  if p.is_file() and not p.is_symlink() and str(p.relative_to(work)) not in logs
                  and p.relative_to(work).parts[0] not in WORKFLOW_COPY)


@pytest.mark.workflow
@pytest.mark.slow
def test_slurm_results_equal_local_bit_for_bit(studies):
    """Byte equality of every output and side file; logs and the rules' benchmark files are excluded
    (they hold wall times and memory use), and in netCDF files the variables tagged as wall-clock
    measurements (every other number bit for bit)."""
    local, slurm = studies["local"], studies["slurm"]
    outputs, logs = _summary(local)
    assert (outputs, logs) == _summary(slurm)
    files = _written_files(local, logs)
    assert set(outputs) <= set(files), f"declared but not written: {sorted(set(outputs) - set(files))}"
    assert files == _written_files(slurm, logs)
    # Snakemake `benchmark:` files, and the warm-up's record of how long compiling took
    measured = [f for f in files if "benchmarks" in Path(f).parts]
    warmup = [f for f in files if Path(f).name == "numba_cache.json"]
    assert measured, "the rules wrote no benchmark files"
    for f in measured:  # measurements differ from run to run; their form does not
        for root in (local, slurm):
            header = (root / f).read_text().splitlines()[0].split("\t")
            assert {"s", "max_rss", "cpu_time"} <= set(header), f"{root / f}: {header}"
    for f in warmup:
        for root in (local, slurm):
            assert {"seconds", "loaded", "compiled", "kernels"} <= set(json.loads((root / f).read_text()))
    differ = [f for f in files if f not in measured + warmup
              and (local / f).read_bytes() != (slurm / f).read_bytes()
              and not _equal_but_wall_clock(local / f, slurm / f) and not _equal_but_provenance(local / f, slurm / f)]
    assert not differ, "\n".join(f"{f}: {_describe_difference(local / f, slurm / f)}" for f in differ)


def _equal_but_provenance(a: Path, b: Path) -> bool:
    """Two JSON files equal apart from their provenance entries (a pool's history, revisions)."""
    if a.suffix != ".json":
        return False
    return without_provenance(json.loads(a.read_text())) == without_provenance(json.loads(b.read_text()))


def _equal_but_wall_clock(a: Path, b: Path) -> bool:
    """Two netCDF files whose every variable and attribute is identical, except the variables that the
    writer tags as wall-clock measurements (netfem.study.output.WALL_CLOCK: step/run/RVE times) and the
    provenance (netfem.provenance.PROVENANCE_ATTRS: when the file was written and by which revision of the code)."""
    if a.suffix != ".nc":
        return False
    import xarray as xr

    from netfem.study.output import WALL_CLOCK_NOTE

    with xr.open_dataset(a) as da, xr.open_dataset(b) as db:
        if content_attributes(da.attrs) != content_attributes(db.attrs) or set(da.variables) != set(db.variables):
            return False
        for name in da.variables:
            if name in PROVENANCE_VARIABLES:  # the study file's per-run source revision
                continue
            if da[name].attrs.get("measurement") == WALL_CLOCK_NOTE:
                assert db[name].attrs.get("measurement") == WALL_CLOCK_NOTE
                continue
            if not da[name].identical(db[name]):
                return False
    return True
