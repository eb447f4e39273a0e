rule mesh:
    """All-hex mesh of the eighth cell sphere in the unit cube (gmsh)."""
    output:
        msh=f"{RESULTS}/meshes/{{mesh}}.msh",
        vtu=f"{RESULTS}/meshes/{{mesh}}.vtu",
    params:
        # plain numbers, so that Snakemake records them and reruns on a change
        fraction=lambda w: mesh_spec(config, w.mesh).cell_fraction,
        n=lambda w: mesh_spec(config, w.mesh).n,
        m=lambda w: mesh_spec(config, w.mesh).m,
        k=lambda w: mesh_spec(config, w.mesh).k,
        out_dir=lambda w, output: str(Path(output.msh).parent),
    log:
        f"{RESULTS}/logs/mesh/{{mesh}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/mesh/{{mesh}}.tsv"
    threads: 1
    resources:
        mem_mb=lambda w: 500 + mesh_elements(w.mesh) // 10,
        runtime=5,
    shell:
        "netfem mesh --name {wildcards.mesh} --cell-fraction {params.fraction}"
        " --n {params.n} --m {params.m} --k {params.k}"
        " --out-dir {params.out_dir} > {log} 2>&1"
