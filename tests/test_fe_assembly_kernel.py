"""The compiled assembly (fe.assembly_kernel: element loop scattering straight into the CSC
data) against the NumPy reference route (fe.assembly.element_response + ScatterPattern).

Both routes share the material point and the mesh data; everything after the material
(kinematics, pressure terms, the contraction with the gradients, the condensed rank-one
term, the scatter into the reduced periodic numbering) is computed independently.
"""

import dataclasses

import numpy as np
import pytest

from smpvisco.fe.assembly import constitutive_from_material
from smpvisco.fe.mesh import CellGeometry, build_block_cell, build_unit_cell
from smpvisco.fe.problem import Problem
from smpvisco.mechanics.material import ViscoelasticMaterial

MAT = ViscoelasticMaterial(
    0.1, 700.0, G=np.array([5.0, 20.0, 40.0, 3.0]), tau=np.array([1e3, 1.0, 1e-3, 1e12])
)
ELASTIC = ViscoelasticMaterial(0.5, 700.0, G=np.array([]), tau=np.array([]))
# The routes sum the same Gauss-point terms in another order and form F^-1, J by cofactors
# instead of LU: they differ by a few 1e-16 x the largest entry (measured <= 1e-15). 1e-13
# leaves a factor of 100 for that and fails for any wrong factor, index or DOF map (O(1)).
RTOL = 1e-13


def _state(problem, rng, amplitude):
    """Reduced unknowns of a random deformation (``amplitude`` x pitch), the top pressed by
    2 %, and the material history after one viscous step from half of it."""
    a = amplitude * problem.length_scale * rng.standard_normal(problem.n)
    prescribed = problem.prescribed_values(-0.02 * problem.cell.geometry.thickness)
    state0 = problem.constitutive.initial_state((problem.disc.n_elements, problem.disc.n_quad))
    first = problem.evaluate(0.5 * a, prescribed, state0, 0.3, tangent=False)
    assert first.ok
    return a, prescribed, first.state


def _cells():
    block = build_block_cell(n=2, size=1.0, thickness=0.5, layers=2, distortion=0.2, seed=4)
    geometry = CellGeometry(
        pitch=1.0,
        radius_over_pitch=0.4,
        thickness_over_pitch=0.25,
        ellipticity=0.01,
        ellipse_angle_deg=20.0,
        n_theta=2,
        n_radial=2,
        layers=2,
        radial_growth=1.5,
    )
    holey = build_unit_cell(geometry)
    # random nodal displacements of a few % of the smallest element (none inverts)
    return {"block": (block, 0.03), "holey": (holey, 0.005)}


CELLS = _cells()


@pytest.mark.parametrize("cell_name", sorted(CELLS))
@pytest.mark.parametrize("in_plane", ["fixed", "free"])
@pytest.mark.parametrize("material", [MAT, ELASTIC], ids=["viscous", "elastic"])
@pytest.mark.parametrize("dt", [0.0, 0.7, np.inf])
def test_compiled_assembly_equals_numpy_route(cell_name, in_plane, material, dt):
    rng = np.random.default_rng(11)
    cell, amplitude = CELLS[cell_name]
    compiled = Problem.build(cell, constitutive_from_material(material), in_plane)
    reference = dataclasses.replace(compiled, assembly="numpy")
    a, prescribed, state = _state(compiled, rng, amplitude)
    f_ext = rng.standard_normal(compiled.n)
    for tangent in (True, False):
        ev = compiled.evaluate(a, prescribed, state, dt, f_ext, tangent=tangent)
        ref = reference.evaluate(a, prescribed, state, dt, f_ext, tangent=tangent)
        assert ev.ok and ref.ok
        scale = np.abs(ref.r + f_ext).max()  # the internal forces, not their residual
        assert np.abs(ev.r - ref.r).max() <= RTOL * scale
        assert abs(ev.force_scale - ref.force_scale) <= RTOL * ref.force_scale
        np.testing.assert_allclose(ev.theta, ref.theta, rtol=RTOL, atol=0)
        np.testing.assert_allclose(ev.pressure, ref.pressure, rtol=1e-12, atol=1e-12)
        assert ev.min_J == pytest.approx(ref.min_J, rel=RTOL)
        np.testing.assert_array_equal(ev.state, ref.state)  # the same material call
        if tangent:
            assert ev.K.shape == ref.K.shape and ev.K.nnz == ref.K.nnz
            np.testing.assert_array_equal(ev.K.indices, ref.K.indices)
            assert np.abs(ev.K.data - ref.K.data).max() <= RTOL * np.abs(ref.K.data).max()
        else:
            assert ev.K is None and ref.K is None


def test_compiled_assembly_rejects_inverted_elements_like_the_reference():
    cell = CELLS["block"][0]
    compiled = Problem.build(cell, constitutive_from_material(MAT), "fixed")
    reference = dataclasses.replace(compiled, assembly="numpy")
    state = compiled.constitutive.initial_state((compiled.disc.n_elements, compiled.disc.n_quad))
    crush = compiled.prescribed_values(-1.5 * cell.geometry.thickness)  # top below bottom
    a = np.zeros(compiled.n)
    ev, ref = (p.evaluate(a, crush, state, 0.1) for p in (compiled, reference))
    assert not ev.ok and not ref.ok
    assert ev.min_J == pytest.approx(ref.min_J, rel=RTOL) and ev.min_J <= 0


def test_unknown_assembly_route_is_refused():
    problem = Problem.build(CELLS["block"][0], constitutive_from_material(MAT), "fixed")
    bad = dataclasses.replace(problem, assembly="fortran")
    state = problem.constitutive.initial_state((problem.disc.n_elements, problem.disc.n_quad))
    with pytest.raises(ValueError, match="assembly must be one of"):
        bad.evaluate(np.zeros(problem.n), problem.prescribed_values(0.0), state, 0.0)
