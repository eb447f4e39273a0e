rule aggregate:
    """Every run of the study in one xarray dataset (calibrated runs checked against the calibration file)."""
    input:
        RUNS,
        [FIBER_SCALE] if CALIBRATION_CASE else [],
    output:
        f"{RESULTS}/study.nc",
    params:
        config=CONFIG_JSON,
        results=lambda w, output: str(Path(output[0]).parent),
    log:
        f"{RESULTS}/logs/aggregate.log",
    benchmark:
        f"{RESULTS}/benchmarks/aggregate.tsv"
    threads: 1
    resources:
        mem_mb=lambda w: 2000,
        runtime=10,
    shell:
        "netfem aggregate --config-json {params.config} --results {params.results}"
        " --out {output} > {log} 2>&1"


rule statistics:
    """t-tests, ANOVA and Bonferroni comparisons of the paper (§2.3), 95 % CIs."""
    input:
        f"{RESULTS}/study.nc",
    output:
        summary=report(f"{RESULTS}/statistics/summary.csv", caption="../report/summary.rst",
                       category="Tables"),
        tests=report(f"{RESULTS}/statistics/tests.csv", caption="../report/tests.rst", category="Tables"),
        markdown=f"{RESULTS}/statistics/statistics.md",
    params:
        out_dir=lambda w, output: str(Path(output.summary).parent),
    log:
        f"{RESULTS}/logs/statistics.log",
    benchmark:
        f"{RESULTS}/benchmarks/statistics.tsv"
    threads: 1
    resources:
        mem_mb=lambda w: 1000,
        runtime=5,
    shell:
        "netfem stats --study {input} --out-dir {params.out_dir} > {log} 2>&1"


rule figures:
    """The paper's figures (PNG for the report, PDF for print)."""
    input:
        study=f"{RESULTS}/study.nc",
        runs=RUNS,  # field maps and RVE pictures read the run files
    output:
        png=[report(f"{RESULTS}/figures/{name}.png", caption=f"../report/{name}.rst", category="Figures")
             for name in FIGURES],
        pdf=[f"{RESULTS}/figures/{name}.pdf" for name in FIGURES],
    params:
        names=" ".join(FIGURES),
        out_dir=lambda w, output: str(Path(output.png[0]).parent),
        results=lambda w, input: str(Path(input.study).parent),
    log:
        f"{RESULTS}/logs/figures.log",
    benchmark:
        f"{RESULTS}/benchmarks/figures.tsv"
    threads: 1
    resources:
        mem_mb=lambda w: 2000,
        runtime=10,
    shell:
        "netfem figures --study {input.study} --results {params.results} --only {params.names}"
        " --out-dir {params.out_dir} > {log} 2>&1"


rule claims:
    """Each finding of the paper with the number measured here: reproduced or not."""
    input:
        f"{RESULTS}/study.nc",
    output:
        report(f"{RESULTS}/claims.md", caption="../report/claims.rst", category="Claims"),
    log:
        f"{RESULTS}/logs/claims.log",
    benchmark:
        f"{RESULTS}/benchmarks/claims.tsv"
    threads: 1
    resources:
        mem_mb=lambda w: 1000,
        runtime=5,
    shell:
        "netfem claims --study {input} --out {output} > {log} 2>&1"
