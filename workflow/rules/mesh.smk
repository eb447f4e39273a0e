rule mesh:
    """All-hex mesh of the eighth cell sphere in the unit cube (gmsh)."""
    output:
        msh=result(layout.mesh("{mesh}", "msh")),
        vtu=result(layout.mesh("{mesh}", "vtu")),
    params:
        fraction=mesh_number("cell_fraction"), n=mesh_number("n"), m=mesh_number("m"), k=mesh_number("k"),
        out_dir=lambda w, output: str(Path(output.msh).parent),
    wildcard_constraints: mesh=CELL_IN_BOX_MESHES
    log: log_of("mesh", "{mesh}")
    benchmark: benchmark_of("mesh", "{mesh}")
    resources: mem_mb=lambda w: 500 + mesh_elements(w.mesh) // 10, runtime=5
    shell:
        "netfem mesh --name {wildcards.mesh} --cell-fraction {params.fraction}"
        " --n {params.n} --m {params.m} --k {params.k}"
        " --out-dir {params.out_dir} > {log} 2>&1"


rule mesh_large_box:
    """All-hex mesh of a small cell in the unit cube, graded radially (netfem.mesh.radial): the far field."""
    output:
        msh=result(layout.mesh("{mesh}", "msh")),
        vtu=result(layout.mesh("{mesh}", "vtu")),
    params:
        ratio=mesh_number("box_ratio"), n=mesh_number("n"), m=mesh_number("m"), k=mesh_number("k"),
        out_dir=lambda w, output: str(Path(output.msh).parent),
    wildcard_constraints: mesh=LARGE_BOX_MESHES
    log: log_of("mesh", "{mesh}")
    benchmark: benchmark_of("mesh", "{mesh}")
    resources: mem_mb=lambda w: 500 + mesh_elements(w.mesh) // 10, runtime=5
    shell:
        "netfem mesh --name {wildcards.mesh} --geometry large_box --box-ratio {params.ratio}"
        " --n {params.n} --m {params.m} --k {params.k}"
        " --out-dir {params.out_dir} > {log} 2>&1"
