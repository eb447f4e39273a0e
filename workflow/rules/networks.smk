rule network_pool:
    """A pool of Voronoi fiber networks from one seed (paper §2.2.1)."""
    output:
        f"{RESULTS}/networks/pool-{{seed}}.nc",
    params:
        size=config["network"]["pool_size"],
        density=config["network"]["seed_density"],
    log:
        "logs/network_pool/pool-{seed}.log",
    threads: 1
    resources:
        mem_mb=lambda w: 500 + config["network"]["pool_size"],
        runtime=lambda w: 5 + config["network"]["pool_size"] // 20,
    conda:
        "../envs/netfem.yaml"
    shell:
        "netfem pool --seed {wildcards.seed} --size {params.size}"
        " --seed-density {params.density} --out {output} > {log} 2>&1"
