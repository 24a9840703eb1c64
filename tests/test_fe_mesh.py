"""Unit-cell mesh: exact periodic node matching, geometry, imperfection, meshio output."""

import meshio
import numpy as np
import pytest

from smpvisco.core.errors import InputError
from smpvisco.fe.assembly import discretise
from smpvisco.fe.holes import aspect_and_orientation, hole_outlines, polygon_moments
from smpvisco.fe.mesh import CellGeometry, build_unit_cell, geometry_from_config, write_mesh

GEOMETRY = CellGeometry(n_theta=6, n_radial=3, layers=1)


@pytest.fixture(scope="module")
def cell():
    return build_unit_cell(GEOMETRY)


@pytest.mark.parametrize("axis", [0, 1])
def test_periodic_faces_match_exactly(cell, axis):
    X = cell.points
    L = cell.size
    other = 1 - axis
    lo = np.flatnonzero(X[:, axis] == 0.0)
    hi = np.flatnonzero(X[:, axis] == L)
    assert lo.size == hi.size > 0
    key_lo = {(X[n, other], X[n, 2]): n for n in lo}
    for n in hi:
        # bitwise-equal tangential coordinates: the lattice construction guarantees it
        m = key_lo[(X[n, other], X[n, 2])]
        assert X[n, axis] - X[m, axis] == L
        # and the periodic master of a face node is its image (or the image's own master)
        assert cell.periodic_master[n] == cell.periodic_master[m]


def test_no_other_face_nodes_and_masters_are_images(cell):
    X = cell.points
    L = cell.size
    master = cell.periodic_master
    # a slave's master sits at the slave's position modulo L, exactly
    np.testing.assert_array_equal(X[master, 2], X[:, 2])
    d = X[:, :2] - X[master, :2]
    assert np.all(np.isin(d, [0.0, L]))


def test_meshed_volume_equals_cell_minus_hole_polygons(cell):
    disc = discretise(cell)
    area_holes, _, _ = polygon_moments(hole_outlines(cell, np.zeros_like(cell.points)))
    expected = (cell.size**2 - area_holes.sum()) * GEOMETRY.thickness
    # straight-sided hexahedra tile the region exactly: only round-off remains
    assert abs(disc.volume.sum() - expected) < 1e-12 * expected
    assert np.all(disc.dx > 0)


def test_bottom_left_hole_is_the_imperfect_ellipse(cell):
    outline = hole_outlines(cell, np.zeros_like(cell.points))
    xy = outline[0]
    r = np.hypot(*(xy - cell.hole_centres[0]).T)
    a = GEOMETRY.radius * np.sqrt(1 + GEOMETRY.ellipticity)
    b = GEOMETRY.radius / np.sqrt(1 + GEOMETRY.ellipticity)
    assert abs(r.max() - a) < 1e-14 and abs(r.min() - b) < 1e-14
    # the other holes' wall nodes lie on the circle
    for k in (1, 2, 3):
        rk = np.hypot(*(outline[k] - cell.hole_centres[k]).T)
        np.testing.assert_allclose(rk, GEOMETRY.radius, rtol=1e-14)
    _, _, M = polygon_moments(outline)
    ar, angle = aspect_and_orientation(M)
    assert abs(angle[0]) < 1e-6  # major axis along x (config default)
    # polygon of 24 vertices: its aspect ratio lies within 10 % of the ellipse's excess
    assert abs((ar[0] - 1) - GEOMETRY.ellipticity) < 0.1 * GEOMETRY.ellipticity


def test_mesh_counts_and_layers():
    g = CellGeometry(n_theta=5, n_radial=2, layers=2)
    c = build_unit_cell(g)
    assert c.n_elements == 16 * 5 * 2 * 2
    assert set(np.unique(c.layer_of_node)) == {0, 1, 2}
    assert c.hole_nodes.shape == (4, 3, 20)


def test_write_and_read_vtu(tmp_path, cell):
    path = tmp_path / "cell.vtu"
    write_mesh(cell, path)
    m = meshio.read(path)
    np.testing.assert_array_equal(m.points, cell.points)
    assert m.cells_dict["hexahedron"].shape == (cell.n_elements, 8)
    # VTK node order: a positive-volume hexahedron in meshio's own convention
    from skfem.io.meshio import from_meshio

    back = from_meshio(m)
    np.testing.assert_array_equal(np.sort(back.t, axis=0), np.sort(cell.mesh.t, axis=0))


def test_geometry_from_config_porosity_and_errors():
    g = geometry_from_config({"geometry": {"porosity": 0.5026548245743669}, "mesh": {}})
    assert abs(g.radius_over_pitch - 0.4) < 1e-12  # pi r^2 / p^2 = porosity
    with pytest.raises(InputError, match="membrane.geometry"):
        geometry_from_config({"geometry": {"radius_over_pitch": 0.6}})
    with pytest.raises(InputError, match="unknown keys"):
        geometry_from_config({"geometry": {"radius": 0.3}})
