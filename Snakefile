# netfem: the parameter study of Lai et al. (J. Biomech. Eng. 2013), end to end.
#
#   snakemake -j2                              the paper's study (config/config.yaml)
#   snakemake -j2 --configfile config/ci.yaml  the reduced study (CI)
#
# Rules only wire files to `netfem` commands; the science lives in src/netfem.

from netfem.study.config import validate_config

# A --configfile given on the command line replaces the paper's config rather
# than being merged into it (a merge would add the paper's cases to CI's).
if not config:
    configfile: "config/config.yaml"


# The rules' shell commands find `netfem` on PATH (common.smk puts this
# interpreter's bin/ first); PATH is passed on to cluster jobs.
envvars:
    "PATH",


# Fails with a message naming the offending key, before any job runs.
validate_config(config)


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/mesh.smk"
include: "workflow/rules/networks.smk"
include: "workflow/rules/calibration.smk"
include: "workflow/rules/runs.smk"
include: "workflow/rules/analysis.smk"


rule all:
    input:
        all_targets(),
    default_target: True
