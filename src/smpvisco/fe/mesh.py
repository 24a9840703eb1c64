"""Structured hexahedral mesh of the periodic membrane unit cell (paper Fig. 7).

The unit cell is the square [0, L] x [0, L] x [0, t] with L = 2 * pitch: it holds 2 x 2
holes so that the alternating-ellipse buckling pattern (neighbouring holes ovalise along
perpendicular axes) fits in it. Hole k sits at the centre of its square quarter-cell of side
``pitch``; hole 0 (bottom-left) is an ellipse whose major axis is ``ellipticity`` (paper:
0.14 %) longer than its minor axis, with the same area as the circle (the imperfection that
biases the buckling mode).

O-grid: each quarter-cell is split into four sectors, one per side of the square. A node of
sector s at tangential parameter t in [0, 1] and radial parameter s_r in [0, 1] sits at

    X = (1 - s_r) * X_hole(theta) + s_r * X_square(t),   theta = -45 deg + 90 deg * (s + t),

with ``n_theta`` elements along each sector (a quarter of the hole) and ``n_radial`` across
the ligament. The outer ring of every quarter-cell lies on the lattice of spacing
pitch / n_theta and is computed from integer lattice indices, so nodes shared by
neighbouring quarter-cells and the node pairs on opposite periodic faces (x = 0 / x = L,
y = 0 / y = L) agree exactly, not just to round-off. ``layers`` elements through the
thickness (paper: one).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from skfem import MeshHex

from smpvisco.core.errors import InputError
from smpvisco.core.io import atomic_path
from smpvisco.core.schema import schema_defaults

# skfem's MeshHex local node order from the VTK/meshio order (see skfem.io.meshio).
VTK_TO_SKFEM_HEX = np.array([0, 4, 3, 1, 7, 5, 2, 6])
SKFEM_TO_VTK_HEX = np.argsort(VTK_TO_SKFEM_HEX)


@dataclass(frozen=True)
@schema_defaults("membrane", "/$defs/membrane/properties/geometry", "/$defs/mesh")
class CellGeometry:
    pitch: float
    radius_over_pitch: float
    thickness_over_pitch: float
    ellipticity: float  # major/minor - 1 of the bottom-left hole
    ellipse_angle_deg: float  # direction of that hole's major axis
    n_theta: int  # elements along a quarter of a hole (one O-grid sector)
    n_radial: int  # elements across the ligament
    layers: int  # elements through the thickness
    radial_growth: float  # size ratio of outermost to innermost radial element

    @property
    def radius(self) -> float:
        return self.radius_over_pitch * self.pitch

    @property
    def thickness(self) -> float:
        return self.thickness_over_pitch * self.pitch


@dataclass(frozen=True)
class CellMesh:
    geometry: CellGeometry
    mesh: MeshHex
    hole_centres: np.ndarray  # (4, 2)
    hole_nodes: np.ndarray  # (4, layers + 1, 4 * n_theta): hole-wall nodes, counter-clockwise
    periodic_master: np.ndarray  # (n_nodes,): node whose in-plane position is X mod L
    layer_of_node: np.ndarray  # (n_nodes,): node layer index 0 .. layers
    size: float  # L, the in-plane period

    @property
    def points(self) -> np.ndarray:
        """Node coordinates (n_nodes, 3)."""
        return self.mesh.p.T

    @property
    def n_nodes(self) -> int:
        return self.mesh.p.shape[1]

    @property
    def n_elements(self) -> int:
        return self.mesh.t.shape[1]

    def cells_vtk(self) -> np.ndarray:
        """Connectivity in the VTK/meshio hexahedron order, (n_elements, 8)."""
        return self.mesh.t[SKFEM_TO_VTK_HEX].T

    def bottom_nodes(self) -> np.ndarray:
        return np.flatnonzero(self.layer_of_node == 0)

    def top_nodes(self) -> np.ndarray:
        return np.flatnonzero(self.layer_of_node == self.geometry.layers)


def geometry_from_config(section: dict, source="config.yaml") -> CellGeometry:
    """CellGeometry from the ``membrane.geometry`` (and ``membrane.mesh``) config entries."""
    geo = dict(section.get("geometry", {}))
    mesh = dict(section.get("mesh", {}))
    if "porosity" in geo and geo["porosity"] is not None:
        porosity = float(geo.pop("porosity"))
        if not 0.0 < porosity < np.pi / 4:
            raise InputError(source, "porosity must lie in (0, pi/4)", "membrane.geometry")
        geo["radius_over_pitch"] = float(np.sqrt(porosity / np.pi))
    else:
        geo.pop("porosity", None)
    known = set(CellGeometry.__dataclass_fields__)
    merged = {**geo, **mesh}
    unknown = set(merged) - known
    if unknown:
        raise InputError(source, f"unknown keys {sorted(unknown)}", "membrane.geometry/mesh")
    g = CellGeometry(**merged)
    validate_geometry(g, source)
    return g


def membrane_geometry(
    section: dict, mesh_key: str | None = None, source="config.yaml:membrane"
) -> CellGeometry:
    """The unit cell of the ``membrane:`` config section: its geometry and one mesh entry.

    Parameters
    ----------
    section : dict
        The ``membrane:`` section of config.yaml.
    mesh_key : str, optional
        Which mesh entry to use (``mesh``, ``mesh_ci``, ...); default ``section["mesh_key"]``,
        or ``"mesh"`` when the section names none.
    source : str
        Where the section came from, for error messages.

    Returns
    -------
    CellGeometry
        Validated geometry; ``InputError`` naming the key when the mesh entry is missing.
    """
    key = mesh_key if mesh_key is not None else section.get("mesh_key", "mesh")
    if key not in section:
        raise InputError(source, f"no mesh settings {key!r}", key)
    return geometry_from_config(
        {"geometry": section.get("geometry", {}), "mesh": section[key]}, source
    )


def validate_geometry(g: CellGeometry, source="config.yaml") -> None:
    where = "membrane.geometry"
    if not 0.0 < g.radius_over_pitch < 0.5:
        raise InputError(source, "radius/pitch must lie in (0, 0.5) (holes may not touch)", where)
    if g.pitch <= 0 or g.thickness_over_pitch <= 0:
        raise InputError(source, "pitch and thickness must be positive", where)
    if g.ellipticity < 0 or g.ellipticity > 0.5:
        raise InputError(source, "ellipticity must lie in [0, 0.5]", where)
    for name in ("n_theta", "n_radial", "layers"):
        if int(getattr(g, name)) < 1:
            raise InputError(source, f"{name} must be a positive integer", "membrane.mesh")
    if g.radial_growth <= 0:
        raise InputError(source, "radial_growth must be positive", "membrane.mesh")


def _radial_parameters(n: int, growth: float) -> np.ndarray:
    """n + 1 values from 0 to 1, element sizes growing geometrically by ``growth`` overall."""
    if n == 1 or abs(growth - 1.0) < 1e-12:
        return np.linspace(0.0, 1.0, n + 1)
    q = growth ** (1.0 / (n - 1))
    sizes = q ** np.arange(n)
    return np.concatenate([[0.0], np.cumsum(sizes) / sizes.sum()])


def _hole_outline(g: CellGeometry, hole: int, centre: np.ndarray, theta: np.ndarray):
    """Hole-wall points at polar parameter theta; hole 0 is the area-preserving ellipse."""
    r = g.radius
    if hole == 0 and g.ellipticity > 0:
        a = r * np.sqrt(1.0 + g.ellipticity)
        b = r / np.sqrt(1.0 + g.ellipticity)
        phi = np.deg2rad(g.ellipse_angle_deg)
        # parametrise by the polar angle so that the sectors still face their square sides
        local = theta - phi
        rho = a * b / np.sqrt((b * np.cos(local)) ** 2 + (a * np.sin(local)) ** 2)
    else:
        rho = np.full_like(theta, r)
    return centre + np.stack([rho * np.cos(theta), rho * np.sin(theta)], axis=-1)


def build_unit_cell(g: CellGeometry) -> CellMesh:
    """The periodic unit cell of four holes (2 x 2 O-grids, one layer of hexahedra per
    ``layers``), extruded through the thickness."""
    validate_geometry(g)
    nt, nl = int(g.n_theta), int(g.layers)
    h = g.pitch / nt  # lattice spacing of the quarter-cell boundaries
    period_index = 2 * nt  # L in lattice units
    origins = np.array([[0, 0], [nt, 0], [0, nt], [nt, nt]])  # lattice origin per hole
    centres = (origins + 0.5 * nt) * h
    points2d, lattice_of, lattice_keys, ids = _plane_nodes(g, origins, centres)
    n2d = len(points2d)
    master2d = _periodic_master_2d(lattice_of, lattice_keys, period_index)
    quads = _plane_quads(ids)
    mesh = _extrude(points2d, quads, g.thickness, nl)
    layer_of_node = np.repeat(np.arange(nl + 1), n2d)
    periodic_master = (layer_of_node * n2d + np.tile(master2d, nl + 1)).astype(int)
    hole_nodes = np.stack([ids[:, 0, :] + lay * n2d for lay in range(nl + 1)], axis=1)
    return CellMesh(
        geometry=g,
        mesh=mesh,
        hole_centres=centres,
        hole_nodes=hole_nodes,
        periodic_master=periodic_master,
        layer_of_node=layer_of_node,
        size=float(period_index * h),
    )


def _quarter_ring(nt: int) -> np.ndarray:
    """Lattice indices of the outer ring of a quarter-cell with lattice origin (0, 0),
    counter-clockwise from its bottom-right corner: right, top, left, bottom sides."""
    k = np.arange(nt)
    return np.concatenate(
        [
            np.stack([np.full(nt, nt), k], axis=1),
            np.stack([nt - k, np.full(nt, nt)], axis=1),
            np.stack([np.zeros(nt, dtype=int), nt - k], axis=1),
            np.stack([k, np.zeros(nt, dtype=int)], axis=1),
        ]
    )


def _plane_nodes(g: CellGeometry, origins: np.ndarray, centres: np.ndarray):
    """2D nodes of the four O-grids: (points, lattice index per node or (-1, -1) for inner
    nodes, node id per lattice index, ids[hole, radial, angular])."""
    nt, nr = int(g.n_theta), int(g.n_radial)
    h = g.pitch / nt
    n_ang = 4 * nt
    ring = _quarter_ring(nt)
    theta = np.deg2rad(-45.0 + 90.0 * (np.arange(n_ang) / nt))
    s_r = _radial_parameters(nr, g.radial_growth)
    # Outer lattice nodes shared between quarter-cells: key by integer lattice index.
    lattice_keys = {}
    points2d = []
    lattice_of = []
    ids = np.empty((4, nr + 1, n_ang), dtype=int)
    for hole in range(4):
        lat = ring + origins[hole]
        outer = lat * h
        inner = _hole_outline(g, hole, centres[hole], theta)
        for i in range(nr + 1):
            for j in range(n_ang):
                if i == nr:
                    key = (int(lat[j, 0]), int(lat[j, 1]))
                    if key not in lattice_keys:
                        lattice_keys[key] = len(points2d)
                        points2d.append(outer[j])
                        lattice_of.append(key)
                    ids[hole, i, j] = lattice_keys[key]
                else:
                    ids[hole, i, j] = len(points2d)
                    points2d.append((1.0 - s_r[i]) * inner[j] + s_r[i] * outer[j])
                    lattice_of.append((-1, -1))
    return np.asarray(points2d), np.asarray(lattice_of), lattice_keys, ids


def _periodic_master_2d(lattice_of, lattice_keys, period_index: int) -> np.ndarray:
    """Periodic master in 2D: lattice node (I mod 2nt, J mod 2nt); inner nodes are their
    own."""
    master2d = np.arange(len(lattice_of))
    on_lattice = lattice_of[:, 0] >= 0
    reduced = lattice_of % period_index
    for node in np.flatnonzero(on_lattice):
        master2d[node] = lattice_keys[(int(reduced[node, 0]), int(reduced[node, 1]))]
    return master2d


def _plane_quads(ids: np.ndarray) -> np.ndarray:
    """2D quads (counter-clockwise: radial out, then around the hole)."""
    nr, n_ang = ids.shape[1] - 1, ids.shape[2]
    quads = []
    for hole in range(4):
        i = np.arange(nr)[:, None]
        j = np.arange(n_ang)[None, :]
        jn = (j + 1) % n_ang
        q = np.stack(
            [ids[hole, i, j], ids[hole, i + 1, j], ids[hole, i + 1, jn], ids[hole, i, jn]],
            axis=-1,
        )
        quads.append(q.reshape(-1, 4))
    return np.concatenate(quads)


def _extrude(points2d: np.ndarray, quads: np.ndarray, thickness: float, layers: int) -> MeshHex:
    """Hexahedra through the thickness: node id = layer * n2d + id2d."""
    n2d = len(points2d)
    z = np.linspace(0.0, thickness, layers + 1)
    p = np.concatenate([np.column_stack([points2d, np.full(n2d, zl)]) for zl in z])
    hexes_vtk = np.concatenate(
        [
            np.concatenate([quads + lay * n2d, quads + (lay + 1) * n2d], axis=1)
            for lay in range(layers)
        ]
    )
    t = hexes_vtk[:, VTK_TO_SKFEM_HEX].T
    return MeshHex(np.ascontiguousarray(p.T), np.ascontiguousarray(t))


def to_meshio(cell: CellMesh, point_data=None, cell_data=None):
    import meshio

    cd = None if cell_data is None else {k: [np.asarray(v)] for k, v in cell_data.items()}
    return meshio.Mesh(
        cell.points, [("hexahedron", cell.cells_vtk())], point_data=point_data, cell_data=cd
    )


def write_mesh(cell: CellMesh, path) -> None:
    """Write the undeformed mesh (any meshio format by suffix, e.g. .vtu or .xdmf)."""
    with atomic_path(path) as tmp:
        to_meshio(cell).write(tmp, file_format=_meshio_format(path))


def _meshio_format(path) -> str:
    suffix = str(path).rsplit(".", 1)[-1].lower()
    return {"vtu": "vtu", "xdmf": "xdmf", "vtk": "vtk", "msh": "gmsh"}.get(suffix, suffix)


def build_block_cell(
    n: int = 4,
    size: float = 2.0,
    thickness: float = 0.5,
    layers: int = 1,
    distortion: float = 0.0,
    seed: int = 0,
) -> CellMesh:
    """A periodic cell without holes: n x n x layers hexahedra on [0, size]^2 x [0, t].

    Interior nodes are moved randomly by up to ``distortion`` x element size (in-plane,
    and through the thickness for interior layers) so that tests see a distorted mesh;
    the periodic faces stay matched exactly.
    """
    h = size / n
    i, j, lay = np.meshgrid(
        np.arange(n + 1), np.arange(n + 1), np.arange(layers + 1), indexing="ij"
    )
    i, j, lay = i.ravel(), j.ravel(), lay.ravel()
    p = np.column_stack([i * h, j * h, lay * thickness / layers]).astype(float)
    rng = np.random.default_rng(seed)
    inner = (i > 0) & (i < n) & (j > 0) & (j < n)
    p[inner, :2] += distortion * h * rng.uniform(-1, 1, (int(inner.sum()), 2))
    mid = inner & (lay > 0) & (lay < layers)  # face nodes stay put: faces must match
    p[mid, 2] += distortion * thickness / layers * rng.uniform(-1, 1, int(mid.sum()))

    def nid(a, b, c):
        return (a * (n + 1) + b) * (layers + 1) + c

    a, b, c = np.meshgrid(np.arange(n), np.arange(n), np.arange(layers), indexing="ij")
    a, b, c = a.ravel(), b.ravel(), c.ravel()
    vtk = np.stack(
        [
            nid(a, b, c),
            nid(a + 1, b, c),
            nid(a + 1, b + 1, c),
            nid(a, b + 1, c),
            nid(a, b, c + 1),
            nid(a + 1, b, c + 1),
            nid(a + 1, b + 1, c + 1),
            nid(a, b + 1, c + 1),
        ],
        axis=1,
    )
    mesh = MeshHex(np.ascontiguousarray(p.T), np.ascontiguousarray(vtk[:, VTK_TO_SKFEM_HEX].T))
    geometry = CellGeometry(
        pitch=size / 2,
        radius_over_pitch=0.0,
        thickness_over_pitch=thickness / (size / 2),
        ellipticity=0.0,
        n_theta=n,
        n_radial=1,
        layers=layers,
    )
    return CellMesh(
        geometry=geometry,
        mesh=mesh,
        hole_centres=np.zeros((0, 2)),
        hole_nodes=np.zeros((0, layers + 1, 0), dtype=int),
        periodic_master=nid(i % n, j % n, lay),
        layer_of_node=lay,
        size=float(size),
    )
