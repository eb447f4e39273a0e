rule network_pool:
    """A pool of Voronoi fiber networks from one seed (paper §2.2.1)."""
    output: result(layout.pool())
    params:
        size=POOL_SIZE,
        density=config["network"]["seed_density"],
        short=config["network"]["short_fiber_tol"],
    log: log_of("network_pool", layout.pool_name())
    benchmark: benchmark_of("network_pool", layout.pool_name())
    resources: mem_mb=500 + POOL_SIZE, runtime=resources.pool_runtime_min(POOL_SIZE)  # netfem pool refuses work beyond it
    shell:
        "netfem pool --seed {wildcards.seed} --size {params.size}"
        " --seed-density {params.density} --short-fiber-tol {params.short} --out {output} > {log} 2>&1"


rule pool_stats:
    """Statistics and pictures of the network pools (fibers, lengths, connectivity, Ω)."""
    input: POOLS
    output:
        png=report(result(layout.pool_stats("png")), caption=caption(layout.pool_stats()), category="Networks"),
        json=result(layout.pool_stats("json")),
    log: log_of("pool_stats")
    benchmark: benchmark_of("pool_stats")
    resources: mem_mb=1000, runtime=5
    shell:
        "netfem pool-stats {input} --out {output.png} --json {output.json} > {log} 2>&1"
