"""Periodic and Dirichlet constraints of the membrane unit cell, by DOF elimination.

Boundary conditions (paper Sec. 4): u_z = 0 on z = 0; u_x = u_y = 0 at the origin;
periodic on the x faces and on the y faces; on the top face z = t either u_z prescribed
(strain control of the thickness) or traction-free. The top face's in-plane displacements
are always free (a frictionless platen).

Periodicity is written for the displacement split u = H X + w with w periodic,
w(X + L e_x) = w(X) and w(X + L e_y) = w(X), so that

    u(X + L e_alpha) = u(X) + L H e_alpha,   alpha in {x, y}.

Two choices of the in-plane macroscopic gradient H (a 2 x 2 block):

- ``in_plane: fixed`` (default): H = 0, i.e. u(X + L) = u(X). The cell cannot change its
  in-plane size on average. This is the paper's setting and the physics of the hot press
  it models (Li et al., ref. 28): a membrane that is large compared to its pitch, pressed
  between plates, cannot expand laterally on average (its outer rim and the platen
  friction confine it), so the material displaced by the thickness compression must flow
  into the holes. That lateral confinement produces the in-plane compressive stress that
  buckles the ligaments into the alternating-ellipse pattern.
- ``in_plane: free``: H_xx, H_yy and H_xy = H_yx are extra unknowns with zero conjugate
  force, i.e. the cell-averaged in-plane first Piola-Kirchhoff stress vanishes (a free,
  unconfined membrane; the antisymmetric part of H, a rigid rotation, is excluded). Under
  pure thickness compression the homogeneous state F = diag(lambda, lambda, 1 + eps) is
  then an exact equilibrium with stress-free hole walls: the holes just scale and never
  buckle, so this option cannot reproduce the pattern transformation (tested).

Eliminated DOFs: each slave node's w equals its periodic master's; Dirichlet DOFs carry
prescribed values. The reduced unknowns are the masters' free components, numbered node
by node through the thickness (a banded-friendly order), followed by the macro DOFs.

Why not scikit-fem's own tools: ``skfem.condense`` eliminates Dirichlet DOFs only, and its
periodic meshes (``MeshHex1DG.periodic``) identify matched faces, which gives H = 0 but has
no place for the macro DOFs of ``in_plane: free``. The elimination here is one integer map
(``element_map``) that the scatter of ``fe.assembly`` uses directly, so no full matrix and
no product T^T K T is formed; done the scikit-fem way (full ``asm`` then T^T K T with a
sparse T), the same reduced tangent (equal to round-off, tests/test_fe_skfem.py) costs
0.81 s against 0.024 s per evaluation without the material on the default mesh
(benchmarks/bench_fe_assembly.py, numbers in ``fe.assembly``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smpvisco.fe.mesh import CellMesh

IN_PLANE_MODES = ("fixed", "free")

# dF/da_m for the macro DOFs a = (H_xx, H_yy, H_xy = H_yx)
FREE_MACRO = np.array(
    [
        [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
        [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]],
        [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
    ]
)


@dataclass(frozen=True)
class DofMap:
    free_index: np.ndarray  # (n_nodes, 3): reduced index (slaves share the master's) or -1
    prescribed: np.ndarray  # (n_nodes, 3) bool
    n_nodal: int
    macro: np.ndarray  # (n_macro, 3, 3)
    element_map: np.ndarray  # (n_el, 24 + n_macro)
    top_controlled: bool
    in_plane: str

    @property
    def n_macro(self) -> int:
        return self.macro.shape[0]

    @property
    def n(self) -> int:
        return self.n_nodal + self.n_macro

    def expand(self, a: np.ndarray, prescribed_values: np.ndarray):
        """Full periodic field w (n_nodes, 3) and macro gradient H (3, 3) from reduced a."""
        w = np.where(self.prescribed, prescribed_values, 0.0)
        free = ~self.prescribed
        w[free] = a[self.free_index[free]]
        H = np.einsum("m,mij->ij", a[self.n_nodal :], self.macro) if self.n_macro else None
        return w, H

    def restrict(self, w: np.ndarray, H: np.ndarray | None) -> np.ndarray:
        """Reduced vector from a full periodic field (reads each master's value)."""
        a = np.zeros(self.n)
        free = ~self.prescribed
        a[self.free_index[free]] = w[free]
        if self.n_macro:
            H = np.zeros((3, 3)) if H is None else H
            a[self.n_nodal :] = [H[0, 0], H[1, 1], 0.5 * (H[0, 1] + H[1, 0])]
        return a


def origin_node(cell: CellMesh) -> int:
    d = np.linalg.norm(cell.points, axis=1)
    node = int(np.argmin(d))
    if d[node] > 1e-12 * cell.size:
        raise ValueError("mesh has no node at the origin")
    return node


def build_dofmap(cell: CellMesh, conn: np.ndarray, in_plane="fixed", top="prescribed") -> DofMap:
    if in_plane not in IN_PLANE_MODES:
        raise ValueError(f"in_plane must be one of {IN_PLANE_MODES}, got {in_plane!r}")
    if top not in ("prescribed", "free"):
        raise ValueError(f"top must be 'prescribed' or 'free', got {top!r}")
    n_nodes = cell.n_nodes
    master = cell.periodic_master
    presc = np.zeros((n_nodes, 3), dtype=bool)
    presc[cell.bottom_nodes(), 2] = True
    if top == "prescribed":
        presc[cell.top_nodes(), 2] = True
    presc[origin_node(cell), :2] = True
    presc = presc[master]  # slaves inherit their master's constraints

    # number master nodes by (in-plane node, layer) so through-thickness neighbours are close
    n_layers = int(cell.layer_of_node.max()) + 1
    n2d = n_nodes // n_layers
    masters = np.flatnonzero(master == np.arange(n_nodes))
    order = masters[np.lexsort((cell.layer_of_node[masters], masters % n2d))]
    free_mask = ~presc[order]
    numbered = np.full((len(order), 3), -1, dtype=np.int64)
    numbered[free_mask] = np.arange(int(free_mask.sum()))  # node by node, x y z
    index = np.full((n_nodes, 3), -1, dtype=np.int64)
    index[order] = numbered
    n_nodal = int(free_mask.sum())
    free_index = index[master]
    free_index[presc] = -1

    macro = FREE_MACRO.copy() if in_plane == "free" else np.zeros((0, 3, 3))
    el = free_index[conn].reshape(conn.shape[0], 24)
    if macro.shape[0]:
        el = np.concatenate(
            [el, np.tile(n_nodal + np.arange(macro.shape[0]), (conn.shape[0], 1))], axis=1
        )
    return DofMap(
        free_index=free_index,
        prescribed=presc,
        n_nodal=n_nodal,
        macro=macro,
        element_map=el,
        top_controlled=top == "prescribed",
        in_plane=in_plane,
    )


def dirichlet_dofmap(conn: np.ndarray, prescribed: np.ndarray) -> DofMap:
    """A DofMap without periodicity: ``prescribed`` (n_nodes, 3) marks the fixed DOFs."""
    prescribed = np.asarray(prescribed, dtype=bool)
    free_index = np.full(prescribed.shape, -1, dtype=np.int64)
    free_index[~prescribed] = np.arange(int((~prescribed).sum()))
    return DofMap(
        free_index=free_index,
        prescribed=prescribed,
        n_nodal=int((~prescribed).sum()),
        macro=np.zeros((0, 3, 3)),
        element_map=free_index[conn].reshape(conn.shape[0], 24),
        top_controlled=False,
        in_plane="none",
    )
