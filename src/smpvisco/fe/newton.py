"""Newton-Raphson on the reduced system with the consistent tangent, and the linear solver.

Linear solver: SuperLU (``scipy.sparse.linalg.splu``), the only sparse direct solver
installed. Measured on this machine (benchmarks/bench_membrane.py), the minimum-degree
ordering on K + K^T (``permc_spec='MMD_AT_PLUS_A'``) with SuperLU's symmetric mode
(diagonal pivots preferred) beats the default COLAMD on these quasi-two-dimensional
single-layer meshes. Symmetric mode has a second use: when the row permutation equals the
column permutation the factorisation is P K P^T = L U with U = D L^T for a symmetric K,
so the number of negative diagonal entries of U is the number of negative eigenvalues of K
(Sylvester's law of inertia): a free stability check at every converged step.

Optional linear solver (``SolverOptions.linear_solver = "pardiso"``): PARDISO of Intel
oneMKL through pypardiso (requirements-pardiso.txt; without it SuperLU is used, with a
warning). K is symmetric (the consistent tangent of a hyperelastic-type incremental
potential), so only its upper triangle is factorised, as symmetric indefinite
(Bunch-Kaufman LDL^T, mtype -2), and the ordering and symbolic factorisation (PARDISO's
phase 11) are computed once per sparsity pattern and reused by every later factorisation
(phase 22): the pattern of the reduced tangent is fixed per problem. The negative
eigenvalue count is PARDISO's inertia (None when a pivot had to be perturbed, then the
stepping recounts with SuperLU). Measured on the 27-term tangent (benchmarks/bench_membrane.py
--solvers, one thread, CPU): factorisation + solve 4.5 ms against SuperLU's 12 ms on the
default mesh (2,286 DOFs), 23 against 73 ms on the 2,048-hexahedra mesh (8,686 DOFs);
the solutions agree to 3e-12 relative (tests/test_fe_pardiso.py).

Convergence: ||r|| <= max(rtol * s, atol_force), where s = ||sum_e |f_e| || is the size of
the internal forces without cancellation (meaningful also when reactions vanish), and
atol_force a floor for the unloaded state.

Globalisation: an invalid trial (an element with J <= 0 or a non-finite stress) is halved.
With ``line_search`` (used for branch switching) a trial is also halved until
||r|| decreases (Armijo-type backtracking on the residual norm).

Why not ``skfem.solve``: it wraps scipy's ``spsolve``, which factorises with the default
COLAMD ordering, keeps no factorisation and reports no pivots, and scikit-fem has no
nonlinear solver. On the tangent of the default mesh (2286 reduced DOFs, compressed
state), ``skfem.solve`` took 0.043-0.064 s against 0.009-0.013 s for the SuperLU
factorisation + solve here, 4.6-5.1x (two runs of benchmarks/bench_fe_assembly.py), and the
factorisation gives the inertia count for free.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from smpvisco.core.errors import InputError
from smpvisco.core.options import options_from_mapping
from smpvisco.core.schema import schema_defaults
from smpvisco.fe.problem import Evaluation, Problem

log = logging.getLogger(__name__)
LINEAR_SOLVERS = ("superlu", "pardiso")


@dataclass(frozen=True)
@schema_defaults("membrane", "/$defs/membrane/properties/solver")
class SolverOptions:
    max_iterations: int
    rtol: float
    atol: float  # x shear modulus x pitch^2
    line_search: bool
    max_halvings: int
    divergence: float  # growth over the best residual (after 4 iterations): failure
    permc_spec: str
    symmetric_mode: bool
    linear_solver: str
    threads: int  # of the material update (fe.assembly.constitutive_from_material)

    @classmethod
    def from_dict(cls, d: dict | None, source: str = "config.yaml:membrane.solver"):
        """Options from a mapping; an unknown key or a value of the wrong type (a string
        where a number belongs) raises ``InputError`` naming ``source`` and the key.

        Parameters
        ----------
        d : dict or None
            Field values (None or empty: the defaults).
        source : str
            Where the mapping comes from, for the message.

        Returns
        -------
        SolverOptions
        """
        return typed_options(cls, d, source)


_TYPE_CHECKS = {
    "int": ("an integer", lambda v: isinstance(v, int | np.integer) and not isinstance(v, bool)),
    "float": (
        "a number",
        lambda v: isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool),
    ),
    "bool": ("true or false", lambda v: isinstance(v, bool | np.bool_)),
    "str": ("a string", lambda v: isinstance(v, str)),
}


def typed_options(cls, mapping, source: str):
    """``options_from_mapping`` with every value checked against its field's type.

    Parameters
    ----------
    cls : type
        An options dataclass whose fields are annotated int, float, bool or str.
    mapping : dict or None
    source : str
        Where the mapping comes from (the ``InputError`` source).

    Returns
    -------
    object
        ``cls`` instance.
    """
    values = dict(mapping or {})
    fields = cls.__dataclass_fields__
    for key in sorted(set(values) & set(fields)):
        annotation = fields[key].type
        name = annotation if isinstance(annotation, str) else annotation.__name__
        if name not in _TYPE_CHECKS:
            continue
        expected, ok = _TYPE_CHECKS[name]
        if not ok(values[key]):
            value = values[key]
            raise InputError(
                source, f"must be {expected}, got {value!r} ({type(value).__name__})", key
            )
    try:
        return options_from_mapping(cls, values, "keys")
    except ValueError as exc:
        raise InputError(source, str(exc)) from None


class Factorization:
    """SuperLU factorisation with an inertia count when it is available."""

    def __init__(self, K, permc_spec: str = "MMD_AT_PLUS_A", symmetric_mode: bool = True):
        opts = {"SymmetricMode": True} if symmetric_mode else {}
        self.lu = spla.splu(
            K,
            permc_spec=permc_spec,
            diag_pivot_thresh=0.0 if symmetric_mode else None,
            options=opts,
        )

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self.lu.solve(b)

    @property
    def negative_pivots(self) -> int | None:
        """Number of negative eigenvalues of a symmetric K, or None if not determinable."""
        if not np.array_equal(self.lu.perm_r, self.lu.perm_c):
            return None
        return int(np.count_nonzero(self.lu.U.diagonal() < 0))


class PardisoFactorization:
    """PARDISO LDL^T of the symmetric K (upper triangle), analysis reused per pattern."""

    def __init__(self, K):
        pattern = _pardiso_pattern(K)
        self.solver, self.upper = pattern.solver, pattern.upper(K)
        self._call(22, np.zeros((K.shape[0], 1)))
        perturbed = int(self.solver.iparm[13])
        self._negative = None if perturbed else int(self.solver.iparm[22])

    def _call(self, phase: int, b: np.ndarray) -> np.ndarray:
        import pypardiso

        self.solver.set_phase(phase)
        try:
            return self.solver._call_pardiso(self.upper, b)
        except pypardiso.pardiso_wrapper.PyPardisoError as exc:
            raise RuntimeError(f"PARDISO: {exc}") from None

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self._call(33, np.ascontiguousarray(b, dtype=float).reshape(-1, 1)).ravel()

    @property
    def negative_pivots(self) -> int | None:
        """Number of negative eigenvalues of K (PARDISO's inertia), or None if perturbed."""
        return self._negative


class _PardisoPattern:
    """The upper triangle of one CSC pattern as PARDISO's CSR arrays, and its analysis.

    The lower triangle of a CSC matrix (rows >= column) read as CSR is the upper triangle of
    its transpose, which is K itself: the arrays are reused without a conversion.
    """

    def __init__(self, K):
        import pypardiso

        n = K.shape[0]
        columns = np.repeat(np.arange(n), np.diff(K.indptr))
        keep = K.indices >= columns
        self.positions = np.flatnonzero(keep)
        indptr = np.concatenate([[0], np.cumsum(np.bincount(columns[keep], minlength=n))])
        self.indices = K.indices[keep].astype(np.int32)
        self.indptr = indptr.astype(np.int32)
        self.key = (K.indptr, K.indices)
        self.solver = pypardiso.PyPardisoSolver(mtype=-2)
        self.solver.msglvl = 0
        self.solver.set_phase(11)
        self.solver._call_pardiso(self.upper(K), np.zeros((n, 1)))

    def upper(self, K):
        return sp.csr_matrix((K.data[self.positions], self.indices, self.indptr), K.shape)

    def matches(self, K) -> bool:
        indptr, indices = self.key
        return (K.indptr is indptr and K.indices is indices) or (
            np.array_equal(K.indptr, indptr) and np.array_equal(K.indices, indices)
        )


_PARDISO_PATTERNS: list[_PardisoPattern] = []
_PARDISO_KEPT = 4  # patterns (and analyses) kept: a problem and its other top conditions


def _pardiso_pattern(K) -> _PardisoPattern:
    for i, pattern in enumerate(_PARDISO_PATTERNS):
        if pattern.matches(K):
            _PARDISO_PATTERNS.insert(0, _PARDISO_PATTERNS.pop(i))
            return pattern
    if not K.has_sorted_indices:
        raise ValueError("PARDISO needs sorted indices in each column of K")
    pattern = _PardisoPattern(K)
    _PARDISO_PATTERNS.insert(0, pattern)
    for old in _PARDISO_PATTERNS[_PARDISO_KEPT:]:
        old.solver.free_memory(everything=True)
    del _PARDISO_PATTERNS[_PARDISO_KEPT:]
    return pattern


def pardiso_available() -> bool:
    """Whether pypardiso (and MKL) can be imported."""
    try:
        import pypardiso  # noqa: F401
    except (ImportError, OSError):
        return False
    return True


_warned_fallback = []


def factorize(K, options: SolverOptions):
    """Factorisation of K with the solver named in ``options`` (SuperLU or PARDISO).

    Parameters
    ----------
    K : scipy.sparse.csc_matrix
        The reduced tangent (symmetric, sorted indices).
    options : SolverOptions

    Returns
    -------
    Factorization or PardisoFactorization
        With ``solve(b)`` and ``negative_pivots``.
    """
    if options.linear_solver not in LINEAR_SOLVERS:
        raise ValueError(
            f"linear_solver must be one of {LINEAR_SOLVERS}, got {options.linear_solver!r}"
        )
    if options.linear_solver == "pardiso":
        if pardiso_available():
            return PardisoFactorization(K)
        if not _warned_fallback:
            log.warning("pypardiso is not installed (requirements-pardiso.txt): using SuperLU")
            _warned_fallback.append(True)
    return Factorization(K, options.permc_spec, options.symmetric_mode)


@dataclass
class NewtonResult:
    converged: bool
    a: np.ndarray
    evaluation: Evaluation | None
    iterations: int
    residuals: list = field(default_factory=list)
    negative_pivots: int | None = None
    message: str = ""
    halvings: int = 0
    # the evaluation at ``a`` with the tangent, when ``evaluation`` was made without it
    reevaluate: object = None

    def tangent(self):
        """K at the returned state, evaluated again if Newton's lazy tangent left it out."""
        if self.evaluation.K is None and self.reevaluate is not None:
            self.evaluation = self.reevaluate()
        return self.evaluation.K


def _inertia(factorization) -> int | None:
    """Negative eigenvalues by the factorisation (None without one). Counted on return only:
    SuperLU's count builds the whole U factor, about 4 ms on the default mesh, and only the
    last factorisation's count is reported."""
    return None if factorization is None else factorization.negative_pivots


def _line_search(problem, step, args, options, *, tangent):
    """The trial a + alpha du of a Newton step (step = (a, du, |r(a)|)): alpha halved while
    the trial is invalid or, with ``options.line_search``, does not decrease the residual.
    Returns (alpha, trial evaluation, its residual norm, halvings), None when it fails."""
    a, du, rnorm = step
    alpha = 1.0
    for halved in range(options.max_halvings + 1):
        trial = problem.evaluate(a + alpha * du, *args, tangent=tangent)
        if trial.ok:
            tnorm = float(np.linalg.norm(trial.r))
            if not options.line_search or tnorm <= (1.0 - 1e-4 * alpha) * rnorm:
                return alpha, trial, tnorm, halved
        alpha *= 0.5
    return None


def _expects_convergence(residuals, tol: float) -> bool:
    """Whether the next residual is predicted at or below ``tol``: quadratic convergence,
    r_(k+1) = C r_k^2 with C = r_k / r_(k-1)^2 from the last two residuals."""
    if len(residuals) < 2:
        return False
    previous, latest = residuals[-2], residuals[-1]
    if not (0.0 < latest < previous):
        return False
    return latest**3 / previous**2 <= tol


def newton(
    problem: Problem,
    a0: np.ndarray,
    prescribed: np.ndarray,
    state_n,
    dt_reduced,
    *,
    f_ext: np.ndarray | None = None,
    options: SolverOptions | None = None,
    lazy_tangent: bool = False,
) -> NewtonResult:
    """Solve r(a) = 0 from a0 with the material history ``state_n`` over ``dt_reduced``.

    ``lazy_tangent``: a trial that quadratic convergence predicts to converge
    (:func:`_expects_convergence`) is evaluated without the tangent (about a third of the
    material update and the matrix assembly), which a converged state does not need; if
    it does not converge after all, it is evaluated again with the tangent. The iterates,
    residuals and the inertia are bitwise those without it; the returned evaluation may
    then have K = None.
    """
    options = options or SolverOptions()
    timers = problem.timers
    atol = options.atol * problem.constitutive.shear_modulus * problem.length_scale**2
    a = a0.copy()
    args = (prescribed, state_n, dt_reduced, f_ext)
    ev = problem.evaluate(a, *args)
    if not ev.ok:
        return NewtonResult(False, a, None, 0, [], message="invalid start (J <= 0)")
    residuals = [float(np.linalg.norm(ev.r))]
    last = None  # the latest factorisation: its inertia, counted once on return
    halvings = 0
    for it in range(1, options.max_iterations + 1):
        rnorm = residuals[-1]
        if rnorm <= max(options.rtol * ev.force_scale, atol):
            out = NewtonResult(True, a, ev, it - 1, residuals, _inertia(last), "converged")
            return replace(out, halvings=halvings, reevaluate=partial(problem.evaluate, a, *args))
        # an early rise is normal (the first step of a nearly incompressible solid); a
        # residual far above the best one after a few iterations is not
        if not np.isfinite(rnorm) or (
            it > 4 and rnorm > options.divergence * max(min(residuals), atol)
        ):
            return NewtonResult(
                False, a, ev, it - 1, residuals, _inertia(last), "diverged", halvings
            )
        if ev.K is None:  # predicted to converge but did not: the tangent after all
            ev = problem.evaluate(a, *args)
        t0 = time.process_time()
        try:
            lu = factorize(ev.K, options)
            du = -lu.solve(ev.r)
        except RuntimeError as exc:  # singular factorisation
            timers.solve += time.process_time() - t0
            return NewtonResult(False, a, ev, it - 1, residuals, _inertia(last), f"solver: {exc}")
        timers.solve += time.process_time() - t0
        last = lu
        timers.newton_iterations += 1

        tol = max(options.rtol * ev.force_scale, atol)
        tangent = not (lazy_tangent and _expects_convergence(residuals, tol))
        step = _line_search(problem, (a, du, rnorm), args, options, tangent=tangent)
        if step is None:
            halvings += options.max_halvings + 1
            return NewtonResult(
                False, a, ev, it, residuals, _inertia(last), "line search failed", halvings
            )
        alpha, trial, tnorm, halved = step
        halvings += halved
        a = a + alpha * du
        ev = trial
        residuals.append(tnorm)
    converged = residuals[-1] <= max(options.rtol * ev.force_scale, atol)
    message = "converged" if converged else "too many iterations"
    out = NewtonResult(converged, a, ev, options.max_iterations, residuals, _inertia(last), message)
    return replace(out, halvings=halvings, reevaluate=partial(problem.evaluate, a, *args))
