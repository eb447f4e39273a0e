rule numba_cache:
    """Compile (or load from Numba's on-disk cache) every kernel once, before any run (netfem.study.warmup)."""
    output:
        f"{RESULTS}/logs/numba_cache.json",
    log:
        f"{RESULTS}/logs/numba_cache.log",
    threads: 1
    resources:
        mem_mb=lambda w: 1000,
        runtime=15,
    shell:
        "netfem warmup --out {output} > {log} 2>&1"


rule run_case:
    """One simulation on a mesh: a case of the config with one pool seed (.nc and its ParaView .xdmf)."""
    input:
        unpack(run_inputs),
    output:
        nc=f"{RESULTS}/runs/{{case}}/seed-{{seed}}.nc",
        xdmf=f"{RESULTS}/runs/{{case}}/seed-{{seed}}.xdmf",
    wildcard_constraints:
        case=MESHED_CASES,
    params:
        # The resolved case spec: every number the run uses; a change reruns it.
        spec=lambda w: shlex.quote(case_spec(config, w.case).to_json()),
        options=run_options,
    log:
        f"{RESULTS}/logs/run_case/{{case}}/seed-{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/run_case/{{case}}/seed-{{seed}}.tsv"
    threads: run_threads
    resources:
        mem_mb=run_mem_mb,
        runtime=run_runtime_min,
    shell:
        "netfem run --spec {params.spec} --seed {wildcards.seed} --threads {threads} --mem-mb {resources.mem_mb}"
        " {params.options} --out {output.nc} > {log} 2>&1"


use rule run_case as run_constitutive with:
    # a 0 % continuum case is the constitutive law alone: no mesh, so no ParaView series
    output:
        nc=f"{RESULTS}/runs/{{case}}/seed-{{seed}}.nc",
    wildcard_constraints:
        case=MESHLESS_CASES,
