rule run_case:
    """One simulation: a case of the config with one pool seed."""
    input:
        unpack(run_inputs),
    output:
        f"{RESULTS}/runs/{{case}}/seed-{{seed}}.nc",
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
    conda:
        "../envs/netfem.yaml"
    shell:
        "netfem run --spec {params.spec} --seed {wildcards.seed} --threads {threads} {params.options}"
        " --out {output} > {log} 2>&1"
