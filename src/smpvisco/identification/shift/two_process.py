"""Two relaxation processes with shift laws of their own: a thermorheologically complex
candidate beside the single master curve, fitted to the relaxation segments themselves.

Time-temperature superposition assumes one a(T) for every relaxation time. Where two
mechanisms with different activation share the transition (segmental and chain modes in
the softening zone), each isotherm is a piece of a master curve whose shape changes with
temperature; the chain of neighbour shifts follows one of them at each end, and the card
built on the joined curve is wrong in the zone that joins them, by far more than the
overlaps' small misfit suggests. This module fits both hypotheses to the same points (each
isotherm's log10 E at its own times) and says how far their predictions differ:

- single process: E(t, T) = E_eq + sum_i g_i exp(-t / (tau_i a(T)));
- two processes: E(t, T) = E_eq + sum_i g_i exp(-t / (tau_i a(T)))
  + sum_i h_i exp(-t / (tau_i a_2(T))),

with log10 a(T_j) = f(T_j) + e_j at each isotherm j (f the law the shift step selected, e_j
a residual shift per isotherm, the reference's fixed: so a is free at the isotherms, as the
shift factors are) and log10 a_2(T_j) = f_2(T_j) + e_j, f_2 a second law of the same family
with free parameters (0 at T_ref), so that the second set of modes moves against the first
by f_2 - f. The moduli lie on one grid of ``TAU_PER_DECADE`` relaxation times per decade
over the reduced times of the data. For given laws the moduli are a non-negative linear
least-squares problem (variable projection: only the shifts and the law are iterated), in
relative residuals (the points' noise is a fixed fraction of E). A small ridge on the moduli
keeps the modes that no point sees near zero: they do not change the fit, but would change a
prediction outside the data (the glassy end of a sweep).

The two hypotheses are compared by AICc on the same points; the two-process model's Akaike
weight w says how strongly the data prefer it. The predicted difference between the two
models (:mod:`smpvisco.identification.shift.two_process_predictions`), times w, is the
superposition's error of a card built on one master curve:
:mod:`smpvisco.analysis.uncertainty.superposition_bands` widens the bands by it. Where the
data superpose, the second law is not needed, w is small and the two models predict the
same.

Only relaxation segments (a master curve in reduced time) are fitted: frequency sweeps are
not yet covered, and a given master curve has no isotherms to compare.

References
----------
Plazek, D. J. (1965). Temperature dependence of the viscoelastic behavior of polystyrene.
Journal of Physical Chemistry 69, 3480-3487 (the softening zone and the terminal zone shift
differently).
Golub, G. and Pereyra, V. (2003). Separable nonlinear least squares: the variable projection
method and its applications. Inverse Problems 19, R1-R26.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from smpvisco.identification.shift.function import ShiftFunction

TAU_PER_DECADE = 4
LN10 = float(np.log(10.0))
# step of the law parameters' finite differences (relative): the laws are smooth and cheap
LAW_STEP = 1e-6
# a column whose gradient of the half sum of squares is below -this would lower it: the
# relative residuals are ~1e-3 per point, so 1e-10 is far below any gain that matters
KKT_TOLERANCE = 1e-10
# active-set steps tried from the last solution before an NNLS from scratch
ACTIVE_SET_STEPS = 3
# relative change of the cost at which the iteration stops: AICc needs the sum of squares to
# ~1e-4 (n ln(rss ratio) to 0.1 for n ~ 1000); the default 1e-8 spends most iterations below
COST_TOLERANCE = 1e-6
# relative eigenvalue of J^T J below which a parameter direction counts as unmoved
SIGMA_RCOND = 1e-12
# a linearised one-sigma step that raises the sum of squares by more than this many s^2 is
# shortened to the one-sigma contour (sigma_models), by this many bisections
CONTOUR_SLACK = 2.0
CONTOUR_BISECTIONS = 8
# evaluations per start: on the complex specimen the better start converges in 15-27, the
# other stops here worse; on the kinked one both end within 0.3 % of each other's sum of
# squares. A two-process fit cut short only understates the second process
MAX_EVALUATIONS = 40
# ridge on the moduli, relative to the largest measured modulus: a mode of that size costs
# 1e-8 in the relative sum of squares (the noise's is ~n 1e-5), an unseen mode of 1e6 times
# it costs more than any fit gains by it
RIDGE = 1e-4
# relative starting offsets of the second law's parameters: the iteration starts from the
# single-process law, where the two laws' gradients coincide, so it is pushed off it both ways
SECOND_LAW_STARTS = (0.9, 1.1)


@dataclass(frozen=True)
class LawFamily:
    """A shift law family with free parameters, 0 at ``T_ref``."""

    kind: str
    template: dict

    def start(self) -> np.ndarray:
        t = self.template
        if self.kind == "polynomial":
            return np.asarray(t["coefficients"][:-1], dtype=float)
        if self.kind == "wlf":
            return np.array([t["C1"], t["C2"]], dtype=float)
        if self.kind == "arrhenius":
            return np.array([t["Ea"]], dtype=float)
        return np.array([t["Ea"], t["C1"], t["C2"]], dtype=float)

    def law(self, p) -> object:
        t, p = self.template, np.asarray(p, dtype=float)
        if self.kind == "polynomial":
            coefficients = [*p, 0.0]
            coefficients[-1] = -float(np.polyval(coefficients, t["T_ref"]))
            return ShiftFunction.polynomial(coefficients)
        if self.kind == "wlf":
            return ShiftFunction.wlf(p[0], abs(p[1]), t["T_ref"])
        if self.kind == "arrhenius":
            return ShiftFunction.arrhenius(p[0], t["T_ref"])
        return ShiftFunction.from_dict(
            {**t, "Ea": float(p[0]), "C1": float(p[1]), "C2": abs(float(p[2]))}
        )


def law_family(shift_fit: dict) -> LawFamily:
    """The selected law's family; the table law has no parameters, so the polynomial's."""
    kind = shift_fit["selected"]
    if kind == "table" or not shift_fit.get(kind):
        kind = "polynomial"
    return LawFamily(kind, {**shift_fit[kind], "T_ref": float(shift_fit["T_ref"])})


@dataclass(frozen=True)
class SegmentPoints:
    """The relaxation segments' points (log10 of the raw time, modulus, isotherm index)
    and the isotherms (temperature, the chain's shift factor, the reference's index)."""

    log10_t: np.ndarray
    E: np.ndarray
    isotherm: np.ndarray
    temperature_C: np.ndarray
    log10_aT: np.ndarray
    reference: int

    @classmethod
    def from_master_curve(cls, master_curve: pd.DataFrame, factors: pd.DataFrame):
        factors = factors.sort_values("temperature_C")
        labels = factors["segment"].astype(str).tolist()
        isotherm = master_curve["segment"].astype(str).map({s: i for i, s in enumerate(labels)})
        log10_aT = factors["log10_aT"].to_numpy(float)
        index = isotherm.to_numpy(int)
        return cls(
            master_curve["log10_t_reduced"].to_numpy(float) + log10_aT[index],
            10.0 ** master_curve["log10_E"].to_numpy(float),
            index,
            factors["temperature_C"].to_numpy(float),
            log10_aT,
            int(np.argmin(np.abs(log10_aT))),
        )

    def windows(self) -> np.ndarray:
        """Each isotherm's [first, last] log10 raw time."""
        out = np.empty((self.temperature_C.size, 2))
        for j in range(self.temperature_C.size):
            times = self.log10_t[self.isotherm == j]
            out[j] = (np.min(times), np.max(times))
        return out


def tau_grid(log10_t_reduced) -> np.ndarray:
    """log10 tau every 1/``TAU_PER_DECADE`` decade over the whole decades of the data."""
    lo, hi = np.floor(np.min(log10_t_reduced)), np.ceil(np.max(log10_t_reduced))
    return np.linspace(lo, hi, int(round((hi - lo) * TAU_PER_DECADE)) + 1)


def _columns(log10_tau, log10_t, log10_a) -> np.ndarray:
    exponent = np.minimum(log10_t[:, None] - log10_a[:, None] - log10_tau[None, :], 30.0)
    return np.exp(-(10.0**exponent))


def _design(points: SegmentPoints, log10_tau, isotherm_shifts) -> np.ndarray:
    """Columns E_eq, then each process's modes at its shifts (one per isotherm)."""
    blocks = [np.ones((points.E.size, 1))]
    for shifts in isotherm_shifts:
        blocks.append(_columns(log10_tau, points.log10_t, shifts[points.isotherm]))
    design = np.hstack(blocks) / points.E[:, None]
    ridge = RIDGE / float(np.max(points.E)) * np.eye(design.shape[1])
    ridge[0, 0] = 0.0  # the equilibrium modulus is seen by every point
    return np.vstack([design, ridge])


def _moduli(points, log10_tau, isotherm_shifts, active=None):
    """The non-negative moduli, the residual (data rows, then the ridge's) and the design.

    ``active``: the columns active at a nearby solution. Their unconstrained least squares
    is the NNLS solution when it is positive and no other column would lower the residual
    (the Karush-Kuhn-Tucker conditions); along an iteration the active set rarely changes,
    and that solve is a fraction of an NNLS from scratch."""
    from scipy.optimize import nnls

    design = _design(points, log10_tau, isotherm_shifts)
    target = np.concatenate([np.ones(points.E.size), np.zeros(design.shape[1])])
    for _ in range(ACTIVE_SET_STEPS if active is not None else 0):
        if not np.any(active):
            break
        moduli = np.zeros(design.shape[1])
        moduli[active] = np.linalg.lstsq(design[:, active], target, rcond=None)[0]
        if np.any(moduli[active] <= 0):  # leave the columns that went negative, solve again
            active = active & (moduli > 0)
            continue
        r = design @ moduli - target
        if np.all((design.T @ r)[~active] >= -KKT_TOLERANCE):
            return moduli, r, design
        break
    moduli, _ = nnls(design, target, maxiter=50 * design.shape[1])
    return moduli, design @ moduli - target, design


def _shift_gradient(points, log10_tau, isotherm_shifts, moduli) -> list[np.ndarray]:
    """d(design @ moduli) / d(shift of process q at the point's isotherm), per process."""
    out = []
    for q, shifts in enumerate(isotherm_shifts):
        g = moduli[1 + q * log10_tau.size : 1 + (q + 1) * log10_tau.size]
        u = np.minimum(
            points.log10_t[:, None] - shifts[points.isotherm][:, None] - log10_tau[None, :], 30.0
        )
        power = 10.0**u
        out.append((np.exp(-power) * power * LN10) @ g / points.E)
    return out


@dataclass(frozen=True)
class _Hypothesis:
    """The parameters of one hypothesis: the isotherms' residual shifts (the reference's
    fixed: it sets the time scale) and, for two processes, the second law's parameters."""

    points: SegmentPoints
    family: LawFamily
    first: object
    two: bool

    def unpack(self, p):
        free = np.arange(self.points.temperature_C.size) != self.points.reference
        residual = self.points.log10_aT - np.asarray(
            self.first.log10a(self.points.temperature_C), dtype=float
        )
        residual[free] = p[: int(free.sum())]
        laws = [self.first]
        if self.two:
            laws.append(self.family.law(p[int(free.sum()) :]))
        return residual, laws

    def shifts(self, p) -> list[np.ndarray]:
        residual, laws = self.unpack(p)
        T = self.points.temperature_C
        return [np.asarray(law.log10a(T), dtype=float) + residual for law in laws]


def _jacobian_of_shifts(hypothesis, p) -> list[np.ndarray]:
    """d(isotherm shifts of process q) / dp by central differences of the laws alone."""
    base = hypothesis.shifts(p)
    out = [np.zeros((base[0].size, p.size)) for _ in base]
    for k in range(p.size):
        h = LAW_STEP * max(abs(p[k]), 1.0)
        up, down = p.copy(), p.copy()
        up[k] += h
        down[k] -= h
        pairs = zip(hypothesis.shifts(up), hypothesis.shifts(down), strict=True)
        for q, (a, b) in enumerate(pairs):
            out[q][:, k] = (a - b) / (2 * h)
    return out


def parameter_scale(p) -> np.ndarray:
    """Each parameter's typical step: a tenth of its size, at least 0.01 (the residual
    shifts are decades near 0, the laws' parameters span 1e-6 to 1e5)."""
    return np.abs(np.asarray(p, dtype=float)) * 0.1 + 1e-2


class _Problem:
    """The variable-projection problem of one hypothesis: residual and Kaufman's Jacobian,
    J = P_perp (dA/dp) c, P_perp the projection off the active columns of the design A at
    the moduli c (Golub and Pereyra 2003, section 3). The last evaluation is kept: the
    iteration asks for the residual and the Jacobian at the same parameters, and its active
    set starts the next solve."""

    def __init__(self, hypothesis: _Hypothesis, log10_tau):
        self.hypothesis, self.log10_tau = hypothesis, np.asarray(log10_tau, dtype=float)
        self.points = hypothesis.points
        self.last = {}

    def evaluate(self, p) -> dict:
        last = self.last
        if last.get("p") is None or not np.array_equal(last["p"], p):
            shifts = self.hypothesis.shifts(p)
            active = last["moduli"] > 0 if "moduli" in last else None
            moduli, r, design = _moduli(self.points, self.log10_tau, shifts, active)
            last.update(p=np.array(p, copy=True), shifts=shifts, moduli=moduli, r=r)
            last["design"] = design
        return last

    def residual(self, p) -> np.ndarray:
        try:
            return self.evaluate(p)["r"]
        except ValueError:  # a law undefined at a data temperature (WLF past its pole)
            columns = 1 + self.log10_tau.size * (1 + self.hypothesis.two)
            return np.full(self.points.E.size + columns, 1e3)

    def jacobian(self, p) -> np.ndarray:
        state = self.evaluate(p)
        moduli, design = state["moduli"], state["design"]
        gradients = _shift_gradient(self.points, self.log10_tau, state["shifts"], moduli)
        derivative = np.zeros((state["r"].size, len(p)))
        for g, ds in zip(gradients, _jacobian_of_shifts(self.hypothesis, p), strict=True):
            derivative[: self.points.E.size] += g[:, None] * ds[self.points.isotherm]
        q, _ = np.linalg.qr(design[:, moduli > 0])
        return derivative - q @ (q.T @ derivative)


def _fit(hypothesis: _Hypothesis, log10_tau, starts) -> dict:
    """The parameters of least relative residual (:class:`_Problem`) from ``starts``."""
    from scipy.optimize import least_squares

    problem = _Problem(hypothesis, log10_tau)
    best = None
    for start in starts:
        solution = least_squares(
            problem.residual,
            start,
            jac=problem.jacobian,
            x_scale=parameter_scale(start),
            ftol=COST_TOLERANCE,
            max_nfev=MAX_EVALUATIONS,
        )
        if best is None or solution.cost < best.cost:
            best = solution
    out = _model(problem, best.x)
    r = np.asarray(problem.evaluate(best.x)["r"])[: hypothesis.points.E.size]
    out.update(rss=float(r @ r), parameters=int(np.count_nonzero(out["moduli"]) + best.x.size))
    return out, problem, best.x


def _model(problem: _Problem, p) -> dict:
    """The model at parameters ``p``: its laws, residual shifts and (re-solved) moduli."""
    residual_shift, laws = problem.hypothesis.unpack(p)
    return {
        "laws": [law.to_dict() for law in laws],
        "residual_shift": residual_shift.tolist(),
        "moduli": problem.evaluate(p)["moduli"].tolist(),
    }


def sigma_models(problem: _Problem, p, dof: int) -> list[dict]:
    """The fitted model moved by one standard deviation along each principal axis of its
    parameters' covariance, s^2 (J^T J)^-1 (J Kaufman's Jacobian at the minimum, s^2 the
    residual variance rss / dof), the moduli re-solved at each: their predictions' spread
    about the fit's is its linearised standard error on any grid (:func:`model_spread`).

    The axes are those of the parameters in units of :func:`parameter_scale`, so that the
    laws' large parameters and the residual shifts compare. Directions the data do not fix
    have a large variance and move the model far: that is the point, a prediction that
    rests on them is uncertain. But where the linearisation fails the step overshoots into
    models the data reject; it is then shortened to the one-sigma contour of the actual sum
    of squares (:func:`_contour_step`). Axes whose J^T J eigenvalue is below
    ``SIGMA_RCOND`` of the largest are left out: numerically null, they would move the model
    without bound."""
    scale = parameter_scale(p)  # the axes in units of each parameter's size, as iterated
    jacobian = problem.jacobian(p) * scale
    r = np.asarray(problem.evaluate(p)["r"])
    s2 = float(r @ r) / max(dof, 1)
    values, vectors = np.linalg.eigh(jacobian.T @ jacobian)
    keep = values > SIGMA_RCOND * np.max(values)
    models = []
    for value, vector in zip(values[keep], vectors.T[keep], strict=True):
        step = _contour_step(problem, p, scale * np.sqrt(s2 / value) * vector, s2)
        models.append(_model(problem, p + step))
    problem.evaluate(p)
    return models


def _sum_of_squares(problem: _Problem, p) -> float:
    r = np.asarray(problem.evaluate(p)["r"])[: problem.points.E.size]
    return float(r @ r)


def _contour_step(problem: _Problem, p, step, s2: float) -> np.ndarray:
    """``step`` (the linearised one-sigma step along an axis) shortened to the actual
    one-sigma contour, sum of squares = minimum + s^2, where it rises past twice that: along
    a direction the data barely fix the linearisation steps far beyond the contour, into
    models that the data reject (a step out of a law's domain counts as such). Bisection on
    the fraction of the step, ``CONTOUR_BISECTIONS`` times."""
    base = _sum_of_squares(problem, p)

    def rise(fraction):
        try:
            return _sum_of_squares(problem, p + fraction * step) - base
        except ValueError:  # a law undefined at a data temperature (WLF past its pole)
            return np.inf

    if rise(1.0) <= CONTOUR_SLACK * s2:
        return step
    lo, hi = 0.0, 1.0
    for _ in range(CONTOUR_BISECTIONS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if rise(mid) <= s2 else (lo, mid)
    return lo * step


def aicc(rss: float, n: int, k: int) -> float:
    """AICc of a least-squares fit with Gaussian residuals of unknown variance."""
    return n * np.log(rss / n) + 2 * k + 2 * k * (k + 1) / max(n - k - 1, 1)


def two_process_record(master_curve: pd.DataFrame, factors: pd.DataFrame, shift_fit: dict):
    """Both hypotheses fitted to the segments (module docstring): the ``two_process``
    block of ``shift_fit.json``, or None for fewer than three isotherms.

    Returns
    -------
    dict or None
        ``family`` (the law family), ``log10_tau``, ``log10_t_reduced_range`` (of the
        points at T_ref), ``temperature_C`` and ``isotherm_log10_t`` (the isotherms' and
        their raw time windows), ``single`` and ``two``
        (each ``laws``, ``residual_shift`` per isotherm, ``moduli``: E_eq then each law's
        modes, ``rss``, ``parameters``, ``aicc``; ``two`` also ``sigma_models``,
        :func:`sigma_models`), ``n_points``, ``delta_aicc`` (two -
        single) and ``weight_two`` (the two-process model's Akaike weight).
    """
    if master_curve["segment"].nunique() < 3:
        return None
    points = SegmentPoints.from_master_curve(master_curve, factors)
    reduced = master_curve["log10_t_reduced"].to_numpy(float)
    log10_tau = tau_grid(reduced)
    family = law_family(shift_fit)
    p_law = family.start()
    first = family.law(p_law)
    free = np.arange(points.temperature_C.size) != points.reference
    eps0 = (points.log10_aT - np.asarray(first.log10a(points.temperature_C), dtype=float))[free]
    single, _, _ = _fit(_Hypothesis(points, family, first, False), log10_tau, [eps0])
    eps1 = np.asarray(single["residual_shift"])[free]
    starts = [np.concatenate([eps1, p_law * factor]) for factor in SECOND_LAW_STARTS]
    two, problem, p_two = _fit(_Hypothesis(points, family, first, True), log10_tau, starts)
    n = int(points.E.size)
    two["sigma_models"] = sigma_models(problem, p_two, n - two["parameters"])
    for fit in (single, two):
        fit["aicc"] = float(aicc(fit["rss"], n, fit["parameters"]))
    delta = two["aicc"] - single["aicc"]
    return {
        "family": family.kind,
        "log10_tau": log10_tau.tolist(),
        "log10_t_reduced_range": [float(np.min(reduced)), float(np.max(reduced))],
        "temperature_C": points.temperature_C.tolist(),
        "isotherm_log10_t": points.windows().tolist(),
        "single": single,
        "two": two,
        "n_points": n,
        "delta_aicc": float(delta),
        "weight_two": float(1.0 / (1.0 + np.exp(np.clip(delta / 2.0, -700.0, 700.0)))),
    }
