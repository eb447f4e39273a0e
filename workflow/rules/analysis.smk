rule aggregate:
    """Every run of the study in one xarray dataset."""
    input:
        RUNS,
    output:
        f"{RESULTS}/study.nc",
    params:
        config=CONFIG_JSON,
        results=lambda w, output: str(Path(output[0]).parent),
    log:
        "logs/aggregate.log",
    threads: 1
    resources:
        mem_mb=lambda w: 2000,
        runtime=10,
    conda:
        "../envs/netfem.yaml"
    shell:
        "netfem aggregate --config-json {params.config} --results {params.results}"
        " --out {output} > {log} 2>&1"
