"""Mesh convergence of the membrane's claim-8 temperatures (onset, most open, most closed,
complete) and hole aspect ratios.

The study runs the same protocol on several meshes (config.yaml ``membrane.convergence``).
From the one-layer meshes that refine each other by 2 in the in-plane element size (n_theta
and n_radial both doubled), the observed order of convergence of each temperature is the
Richardson estimate

    p = log(|T_2 - T_1| / |T_3 - T_2|) / log 2          (1 coarse, 2 medium, 3 fine).

It is reported only when it is observable: both differences above the temperature
resolution of the run and of one sign (monotone convergence) and shrinking. Otherwise the
order is "not observable" and the bound max |T_finest - T_mesh| over the coarser meshes
stands in for it. The resolution is the largest temperature increment of the heating
segment: ``smpvisco.fe.holes.recovery_sequence`` interpolates the onset and the completion
linearly between increments but reads the most-open and most-closed temperatures at an
increment, so two runs on the same temperature grid can differ in those by a whole increment
or not at all. The two-layer mesh beside its one-layer twin gives the through-thickness
effect. A mesh whose four temperatures lie within ``tolerance_C`` of the finest mesh's is
converged for the claim; the default mesh must be one of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TEMPERATURES = ("onset_C", "most_open_C", "most_closed_C", "complete_C")
ASPECTS = ("aspect_open", "aspect_closed")
# how recovery_sequence reads each temperature off the heating increments
READ_AT_INCREMENT = frozenset({"most_open_C", "most_closed_C"})
REFINEMENT_RATIO = 2.0


@dataclass(frozen=True)
class MeshRun:
    """One protocol run of the study: the mesh and what the run measured.

    ``recovery`` is the ``recovery`` entry of the run's metrics.json; ``increment_C`` the
    largest temperature step of its heating segment.
    """

    name: str
    n_theta: int
    n_radial: int
    layers: int
    hexahedra: int
    dofs: int
    recovery: dict
    increment_C: float
    status: str = "completed"

    def value(self, key: str) -> float:
        v = self.recovery.get(key)
        return float("nan") if v is None else float(v)


def heating_increment(temperatures_C, segments, segment: str) -> float:
    """Largest temperature step of the heating segment (the claim temperatures' resolution).

    Parameters
    ----------
    temperatures_C : array_like
        Temperature of every step of the run (steps.csv ``temperature_C``), step 0 first.
    segments : array_like
        Segment name of every step (steps.csv ``segment``).
    segment : str
        Name of the heating segment (``membrane.recovery_segment``).

    Returns
    -------
    float
        The largest |T_k - T_(k-1)| over the steps of the segment, the step into it included;
        NaN when the segment was not reached.
    """
    T = np.asarray(temperatures_C, dtype=float)
    idx = np.flatnonzero(np.asarray(segments) == segment)
    if idx.size == 0:
        return float("nan")
    first = max(int(idx[0]) - 1, 0)
    return float(np.max(np.abs(np.diff(T[first : int(idx[-1]) + 1]))))


def observed_order(values, resolution: float, ratio: float = REFINEMENT_RATIO) -> dict:
    """Observed order of convergence from three nested meshes, or why it is not observable.

    Parameters
    ----------
    values : sequence of float
        The quantity on the coarse, medium and fine mesh (in this order).
    resolution : float
        Differences at or below this are not resolved (the temperature increment).
    ratio : float
        Refinement ratio of the element size between consecutive meshes.

    Returns
    -------
    dict
        ``order`` (NaN unless observable), ``observable`` (bool), ``reason`` (why not, or
        "monotone"), the differences ``d_coarse`` = T_2 - T_1 and ``d_fine`` = T_3 - T_2, and
        ``extrapolated`` (Richardson's estimate of the mesh limit when observable, else NaN).
    """
    t1, t2, t3 = (float(v) for v in values)
    d21, d32 = t2 - t1, t3 - t2
    out = {
        "order": float("nan"),
        "observable": False,
        "d_coarse": d21,
        "d_fine": d32,
        "extrapolated": float("nan"),
    }
    if not all(math.isfinite(v) for v in (t1, t2, t3)):
        out["reason"] = "missing on a mesh"
    elif max(abs(d21), abs(d32)) <= resolution:
        out["reason"] = "differences within the temperature resolution"
    elif min(abs(d21), abs(d32)) <= resolution:
        out["reason"] = "one difference within the temperature resolution"
    elif d21 * d32 < 0:
        out["reason"] = "oscillating (differences of opposite sign)"
    elif abs(d32) >= abs(d21):
        out["reason"] = "not converging on these meshes (difference does not shrink)"
    else:
        p = math.log(abs(d21) / abs(d32)) / math.log(ratio)
        out.update(
            order=p,
            observable=True,
            reason="monotone",
            extrapolated=t3 + d32 / (ratio**p - 1.0),
        )
    return out


def nested_sequence(runs: list[MeshRun]) -> list[MeshRun]:
    """The finest three one-layer meshes that refine each other by the refinement ratio in
    both in-plane directions (n_theta and n_radial), coarse first; [] when there are none."""
    single = sorted((r for r in runs if r.layers == 1), key=lambda r: r.hexahedra)
    best: list[MeshRun] = []
    for start in range(len(single)):
        chain = [single[start]]
        for r in single[start + 1 :]:
            last = chain[-1]
            if (r.n_theta, r.n_radial) == (
                round(REFINEMENT_RATIO * last.n_theta),
                round(REFINEMENT_RATIO * last.n_radial),
            ):
                chain.append(r)
        if len(chain) >= 3 and chain[-1].hexahedra >= (best[-1].hexahedra if best else 0):
            best = chain[-3:]
    return best


def finest(runs: list[MeshRun]) -> MeshRun:
    """The reference mesh: most hexahedra (most layers on a tie)."""
    return max(runs, key=lambda r: (r.hexahedra, r.layers))


def deviations(run: MeshRun, reference: MeshRun) -> dict:
    """Signed differences of the four temperatures and the two aspect ratios from the
    reference run, and the largest temperature difference in magnitude."""
    out = {f"d_{k}": run.value(k) - reference.value(k) for k in TEMPERATURES + ASPECTS}
    diffs = [abs(out[f"d_{k}"]) for k in TEMPERATURES]
    out["max_abs_dT_C"] = float("nan") if any(map(math.isnan, diffs)) else max(diffs)
    return out


def thickness_effect(runs: list[MeshRun]) -> list[dict]:
    """Per in-plane mesh present with one and with more layers: the multi-layer minus the
    one-layer values of the four temperatures and the two aspect ratios."""
    out = []
    for one in (r for r in runs if r.layers == 1):
        for more in (r for r in runs if r.layers > 1):
            if (more.n_theta, more.n_radial) == (one.n_theta, one.n_radial):
                row = {"one_layer": one.name, "layers": more.name, "n_layers": more.layers}
                row.update({f"d_{k}": more.value(k) - one.value(k) for k in TEMPERATURES + ASPECTS})
                out.append(row)
    return out


def convergence_table(runs: list[MeshRun], tolerance_C: float = 1.0) -> list[dict]:
    """One row per mesh, coarse to fine: the mesh, the claim-8 temperatures and aspect
    ratios, the deviations from the finest mesh and whether they stay within tolerance_C.

    Parameters
    ----------
    runs : list of MeshRun
        The study's runs.
    tolerance_C : float
        Largest |T - T_finest| of the four temperatures for a mesh to count as converged.

    Returns
    -------
    list of dict
        Rows in the order of increasing hexahedra (then layers).
    """
    reference = finest(runs)
    rows = []
    for run in sorted(runs, key=lambda r: (r.hexahedra, r.layers)):
        row = {
            "mesh": run.name,
            "n_theta": run.n_theta,
            "n_radial": run.n_radial,
            "layers": run.layers,
            "hexahedra": run.hexahedra,
            "dofs": run.dofs,
            "status": run.status,
            "heating_increment_C": run.increment_C,
        }
        row.update({k: run.value(k) for k in TEMPERATURES + ASPECTS})
        row.update(deviations(run, reference))
        row["within_tolerance"] = bool(row["max_abs_dT_C"] <= tolerance_C)
        rows.append(row)
    return rows


def convergence_summary(
    runs: list[MeshRun], *, tolerance_C: float = 1.0, default_mesh: str | None = None
) -> dict:
    """Orders of convergence (or bounds), the through-thickness effect and which meshes keep
    the claim temperatures within tolerance_C of the finest.

    Parameters
    ----------
    runs : list of MeshRun
        The study's runs (at least one).
    tolerance_C : float
        The convergence criterion on the four temperatures, degC.
    default_mesh : str, optional
        Name of the study mesh that is the workflow's default mesh (None if none is).

    Returns
    -------
    dict
        ``reference`` (finest mesh), ``resolution_C``, ``orders`` per quantity (from
        ``observed_order`` on the nested one-layer sequence, plus the bound
        ``max_abs_diff_from_finest`` over its coarser meshes), ``sequence`` (mesh names),
        ``thickness`` (``thickness_effect``), ``within_tolerance`` (mesh names),
        ``coarsest_within_tolerance``, ``default_mesh`` and ``default_within_tolerance``.
    """
    table = convergence_table(runs, tolerance_C)
    reference = finest(runs)
    sequence = nested_sequence(runs)
    resolution = max(r.increment_C for r in runs)
    orders = {}
    if sequence:
        for key in TEMPERATURES + ASPECTS:
            values = [r.value(key) for r in sequence]
            # aspect ratios are read at increments too; no resolution floor beyond round-off
            res = resolution if key in TEMPERATURES else 0.0
            entry = observed_order(values, res)
            entry["values"] = values
            entry["max_abs_diff_from_finest"] = max(abs(v - values[-1]) for v in values[:-1])
            entry["read_at_increment"] = key in READ_AT_INCREMENT or key in ASPECTS
            orders[key] = entry
    within = [row["mesh"] for row in table if row["within_tolerance"]]
    return {
        "reference": reference.name,
        "tolerance_C": tolerance_C,
        "resolution_C": resolution,
        "sequence": [r.name for r in sequence],
        "orders": orders,
        "thickness": thickness_effect(runs),
        "within_tolerance": within,
        "coarsest_within_tolerance": within[0] if within else None,
        "default_mesh": default_mesh,
        "default_within_tolerance": (default_mesh in within) if default_mesh else None,
    }


def run_from_artifacts(name: str, settings: dict, metrics: dict, steps, segment: str) -> MeshRun:
    """A MeshRun from one study run's mesh settings, metrics.json and steps.csv.

    Parameters
    ----------
    name : str
        The mesh's name in ``membrane.convergence.meshes``.
    settings : dict
        Its mesh settings (n_theta, n_radial, layers; layers defaults to 1).
    metrics : dict
        The run's metrics.json.
    steps : pandas.DataFrame
        The run's steps.csv.
    segment : str
        The heating segment of the recovery metric.

    Returns
    -------
    MeshRun
    """
    return MeshRun(
        name=name,
        n_theta=int(settings["n_theta"]),
        n_radial=int(settings["n_radial"]),
        layers=int(settings.get("layers", 1)),
        hexahedra=int(metrics["n_elements"]),
        dofs=int(metrics["n_dofs"]),
        recovery=dict(metrics.get("recovery", {})),
        increment_C=heating_increment(steps["temperature_C"], steps["segment"], segment),
        status=str(metrics.get("status", "completed")),
    )


def matching_mesh(meshes: dict, settings: dict) -> str | None:
    """The name of the study mesh with the same settings as ``settings`` (e.g. the
    workflow's default mesh), or None."""

    def key(s):
        return (
            int(s["n_theta"]),
            int(s["n_radial"]),
            int(s.get("layers", 1)),
            float(s.get("radial_growth", 1.0)),
        )

    return next((name for name, s in meshes.items() if key(s) == key(settings)), None)
