"""Mesh files: gmsh ``.msh`` 4.1 (the mesh of record) and ``.vtu`` (for ParaView).

The ``.msh`` file is binary MSH 4.1 written by gmsh itself from discrete
entities, so gmsh and meshio both read it and coordinates round-trip bit for
bit. Physical groups: volumes ``cell`` (tag 1) and ``matrix`` (tag 2);
surfaces ``x0`` ... ``z1`` (the cube faces, quads oriented out of the mesh)
and ``cell_surface`` (quads oriented out of the cell). All nodes sit in one
node block in index order and elements in runs of equal region, also in index
order, so ``read_mesh(write_mesh(m))`` returns the same arrays. The mesh's
name, cell fraction and metadata travel in a ``$NetfemMetadata`` section (one
JSON line); MSH readers skip sections they do not know (gmsh manual, "MSH file
format").
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import gmsh
import meshio
import numpy as np

from netfem.io import atomic_path, check_target, note_input
from netfem.mesh._gmsh import gmsh_session
from netfem.mesh.model import CELL, FACE_SETS, MATRIX, HexMesh
from netfem.mesh.quality import gauss_jacobians, hex_volumes, scaled_jacobian
from netfem.mesh.summary import mesh_metadata
from netfem.mesh.topology import boundary_faces, match_element_faces

#: Physical groups: name -> (dim, tag).
PHYSICAL_GROUPS = {
    "cell": (3, 1),
    "matrix": (3, 2),
    **{label: (2, 10 + i) for i, label in enumerate(FACE_SETS)},
    "cell_surface": (2, 16),
}
_REGION_GROUP = {CELL: "cell", MATRIX: "matrix"}
_GMSH_HEX, _GMSH_QUAD = 5, 3
_META_BEGIN = b"$NetfemMetadata\n"
_META_END = b"$EndNetfemMetadata\n"


class MeshFileNotFoundError(FileNotFoundError, ValueError):
    """A mesh file does not exist (a FileNotFoundError and a ValueError)."""


def _face_quads(mesh: HexMesh) -> dict[str, np.ndarray]:
    """Boundary quads of the hexes on each cube face, outward order."""
    quads, _ = boundary_faces(mesh.hexes)
    out = {}
    for label in FACE_SETS:
        nodes = np.asarray(mesh.face_nodes[label], dtype=np.int64)
        q = quads[np.all(np.isin(quads, nodes), axis=1)]
        if not np.array_equal(np.unique(q), np.unique(nodes)):
            raise ValueError(
                f"face_nodes[{label!r}] is not the node set of boundary quads of the mesh"
            )
        out[label] = q
    return out


def _region_runs(region: np.ndarray) -> list[tuple[int, int, int]]:
    """(start, stop, region) of the maximal runs of equal region."""
    if region.size == 0:
        return []
    cuts = np.nonzero(np.diff(region))[0] + 1
    starts = np.concatenate([[0], cuts])
    stops = np.concatenate([cuts, [region.size]])
    return [(int(a), int(b), int(region[a])) for a, b in zip(starts, stops)]


def _json_ready(obj):
    if isinstance(obj, dict):
        return {str(k): _json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_ready(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj


def _write_msh(mesh: HexMesh, path: Path) -> None:
    region = np.asarray(mesh.element_region)
    unknown = set(np.unique(region).tolist()) - set(_REGION_GROUP)
    if unknown:
        raise ValueError(f"element_region holds unknown region codes {sorted(unknown)}")
    face_quads = _face_quads(mesh)
    n_nodes, n_el = mesh.n_nodes, mesh.n_elements
    with gmsh_session(f"write-{mesh.name}"):
        model = gmsh.model
        runs = _region_runs(region)
        groups: dict[str, list[int]] = {name: [] for name in PHYSICAL_GROUPS}
        for i, (a, b, reg) in enumerate(runs):
            tag = i + 1
            model.addDiscreteEntity(3, tag)
            if i == 0:
                # All nodes in one block, tags = index + 1, in index order.
                model.mesh.addNodes(3, tag, np.arange(1, n_nodes + 1), mesh.nodes.ravel())
            model.mesh.addElementsByType(
                tag, _GMSH_HEX, np.arange(a + 1, b + 1), (mesh.hexes[a:b] + 1).ravel()
            )
            groups[_REGION_GROUP[reg]].append(tag)
        next_el = n_el + 1
        surfaces = [(label, face_quads[label]) for label in FACE_SETS]
        surfaces.append(("cell_surface", np.asarray(mesh.cell_surface_quads, dtype=np.int64)))
        for j, (label, quads) in enumerate(surfaces):
            tag = j + 1
            model.addDiscreteEntity(2, tag)
            model.mesh.addElementsByType(
                tag, _GMSH_QUAD, np.arange(next_el, next_el + len(quads)), (quads + 1).ravel()
            )
            next_el += len(quads)
            groups[label].append(tag)
        for name, (dim, ptag) in PHYSICAL_GROUPS.items():
            if groups[name]:
                model.addPhysicalGroup(dim, groups[name], tag=ptag, name=name)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.option.setNumber("Mesh.Binary", 1)  # exact coordinates
        gmsh.option.setNumber("Mesh.SaveAll", 0)
        gmsh.write(str(path))
    meta = {"name": mesh.name, "cell_fraction": float(mesh.cell_fraction),
            "metadata": _json_ready(mesh.metadata)}
    with open(path, "ab") as fh:
        fh.write(_META_BEGIN + json.dumps(meta, sort_keys=True).encode() + b"\n" + _META_END)


def _write_vtu(mesh: HexMesh, path: Path) -> None:
    vtu = meshio.Mesh(
        points=np.asarray(mesh.nodes, dtype=np.float64),
        cells=[("hexahedron", np.asarray(mesh.hexes, dtype=np.int64))],
        cell_data={
            "region": [np.asarray(mesh.element_region, dtype=np.int32)],
            "scaled_jacobian": [scaled_jacobian(mesh.nodes, mesh.hexes)],
            "volume": [hex_volumes(mesh.nodes, mesh.hexes)],
        },
    )
    meshio.write(path, vtu, file_format="vtu")


def write_mesh(mesh: HexMesh, msh_path: str | os.PathLike, vtu_path: str | os.PathLike | None = None) -> None:
    """Write ``mesh`` to ``msh_path`` (MSH 4.1) and, if given, ``vtu_path`` (VTK XML).

    Both writes are atomic. The ``.vtu`` carries cell data ``region`` (0 matrix,
    1 cell), ``scaled_jacobian`` (Verdict) and ``volume``.
    """
    msh_path = Path(msh_path)
    if msh_path.suffix != ".msh":
        raise ValueError(f"msh_path must end in .msh, got {str(msh_path)!r}")
    if vtu_path is not None and Path(vtu_path).suffix != ".vtu":
        raise ValueError(f"vtu_path must end in .vtu, got {str(vtu_path)!r}")
    check_target(msh_path, "mesh")
    if vtu_path is not None:
        check_target(vtu_path)
    with atomic_path(msh_path, kind="mesh") as tmp:
        _write_msh(mesh, tmp)
    if vtu_path is not None:
        with atomic_path(vtu_path) as tmp:
            _write_vtu(mesh, tmp)


def _read_metadata(path: Path) -> dict | None:
    data = path.read_bytes()
    i = data.rfind(b"\n" + _META_BEGIN)
    if i < 0:
        return None
    start = i + 1 + len(_META_BEGIN)
    j = data.find(b"\n" + _META_END, start)
    if j < 0:
        raise ValueError(f"{path}: unterminated $NetfemMetadata section")
    try:
        meta = json.loads(data[start:j].decode())
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ValueError(f"{path}: corrupt $NetfemMetadata section ({err})") from None
    if not isinstance(meta, dict) or not {"name", "cell_fraction", "metadata"} <= meta.keys():
        raise ValueError(f"{path}: $NetfemMetadata lacks name/cell_fraction/metadata")
    return meta


def read_mesh(msh_path: str | os.PathLike, name: str | None = None) -> HexMesh:
    """Read a ``.msh`` file written by ``write_mesh`` (or any all-hex MSH with the groups).

    Rebuilds the element regions from the volume groups ``cell``/``matrix``, the
    face node sets from the surface groups ``x0`` ... ``z1`` and the cell-surface
    quads (oriented out of their cell element, sorted by element) from
    ``cell_surface``. ``name`` overrides the stored name (default: the stored
    one, else the file stem). Without a ``$NetfemMetadata`` section the cell
    fraction is the meshed cell volume over the total volume and the metadata
    are recomputed.

    Raises
    ------
    MeshFileNotFoundError (a FileNotFoundError and ValueError)
        The file does not exist.
    ValueError
        The file is not a readable gmsh mesh, lacks a physical group, holds
        non-hexahedral volume elements, or an inverted element.
    """
    path = Path(msh_path)
    if not path.is_file():
        raise MeshFileNotFoundError(f"mesh file not found: {path}")
    note_input(path, "mesh")
    try:
        # meshio's gmsh reader directly: meshio.read() prints and calls sys.exit(1)
        # when a reader raises ReadError (meshio 5.3.5, _helpers._read_file).
        raw = meshio.gmsh.read(path)
    except Exception as err:  # malformed input raises ReadError, ValueError, IndexError, ...
        raise ValueError(f"{path}: not a readable gmsh mesh ({type(err).__name__}: {err})") from None
    meta = _read_metadata(path)

    tag_to_name = {}
    missing = []
    for group, (dim, _) in PHYSICAL_GROUPS.items():
        entry = raw.field_data.get(group)
        if entry is None or int(entry[1]) != dim:
            missing.append(group)
        else:
            tag_to_name[(dim, int(entry[0]))] = group
    if missing:
        raise ValueError(f"{path}: missing physical group(s) {', '.join(missing)}")
    physical = raw.cell_data.get("gmsh:physical")
    if physical is None:
        raise ValueError(f"{path}: no physical tags on elements")

    hex_blocks, region_blocks = [], []
    quads: dict[str, list[np.ndarray]] = {g: [] for g in (*FACE_SETS, "cell_surface")}
    for block, tags in zip(raw.cells, physical):
        tag = int(tags[0]) if len(tags) else -1
        if block.type in ("hexahedron",):
            group = tag_to_name.get((3, tag))
            if group is None:
                raise ValueError(f"{path}: hexahedra outside the cell/matrix groups")
            hex_blocks.append(block.data)
            region_blocks.append(np.full(len(block.data), CELL if group == "cell" else MATRIX, np.int8))
        elif block.type == "quad":
            group = tag_to_name.get((2, tag))
            if group is not None:
                quads[group].append(block.data)
        elif block.type in ("tetra", "wedge", "pyramid") or block.type.startswith("hexahedron"):
            raise ValueError(f"{path}: volume elements of type {block.type!r}; only 8-node hexahedra")
    if not hex_blocks:
        raise ValueError(f"{path}: no hexahedra")
    nodes = np.ascontiguousarray(raw.points[:, :3], dtype=np.float64)
    hexes = np.concatenate(hex_blocks).astype(np.int64)
    region = np.concatenate(region_blocks)
    if np.unique(hexes).size != nodes.shape[0]:
        raise ValueError(f"{path}: nodes not used by any hexahedron")
    if gauss_jacobians(nodes, hexes).min() <= 0.0:
        raise ValueError(f"{path}: inverted hexahedron (non-positive Jacobian)")

    def stacked(group: str) -> np.ndarray:
        return np.concatenate(quads[group]).astype(np.int64) if quads[group] else np.empty((0, 4), np.int64)

    face_nodes = {label: np.unique(stacked(label)) for label in FACE_SETS}
    cs_quads, cs_owner = match_element_faces(hexes, stacked("cell_surface"), region == CELL,
                                             f"{path}: cell_surface")
    stored_name = meta["name"] if meta else path.stem
    if meta is not None:
        cell_fraction, metadata = float(meta["cell_fraction"]), meta["metadata"]
    else:
        vol = hex_volumes(nodes, hexes)
        cell_fraction, metadata = float(vol[region == CELL].sum() / vol.sum()), {}
    mesh = HexMesh(
        name=name if name is not None else stored_name, nodes=nodes, hexes=hexes,
        element_region=region, face_nodes=face_nodes, cell_surface_quads=cs_quads,
        cell_surface_element=cs_owner, cell_fraction=cell_fraction, metadata=metadata,
    )
    if meta is None:
        metadata.update(mesh_metadata(mesh))  # a foreign file: derive what we can
    return mesh
