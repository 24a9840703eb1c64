"""The assembled, constrained membrane problem: residual and tangent in reduced DOFs.

r(a) = T^T f_int(u(a)) - f_ext,  K(a) = dr/da,  where a are the reduced unknowns of
``periodic.DofMap`` and u(a) = H X + w. Prescribed values (u_z on the top face under strain
control) enter through ``prescribed_values``. The time spent in the constitutive update,
in the element kernels plus scatter, and in the linear solver is accumulated in
``Timers`` for the benchmark (CPU time of the process, so that other jobs on the machine
do not count).

Assembly routes (``Problem.assembly``): "compiled" (default), the numba element loop of
``smpvisco.fe.assembly_kernel`` writing straight into the reduced residual and CSC data
through a scatter map built once per problem; "numpy", the reference route
(``assembly.element_response`` + ``ScatterPattern``). tests/test_fe_assembly_kernel.py
compares the two.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from smpvisco.fe.assembly import (
    Constitutive,
    Discretisation,
    ScatterPattern,
    discretise,
    element_response,
)
from smpvisco.fe.assembly_kernel import ScatterMap, reduced_response
from smpvisco.fe.mesh import CellMesh
from smpvisco.fe.periodic import DofMap, build_dofmap


@dataclass
class Timers:
    constitutive: float = 0.0
    assembly: float = 0.0
    solve: float = 0.0
    eigen: float = 0.0
    newton_iterations: int = 0
    evaluations: int = 0

    def as_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class Evaluation:
    ok: bool
    r: np.ndarray | None = None
    K: object = None
    state: object = None
    theta: np.ndarray | None = None
    pressure: np.ndarray | None = None
    force_scale: float = float("nan")
    min_J: float = float("nan")


class _TimedConstitutive:
    """Constitutive wrapper that books the material time separately."""

    def __init__(self, constitutive: Constitutive, timers: Timers):
        self.c = constitutive
        self.timers = timers
        self.pressure = constitutive.pressure
        self.dpressure = constitutive.dpressure

    def isochoric(self, F, state, dt, tangent):
        t0 = time.process_time()
        out = self.c.isochoric(F, state, dt, tangent)
        self.timers.constitutive += time.process_time() - t0
        return out


@dataclass
class Problem:
    cell: CellMesh | None
    disc: Discretisation
    constitutive: Constitutive
    dofmap: DofMap
    pattern: ScatterPattern
    length_scale: float = 1.0
    timers: Timers = field(default_factory=Timers)
    assembly: str = "compiled"
    _scatter_map: ScatterMap | None = field(default=None, repr=False, compare=False)

    ASSEMBLY_ROUTES = ("compiled", "numpy")

    @property
    def scatter_map(self) -> ScatterMap:
        """Element DOF pair -> CSC data position, built on first use (once per problem)."""
        if self._scatter_map is None:
            self._scatter_map = ScatterMap.from_pattern(self.dofmap.element_map, self.pattern)
        return self._scatter_map

    @classmethod
    def from_parts(
        cls, disc: Discretisation, constitutive: Constitutive, dofmap: DofMap, length_scale=1.0
    ) -> Problem:
        """A problem on any hexahedral mesh with any DofMap (e.g. ``dirichlet_dofmap``)."""
        pattern = ScatterPattern.build(dofmap.element_map, dofmap.n)
        return cls(None, disc, constitutive, dofmap, pattern, float(length_scale))

    @classmethod
    def build(
        cls,
        cell: CellMesh,
        constitutive: Constitutive,
        in_plane: str = "fixed",
        top: str = "prescribed",
        disc: Discretisation | None = None,
        timers: Timers | None = None,
        *,
        assembly: str = "compiled",
    ) -> Problem:
        disc = discretise(cell) if disc is None else disc
        dofmap = build_dofmap(cell, disc.conn, in_plane=in_plane, top=top)
        pattern = ScatterPattern.build(dofmap.element_map, dofmap.n)
        return cls(
            cell,
            disc,
            constitutive,
            dofmap,
            pattern,
            cell.geometry.pitch,
            timers or Timers(),
            assembly=assembly,
        )

    def with_top(self, top: str) -> Problem:
        """Same mesh and material, other top-face condition (shares discretisation, timers)."""
        return Problem.build(
            self.cell,
            self.constitutive,
            self.dofmap.in_plane,
            top,
            self.disc,
            self.timers,
            assembly=self.assembly,
        )

    @property
    def n(self) -> int:
        return self.dofmap.n

    def prescribed_values(self, top_uz: float = 0.0) -> np.ndarray:
        values = np.zeros((self.cell.n_nodes, 3))
        if self.dofmap.top_controlled:
            values[self.cell.top_nodes(), 2] = top_uz
        return values

    def fields(self, a: np.ndarray, prescribed: np.ndarray):
        return self.dofmap.expand(a, prescribed)

    def displacement(self, a: np.ndarray, prescribed: np.ndarray) -> np.ndarray:
        """Total nodal displacement u = H X + w, (n_nodes, 3)."""
        w, H = self.fields(a, prescribed)
        return w if H is None else w + self.disc.points @ H.T

    def evaluate(
        self,
        a: np.ndarray,
        prescribed: np.ndarray,
        state,
        dt_reduced,
        f_ext: np.ndarray | None = None,
        tangent: bool = True,
    ) -> Evaluation:
        if self.assembly not in self.ASSEMBLY_ROUTES:
            raise ValueError(
                f"assembly must be one of {self.ASSEMBLY_ROUTES}, got {self.assembly!r}"
            )
        if self.assembly == "compiled":
            return self._evaluate_compiled(a, prescribed, state, dt_reduced, f_ext, tangent)
        t0 = time.process_time()
        t_mat0 = self.timers.constitutive
        w, H = self.fields(a, prescribed)
        er = element_response(
            self.disc,
            _TimedConstitutive(self.constitutive, self.timers),
            w,
            H,
            self.dofmap.macro,
            state=state,
            dt_reduced=dt_reduced,
            tangent=tangent,
        )
        self.timers.evaluations += 1
        if er.f is None:
            self._book(t0, t_mat0)
            return Evaluation(ok=False, min_J=er.min_J)
        r = self.pattern.vector(er.f)
        scale = float(np.linalg.norm(self.pattern.vector(np.abs(er.f))))
        if f_ext is not None:
            r = r - f_ext
        K = self.pattern.matrix(er.K) if tangent else None
        self._book(t0, t_mat0)
        return Evaluation(
            ok=True,
            r=r,
            K=K,
            state=er.state,
            theta=er.theta,
            pressure=er.pressure,
            force_scale=scale,
            min_J=er.min_J,
        )

    def _evaluate_compiled(self, a, prescribed, state, dt_reduced, f_ext, tangent):
        t0 = time.process_time()
        t_mat0 = self.timers.constitutive
        res = reduced_response(
            self.disc,
            _TimedConstitutive(self.constitutive, self.timers),
            self.fields(a, prescribed),
            self.dofmap.macro,
            state=state,
            dt_reduced=dt_reduced,
            tangent=tangent,
            scatter=(self.pattern, self.scatter_map),
        )
        self.timers.evaluations += 1
        self._book(t0, t_mat0)
        if res.r is None:
            return Evaluation(ok=False, min_J=res.min_J)
        r = res.r if f_ext is None else res.r - f_ext
        return Evaluation(
            ok=True,
            r=r,
            K=res.K,
            state=res.state,
            theta=res.theta,
            pressure=res.pressure,
            force_scale=float(np.linalg.norm(res.scale)),
            min_J=res.min_J,
        )

    def nodal_forces(self, a, prescribed, state, dt_reduced) -> np.ndarray:
        """Assembled internal nodal forces (n_nodes, 3) without constraints (reactions)."""
        w, H = self.fields(a, prescribed)
        er = element_response(
            self.disc,
            self.constitutive,
            w,
            H,
            self.dofmap.macro,
            state=state,
            dt_reduced=dt_reduced,
            tangent=False,
        )
        fe = er.f[:, :24].reshape(-1, 8, 3)
        out = np.zeros((self.disc.points.shape[0], 3))
        np.add.at(out, self.disc.conn, fe)
        return out

    def _book(self, t0: float, t_mat0: float) -> None:
        elapsed = time.process_time() - t0
        self.timers.assembly += elapsed - (self.timers.constitutive - t_mat0)
