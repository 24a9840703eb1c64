"""Benchmark and convergence figures of the uniaxial shape-memory simulations.

Builds a Prony series from the virtual-Nafion truth (docs/virtual-specimens.md: two
log-normal processes in log10 tau, E_inf = 0.20 MPa, E_neq = 669.96 MPa, T_ref = 160 degC)
discretised on 28 log-uniform relaxation times from 1e6 s down to 1e-21 s, uses the paper's
eq. 10 shift, and runs every protocol of config.yaml. Prints run times, recovery metrics,
the dual-programming separation/merge temperatures, and the time-step convergence
(step_factor 1, 1/2, 1/4: the largest change of the strain history).

Each protocol runs twice in this process, with the NumPy reference route of
``material.evaluate`` ("before") and with the compiled kernel ("after"); the table prints CPU
seconds per protocol of both and their ratio. The kernel's compile (or cache load) time is
printed separately, before anything else is timed.

Run:  .venv/bin/python benchmarks/bench_uniaxial.py [--quick]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
import yaml

from smpvisco.analysis.claims.recovery import (
    heating_curve,
    merge_temperature,
    recovery_metrics,
    separation_temperature,
)
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.mechanics import kernel
from smpvisco.mechanics.material import ViscoelasticMaterial, evaluate, initial_state
from smpvisco.mechanics.protocols import protocols_from_config
from smpvisco.mechanics.uniaxial import StepControl, branch_stress_distribution, run_protocol

ROOT = Path(__file__).resolve().parents[1]

# Virtual truth (benchmark only; the package never reads it).
E_INF, E_NEQ = 0.20, 669.96
PROCESSES = ((0.9, -12.0, 3.5), (0.1, -2.0, 2.5))  # weight, centre log10 tau, width (decades)
NU_R, NU_G = 0.5, 0.35
SHIFT = ShiftFunction.polynomial((2.76e-6, -4.78e-4, -0.171, 28.2))


def virtual_prony(n_terms=28, log_tau_max=6.0, log_tau_min=-21.0) -> ViscoelasticMaterial:
    """Midpoint discretisation of the truth spectrum, rescaled to carry E_neq exactly."""
    log_tau = np.linspace(log_tau_max, log_tau_min, n_terms)
    h = sum(
        w * E_NEQ * np.exp(-0.5 * ((log_tau - c) / s) ** 2) / (s * np.sqrt(2 * np.pi))
        for w, c, s in PROCESSES
    )
    E = h * abs(log_tau[1] - log_tau[0])
    E *= E_NEQ / E.sum()
    return ViscoelasticMaterial(
        G_eq=E_INF / (2 * (1 + NU_R)),
        kappa=E_NEQ / (3 * (1 - 2 * NU_G)),
        G=E / (2 * (1 + NU_G)),
        tau=10.0**log_tau,
    )


def strain_difference(frame_a, frame_b):
    """Largest |strain_a - strain_b| with b (the finer run) interpolated onto a's times."""
    tb, eb = frame_b["time_s"].to_numpy(), frame_b["strain"].to_numpy()
    return float(
        np.max(np.abs(frame_a["strain"].to_numpy() - np.interp(frame_a["time_s"], tb, eb)))
    )


def time_evaluate(mat, n_points, backend):
    rng = np.random.default_rng(0)
    F = np.eye(3)[:, :, None] + 0.05 * rng.standard_normal((3, 3, n_points))
    state = initial_state(mat, (n_points,))
    evaluate(mat, F, state, 1.0, backend=backend)
    repeats = max(1, 2000 // n_points)
    t = time.process_time()
    for _ in range(repeats):
        evaluate(mat, F, state, 1.0, backend=backend)
    return (time.process_time() - t) / repeats


def run_timed(mat, protocol, control, backend):
    """run_protocol with the given material backend; (result, CPU seconds)."""
    previous = os.environ.get("SMPVISCO_MATERIAL_BACKEND")
    os.environ["SMPVISCO_MATERIAL_BACKEND"] = backend
    try:
        t = time.process_time()
        res = run_protocol(mat, SHIFT, protocol, control)
        return res, time.process_time() - t
    finally:
        if previous is None:
            del os.environ["SMPVISCO_MATERIAL_BACKEND"]
        else:
            os.environ["SMPVISCO_MATERIAL_BACKEND"] = previous


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="skip the step_factor 1/4 runs")
    args = parser.parse_args()
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    protocols = protocols_from_config(config["protocols"])
    rec = config.get("recovery", {})
    control = StepControl.from_dict(rec.get("step_control"))
    metrics_cfg = rec.get("metrics", {})
    mat = virtual_prony()
    print(
        f"Prony series: N = {mat.n_branches}, G_eq = {mat.G_eq:.4f} MPa, "
        f"kappa = {mat.kappa:.1f} MPa, sum G_i = {mat.G.sum():.1f} MPa"
    )
    print(f"compiled kernel: load or compile {kernel.warm_up():.2f} s (paid once, cached)")
    print("material.evaluate with tangent, N = 28 branches, CPU time (numpy -> compiled):")
    for n in (1, 1000, 8000):
        before, after = (time_evaluate(mat, n, b) for b in ("numpy", "compiled"))
        print(
            f"  {n:5d} points: {before * 1e3:8.3f} -> {after * 1e3:8.3f} ms "
            f"({before / n * 1e6:7.2f} -> {after / n * 1e6:6.2f} us per point, "
            f"x{before / after:.1f})"
        )

    results = {}
    print(
        "\nprotocol        steps  evals  cpu_s numpy -> compiled (ratio)  "
        "fixity  T10    T50    T90    T_peak  R_final"
    )
    for name, protocol in protocols.items():
        ref, before = run_timed(mat, protocol, control, "numpy")
        res, after = run_timed(mat, protocol, control, "compiled")
        drift = strain_difference(ref.frame, res.frame)
        results[name] = res
        m = recovery_metrics(
            res.frame,
            unload_segment=metrics_cfg.get("unload_segment", "unload"),
            smoothing_C=metrics_cfg.get("rate_smoothing_C", 3.0),
        )
        print(
            f"{name:15s} {res.n_steps:5d} {res.n_evaluations:6d} {before:7.3f} -> {after:6.3f}"
            f" (x{before / after:4.1f}, max |strain difference| {drift:.1e}) "
            f"{m['shape_fixity']:7.4f} {m['T_recovery_10_C']:6.1f} {m['T_recovery_50_C']:6.1f} "
            f"{m['T_recovery_90_C']:6.1f} {m['T_peak_rate_C']:7.1f} {m['recovery_final']:7.4f}"
        )
        for hold, v in m["holds"].items():
            print(
                f"    {hold:10s} T = {v['temperature_C']:5.1f}  R_end = {v['recovery_end']:.4f}"
                f"  gained during hold = {v['recovery_during_hold']:.4f}"
            )

    print("\nFig. 4b: peak of the branch-stress distribution at the end of cooling")
    for name in ("tme_155", "tme_120", "tme_85"):
        dist = branch_stress_distribution(results[name].snapshots["cool"])
        j = int(np.argmax(dist["normalised"]))
        weights = dist["normalised"].clip(lower=0)
        mean = float(np.sum(weights * np.log10(dist["tau_s"])) / weights.sum())
        spread = float(
            np.sqrt(np.sum(weights * (np.log10(dist["tau_s"]) - mean) ** 2) / weights.sum())
        )
        print(
            f"  {name}: peak at log10 tau = {np.log10(dist['tau_s'][j]):.1f}, "
            f"mean {mean:.2f}, std {spread:.2f} decades"
        )
    g = mat.G / mat.G.sum()
    lt = np.log10(mat.tau)
    mean_g = np.sum(g * lt)
    print(f"  spectrum G_i: mean {mean_g:.2f}, std {np.sqrt(np.sum(g * (lt - mean_g) ** 2)):.2f}")

    th = rec.get("dual_threshold_strain", 0.01)
    seg = metrics_cfg.get("recovery_segment", "recover")
    print(f"\nDual programming, threshold {th}")
    for column in ("strain", "recovered_strain"):
        a, b = (
            heating_curve(results[n].frame, seg)
            for n in rec.get("dual_separation", ["dual_155_85", "dual_120_85"])
        )
        sep = separation_temperature(a, b, th, column=column)
        a, b = (
            heating_curve(results[n].frame, seg)
            for n in rec.get("dual_merge", ["dual_155_120", "dual_155_85"])
        )
        mer = merge_temperature(a, b, th, column=column)
        print(
            f"  on {column:16s}: (155,85)/(120,85) separate at {sep:6.1f} degC; "
            f"(155,120)/(155,85) merge at {mer:6.1f} degC"
        )

    print("\nTime-step convergence (max |strain change| over the whole run vs step_factor 1)")
    factors = (0.5,) if args.quick else (0.5, 0.25)
    for name in ("tme_155", "tme_85", "multi_stage", "dual_155_85"):
        base = results[name]
        line = f"  {name:12s}"
        prev = base
        for f in factors:
            ctl = StepControl.from_dict({**(rec.get("step_control") or {}), "step_factor": f})
            res = run_protocol(mat, SHIFT, protocols[name], ctl)
            m = recovery_metrics(res.frame)
            line += (
                f"  f={f}: d_strain={strain_difference(prev.frame, res.frame):.2e}"
                f" T10={m['T_recovery_10_C']:.2f}"
            )
            prev = res
        m0 = recovery_metrics(base.frame)
        print(line + f"  (f=1: T10={m0['T_recovery_10_C']:.2f})")


if __name__ == "__main__":
    main()
