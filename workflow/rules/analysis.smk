rule aggregate:
    """Every run of the study in one xarray dataset (calibrated runs checked against the calibration file)."""
    input: RUNS, CALIBRATION_FILES
    output: STUDY
    params:
        config=CONFIG_JSON,
        results=lambda w, output: str(Path(output[0]).parent),
    log: log_of("aggregate")
    benchmark: benchmark_of("aggregate")
    resources: mem_mb=2000, runtime=10
    shell:
        "netfem aggregate --config-json {params.config} --results {params.results}"
        " --out {output} > {log} 2>&1"


rule statistics:
    """t-tests, ANOVA and Bonferroni comparisons of the paper (§2.3), 95 % CIs; a contraction study's per-run
    measures and the tests of its findings (which read the run files)."""
    input: study=STUDY, runs=ANALYSIS_RUNS
    output:
        summary=report(result(layout.statistics("summary")), caption=caption(layout.statistics("summary")),
                       category="Tables"),
        tests=report(result(layout.statistics("tests")), caption=caption(layout.statistics("tests")), category="Tables"),
        markdown=result(layout.statistics("markdown")),
    params:
        out_dir=lambda w, output: str(Path(output.summary).parent),
        results=lambda w, input: str(Path(input.study).parent),
    log: log_of("statistics")
    benchmark: benchmark_of("statistics")
    resources: mem_mb=1000, runtime=5
    shell:
        "netfem stats --study {input.study} --results {params.results} --out-dir {params.out_dir} > {log} 2>&1"


rule figures:
    """The paper's figures (PNG for the report, PDF for print); field maps and RVE pictures read the run files."""
    input: study=STUDY, runs=RUNS
    output: **figure_outputs(FIGURES)
    params:
        names=" ".join(FIGURES),
        out_dir=lambda w, output: str(Path(output.png[0]).parent),
        results=lambda w, input: str(Path(input.study).parent),
    log: log_of("figures")
    benchmark: benchmark_of("figures")
    resources: mem_mb=2000, runtime=10
    shell:
        "netfem figures --study {input.study} --results {params.results} --only {params.names}"
        " --out-dir {params.out_dir} > {log} 2>&1"


rule claims:
    """Each finding of the paper (or of a contraction study: C1-C7) with the number measured here: reproduced or not."""
    input: study=STUDY, runs=ANALYSIS_RUNS
    output: report(result(layout.claims()), caption=caption(layout.claims()), category="Claims")
    params: results=lambda w, input: str(Path(input.study).parent)
    log: log_of("claims")
    benchmark: benchmark_of("claims")
    resources: mem_mb=1000, runtime=5
    shell:
        "netfem claims --study {input.study} --results {params.results} --out {output} > {log} 2>&1"
