# The network's stress scale from the paper's acellular-gel modulus (netfem.study.calibration).


rule calibration_run:
    """The calibration case at the reference fiber volume fraction, one seed."""
    input: mesh=reference_mesh, pool=result(layout.pool()), numba_cache=NUMBA_CACHE
    output: result(layout.calibration_run())
    wildcard_constraints: case=CALIBRATION_CASE or "^$"
    params: spec=lambda w: shlex.quote(reference_spec(config).to_json())
    log: log_of("calibration_run", layout.run_name())
    benchmark: benchmark_of("calibration_run", layout.run_name())
    threads: run_threads
    resources: mem_mb=run_mem_mb, runtime=run_runtime_min
    shell:
        "netfem run --spec {params.spec} --seed {wildcards.seed} --threads {threads} --mem-mb {resources.mem_mb} --mesh-file {input.mesh}"
        " --pool {input.pool} --no-paraview --out {output} > {log} 2>&1"


rule calibrate:
    """φ = φ_ref · target / mean over seeds of the reference runs' tangent modulus at the target strain."""
    input: runs=CALIBRATION_RUNS, pools=POOLS
    output: FIBER_SCALE
    params:
        target=config["fiber"].get("calibration", {}).get("target_tangent_modulus_kPa"),
        at_strain=config["fiber"].get("calibration", {}).get("at_strain"),
    log: log_of("calibrate")
    benchmark: benchmark_of("calibrate")
    resources: mem_mb=1000, runtime=5
    shell:
        "netfem calibrate --runs {input.runs} --pools {input.pools} --target-kPa {params.target}"
        " --at-strain {params.at_strain} --out {output} > {log} 2>&1"
