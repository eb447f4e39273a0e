rule numba_cache:
    """Compile (or load from Numba's cache) every kernel once, before any run (netfem.study.warmup)."""
    output: result(layout.numba_cache())
    log: log_of("numba_cache")
    benchmark: benchmark_of("numba_cache")
    resources: mem_mb=1000, runtime=15
    shell:
        "netfem warmup --out {output} > {log} 2>&1"


rule run_case:
    """One simulation on a mesh: a case of the config with one pool seed (.nc and its ParaView .xdmf).
    params.spec is the resolved case spec: every number the run uses, so a change reruns it."""
    input: unpack(run_inputs)
    output: nc=result(layout.run(ext="nc")), xdmf=result(layout.run(ext="xdmf"))
    wildcard_constraints: case=MESHED_CASES
    params: spec=lambda w: shlex.quote(case_spec(config, w.case).to_json()), options=run_options
    log: log_of("run_case", layout.run_name())
    benchmark: benchmark_of("run_case", layout.run_name())
    threads: run_threads
    resources: mem_mb=run_mem_mb, runtime=run_runtime_min
    priority: run_priority  # the longest runs first (netfem.study.resources.run_priority)
    shell:
        "netfem run --spec {params.spec} --seed {wildcards.seed} --threads {threads} --mem-mb {resources.mem_mb}"
        " {params.options} --out {output.nc} > {log} 2>&1"


use rule run_case as run_constitutive with:
    # a 0 % continuum case is the constitutive law alone: no mesh, so no ParaView series
    output:
        nc=result(layout.run(ext="nc")),
    wildcard_constraints:
        case=MESHLESS_CASES,
