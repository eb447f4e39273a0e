rule network_pool:
    """A pool of Voronoi fiber networks from one seed (paper §2.2.1)."""
    output:
        f"{RESULTS}/networks/pool-{{seed}}.nc",
    params:
        size=config["network"]["pool_size"],
        density=config["network"]["seed_density"],
        short=config["network"]["short_fiber_tol"],
    log:
        f"{RESULTS}/logs/network_pool/pool-{{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/network_pool/pool-{{seed}}.tsv"
    threads: 1
    resources:
        mem_mb=lambda w: 500 + config["network"]["pool_size"],
        runtime=lambda w: 5 + config["network"]["pool_size"] // 20,
    shell:
        "netfem pool --seed {wildcards.seed} --size {params.size}"
        " --seed-density {params.density} --short-fiber-tol {params.short} --out {output} > {log} 2>&1"


rule pool_stats:
    """Statistics and pictures of the network pools (fibers, lengths, connectivity, Ω)."""
    input:
        expand(f"{RESULTS}/networks/pool-{{seed}}.nc", seed=config["seeds"]),
    output:
        png=report(f"{RESULTS}/figures/network_pools.png", caption="../report/network_pools.rst",
                   category="Networks"),
        json=f"{RESULTS}/figures/network_pools.json",
    log:
        f"{RESULTS}/logs/pool_stats.log",
    benchmark:
        f"{RESULTS}/benchmarks/pool_stats.tsv"
    threads: 1
    resources:
        mem_mb=lambda w: 1000,
        runtime=5,
    shell:
        "netfem pool-stats {input} --out {output.png} --json {output.json} > {log} 2>&1"
