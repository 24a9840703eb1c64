"""Benchmark: z-scores of our shift factors against an independent set, and their RMS.

z = (ours - theirs) / our log10_aT_std, the reference (std 0) left out. Three sets:

* ``pyvisco``: pyvisco's 21 frequency sweeps of a real polymer
  (tests/config.pyvisco_eplexor.yaml) against pyvisco's own factors of them (its
  ``get_aT`` on the same sweeps, and those of its example master curve, the
  ``coverage_real`` target's independent set), over all temperatures and over -27..10 degC
  (smpvisco.analysis.uncertainty.coverage_real.factor_zscores);
* ``kinked``: the virtual kinked specimen (data/reference/virtual_kinked.yaml) generated
  with ``--seeds`` noise seeds, against its truth
  (smpvisco.analysis.checks.evaluation.shift_vs_truth);
* ``nafion``: the shipped virtual Nafion data against their truth, and new realisations of
  it with the same seeds.

A well-calibrated std gives an RMS near 1 (0.7-1.5 is the target of issue 21). Also printed:
the pairs flagged as flat overlaps, how many pair sigmas their profile interval raised
(smpvisco.identification.shift.pair_profile), whether the all-pairs Newton stalled, the
CPU time of each shift and, on the first data set of each specimen, of its pair profiles
alone.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/shift_zscores.py [--seeds 1000 1001]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_identification import ROOT, _ingest, load_config  # noqa: E402

from smpvisco.analysis.checks.evaluation import shift_vs_truth  # noqa: E402
from smpvisco.analysis.uncertainty.coverage_real import factor_zscores  # noqa: E402
from smpvisco.identification.dataset import load_dataset  # noqa: E402
from smpvisco.identification.formats.shift_factors import read_shift_factors  # noqa: E402
from smpvisco.identification.shift.by_format import shift_by_format  # noqa: E402
from smpvisco.identification.shift.curves import curves_from_frame, pair_profile  # noqa: E402
from smpvisco.identification.shift.time_domain import shift_segments  # noqa: E402
from smpvisco.synthetic import truth_file, virtual  # noqa: E402

PYVISCO_CONFIG = ROOT / "tests/config.pyvisco_eplexor.yaml"
PYVISCO_WINDOW_C = (-27.0, 10.0)
# pyvisco 2.1.3's master.get_aT on the same sweeps, and the factors of pyvisco's example
# master curve (tests/data/pyvisco/README.md)
PYVISCO_SETS = {
    "get_aT": ROOT / "tests/data/pyvisco/freq_Eplexor_raw__pyvisco_get_aT.csv",
    "example master": ROOT / "tests/data/pyvisco/freq_user_master__shift_factors.csv",
}


def _shift(frame, cfg):
    start = time.process_time()
    out = shift_by_format(frame, cfg["dataset"]["format"], cfg["mastercurve"])
    return out, time.process_time() - start


def pyvisco() -> None:
    cfg = load_config(PYVISCO_CONFIG)
    out, cpu = _shift(_ingest(cfg), cfg)
    print(
        f"pyvisco: shift {cpu:.1f} s CPU; flat overlaps "
        f"{out['metrics'].get('flat_overlap_reasons')}"
    )
    for name, path in PYVISCO_SETS.items():
        theirs = read_shift_factors(path)
        z = factor_zscores(out["factors"], theirs)
        T, zz = np.array(z["temperature_C"]), np.array(z["z"])
        window = (T >= PYVISCO_WINDOW_C[0]) & (T <= PYVISCO_WINDOW_C[1])
        print(
            f"pyvisco vs {name}: RMS z {z['rms_z']:.2f} over {T.size} factors, "
            f"{np.sqrt(np.mean(zz[window] ** 2)):.2f} over {PYVISCO_WINDOW_C[0]:g}.."
            f"{PYVISCO_WINDOW_C[1]:g} degC ({window.sum()}); RMS difference "
            f"{z['rms_difference']:.3f} decades"
        )
        print("  T:z " + " ".join(f"{t:.0f}:{v:+.1f}" for t, v in zip(T, zz, strict=True)))


def _virtual(name: str, spec_path, cfg, seeds) -> None:
    spec = truth_file.load_truth(ROOT / spec_path)
    runs = [("shipped", None)] if name == "nafion" else []
    runs += [(f"seed {s}", s) for s in seeds]
    z_all = []
    for label, seed in runs:
        if seed is None:
            frame = _ingest(cfg)
        else:
            with tempfile.TemporaryDirectory(prefix="smpvisco-zscores-") as tmp:
                virtual.generate(spec, tmp, seed=seed)
                options = {**cfg["dataset"], **cfg["ingest"]}
                frame, _ = load_dataset(Path(tmp) / "relaxation", "segments", options)
        start = time.process_time()
        result = shift_segments(frame, **cfg["mastercurve"])
        cpu = time.process_time() - start
        T_ref = cfg["mastercurve"]["T_ref"]
        record = shift_vs_truth(spec, result.factors, result.shift_function, T_ref)
        f = result.factors
        pairs = result.diagnostics["pairwise"]
        # raised, or (no finite curvature sigma) replaced by the profile's
        widened = sum(
            not e["log10_shift_std"] <= e["log10_shift_curvature_std"]
            or not np.isfinite(e["log10_shift_curvature_std"])
            for e in pairs
        )
        truth = spec.shift.log10a(f["temperature_C"].to_numpy()) - spec.shift.log10a(T_ref)
        std = f["log10_aT_std"].to_numpy()
        z = np.divide(f["log10_aT"].to_numpy() - truth, std, where=std > 0, out=np.zeros(len(f)))
        z_all.append(z[std > 0])
        worst = int(np.argmax(np.abs(z)))
        print(
            f"{name} {label}: RMS z {record['z_rms']:.2f}, RMS error "
            f"{record['rms_relative']:.3f} decades, worst z {z[worst]:+.1f} at "
            f"{f['temperature_C'].iloc[worst]:.0f} degC (std {std[worst]:.3f}); "
            f"flat overlaps {result.metrics()['flat_overlap_pairs']}; {widened} of "
            f"{len(pairs)} pair sigmas set by their profile; all-pairs Newton stalled: "
            f"{(result.diagnostics['global'] or {}).get('stalled')}; shift {cpu:.1f} s CPU"
        )
        if label in ("shipped", f"seed {seeds[0]}" if seeds else None):
            _profile_cost(frame, cfg, result, cpu)
    pooled = np.concatenate(z_all)
    print(f"{name} pooled: RMS z {np.sqrt(np.mean(pooled**2)):.2f} over {pooled.size} factors")


def _profile_cost(frame, cfg, result, shift_cpu: float) -> None:
    """CPU of the neighbour pairs' profiles alone, redone on the shift's own curves and
    fitted shifts, against the whole shift's CPU."""
    mc = cfg["mastercurve"]
    curves = curves_from_frame(frame, "benchmark", None)
    chi2 = result.diagnostics["chain"]["chi2_reduced"]
    start = time.process_time()
    pairs = zip(curves[:-1], curves[1:], result.diagnostics["pairwise"], strict=True)
    for ci, cj, entry in pairs:
        pair_profile(
            ci,
            cj,
            entry["log10_shift"],
            min_points=int(mc.get("min_overlap_points", 2)),
            step=float(mc.get("grid_step_decades", 0.01)),
            sigma=entry["log10_shift_curvature_std"],
            noise_scale2=chi2,
        )
    cpu = time.process_time() - start
    n = len(curves) - 1
    print(f"  its {n} pair profiles: {cpu:.3f} s CPU of the shift's {shift_cpu:.3f} s")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="*", default=[1000, 1001, 1002])
    parser.add_argument("--only", choices=["pyvisco", "kinked", "nafion"], nargs="*")
    args = parser.parse_args(argv)
    only = set(args.only or ["pyvisco", "kinked", "nafion"])
    if "pyvisco" in only:
        pyvisco()
    if "kinked" in only:
        cfg = load_config(ROOT / "config.yaml")
        spec = truth_file.load_truth(ROOT / "data/reference/virtual_kinked.yaml")
        cfg["mastercurve"] = {**cfg["mastercurve"], "T_ref": spec.T_ref}
        _virtual("kinked", "data/reference/virtual_kinked.yaml", cfg, args.seeds)
    if "nafion" in only:
        cfg = load_config(ROOT / "config.yaml")
        _virtual("nafion", "data/reference/virtual_nafion.yaml", cfg, args.seeds)


if __name__ == "__main__":
    main()
