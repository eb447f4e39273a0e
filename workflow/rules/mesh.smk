rule mesh:
    """All-hex mesh of the eighth cell sphere in the unit cube (gmsh)."""
    output:
        msh=f"{RESULTS}/meshes/{{mesh}}.msh",
        vtu=f"{RESULTS}/meshes/{{mesh}}.vtu",
    params:
        spec=lambda w: mesh_spec(config, w.mesh),
        out_dir=lambda w, output: str(Path(output.msh).parent),
    log:
        "logs/mesh/{mesh}.log",
    threads: 1
    resources:
        mem_mb=lambda w: 500 + mesh_elements(w.mesh) // 10,
        runtime=5,
    conda:
        "../envs/netfem.yaml"
    shell:
        "netfem mesh --name {wildcards.mesh} --cell-fraction {params.spec.cell_fraction}"
        " --n {params.spec.n} --m {params.spec.m} --k {params.spec.k}"
        " --out-dir {params.out_dir} > {log} 2>&1"
