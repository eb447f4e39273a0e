#!/usr/bin/env bash
# Set up netfem on a fresh machine (Debian/Ubuntu, Python >= 3.11):
#   - the system libraries the gmsh wheel's libgmsh.so needs (X11/GL), if missing;
#   - a virtual environment .venv with netfem and its dependencies at the exact
#     tested versions of constraints.txt (pyproject.toml holds compatible ranges).
# Idempotent and quick when everything is already in place.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON=${PYTHON:-python3}
VENV=.venv
STAMP=$VENV/.netfem-installed

log() { printf '[setup] %s\n' "$*" >&2; }

"$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 11))' \
  || { log "Python >= 3.11 required, found $("$PYTHON" --version)"; exit 1; }

if [ ! -x "$VENV/bin/python" ]; then
  log "creating $VENV"
  "$PYTHON" -m venv "$VENV"
fi

# The stamp records both files: editing the ranges or the tested versions reinstalls.
want=$(sha256sum pyproject.toml constraints.txt | sha256sum | cut -d' ' -f1)
if [ ! -f "$STAMP" ] || [ "$(cat "$STAMP")" != "$want" ]; then
  log "installing netfem and the tested versions of constraints.txt into $VENV"
  # a failed install stops here (pipefail), rather than stamping what was there before
  if ! "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
      -c constraints.txt -e ".[test,slurm]" 2>&1 | { grep -v -i "is ignored" >&2 || true; }; then
    log "pip install failed"; exit 1
  fi
  "$VENV/bin/python" -c "import netfem, numba, gmsh, meshio, xarray, netCDF4, snakemake" \
    || { log "installation failed"; exit 1; }
  echo "$want" > "$STAMP"
fi

# gmsh's shared library needs X11/GL system libraries that a bare Debian lacks
# (docs/facts.md, "Software stack"). Install them only when loading libgmsh fails.
if ! "$VENV/bin/python" -c "import gmsh; gmsh.initialize(interruptible=False); gmsh.finalize()" >/dev/null 2>&1; then
  log "gmsh cannot load its system libraries; installing them with apt-get"
  if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends \
    libglu1-mesa libgl1 libxcursor1 libxft2 libxinerama1 libgomp1 >/dev/null
  "$VENV/bin/python" -c "import gmsh; gmsh.initialize(interruptible=False); gmsh.finalize()" \
    || { log "gmsh still fails to load"; exit 1; }
fi
log "ready: $VENV"
