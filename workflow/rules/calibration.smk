# The network's stress scale from the paper's acellular-gel modulus (netfem.study.calibration).


rule calibration_run:
    """The calibration case at the reference fiber volume fraction, one seed."""
    input:
        mesh=lambda w: f"{RESULTS}/meshes/{reference_spec(config).mesh}.msh",
        pool=f"{RESULTS}/networks/pool-{{seed}}.nc",
        numba_cache=NUMBA_CACHE,
    output:
        f"{RESULTS}/calibration/runs/{{case}}/seed-{{seed}}.nc",
    wildcard_constraints:
        case=CALIBRATION_CASE or "^$",
    params:
        spec=lambda w: shlex.quote(reference_spec(config).to_json()),
    log:
        f"{RESULTS}/logs/calibration_run/{{case}}/seed-{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/calibration_run/{{case}}/seed-{{seed}}.tsv"
    threads: run_threads
    resources:
        mem_mb=run_mem_mb,
        runtime=run_runtime_min,
    shell:
        "netfem run --spec {params.spec} --seed {wildcards.seed} --threads {threads} --mem-mb {resources.mem_mb} --mesh-file {input.mesh}"
        " --pool {input.pool}"
        " --no-paraview --out {output} > {log} 2>&1"


rule calibrate:
    """φ = φ_ref · target / mean over seeds of the reference runs' tangent modulus at the target strain."""
    input:
        runs=CALIBRATION_RUNS,
        pools=expand(f"{RESULTS}/networks/pool-{{seed}}.nc", seed=config["seeds"]),
    output:
        FIBER_SCALE,
    params:
        target=config["fiber"].get("calibration", {}).get("target_tangent_modulus_kPa"),
        at_strain=config["fiber"].get("calibration", {}).get("at_strain"),
    log:
        f"{RESULTS}/logs/calibrate.log",
    benchmark:
        f"{RESULTS}/benchmarks/calibrate.tsv"
    threads: 1
    resources:
        mem_mb=lambda w: 1000,
        runtime=5,
    shell:
        "netfem calibrate --runs {input.runs} --pools {input.pools} --target-kPa {params.target}"
        " --at-strain {params.at_strain} --out {output} > {log} 2>&1"
