"""smpvisco as a library: raw DMA relaxation segments -> material card -> strip simulation.

The same chain the Snakemake workflow runs, in plain Python, with the settings of
config.yaml: ingest the raw segments of the virtual Nafion specimen, shift them into a
master curve, compute the Schwarzl-Staverman spectrum, discretise it into the Prony material
card and run one temperature-memory protocol (Td = 120 degC) on a strip. Nothing is written
to disk. Run from the repository root, with the package importable (``pip install -e .`` or
``PYTHONPATH=src``)::

    python docs/example_library.py

It takes a few seconds of CPU time. The equations behind each call are in docs/method.md.
"""

from __future__ import annotations

import sys
from pathlib import Path

import yaml

from smpvisco.analysis.claims.recovery import recovery_metrics
from smpvisco.identification import spectrum as sp
from smpvisco.identification.dataset import load_dataset
from smpvisco.identification.shift.time_domain import shift_segments
from smpvisco.identification.staircase import equilibrium_modulus, prony_from_config
from smpvisco.mechanics.material import ViscoelasticMaterial
from smpvisco.mechanics.protocols import protocols_from_config
from smpvisco.mechanics.uniaxial import StepControl, run_protocol

ROOT = Path(__file__).resolve().parents[1]


def main(case: str = "tme_120") -> dict:
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    dataset = config["dataset"]

    # 1. raw segment CSVs -> validated, trimmed, log-resampled segments (long table)
    segments, _ = load_dataset(
        ROOT / dataset["path"], dataset["format"], {**dataset, **config["ingest"]}
    )
    print(f"ingest: {segments['segment'].nunique()} segments, {len(segments)} points")

    # 2. automatic time-temperature shifting -> shift factors, shift function, master curve
    shifted = shift_segments(segments, **config["mastercurve"])
    master = shifted.master_curve
    log10_t, log10_E = master["log10_t_reduced"].to_numpy(), master["log10_E"].to_numpy()
    shift = shifted.shift_function  # the one config selects (eq. 10 cubic by default)
    print(f"shift: {shifted.selected}, log10 a(40 degC) = {float(shift.log10a(40.0)):.2f}")

    # 3. 7th-order log-log fit and the Schwarzl-Staverman spectrum (eqs. 4-6)
    spec = config["spectrum"]
    poly = sp.fit_log_polynomial(log10_t, log10_E, spec["polynomial_order"])
    E_eq = equilibrium_modulus(config["prony"]["E_eq_rule"], log10_E, poly)
    continuous = sp.schwarzl_staverman_spectrum(
        poly, E_eq, spec["grid_points_per_decade"], spec["ss_method"]
    )
    print(f"spectrum: H from {continuous.H.min():.3g} to {continuous.H.max():.4g} MPa")

    # 4. staircase discretisation (eqs. 7-9): the material card every simulation reads
    T_ref = config["mastercurve"]["T_ref"]
    fit = prony_from_config(log10_t, log10_E, shift, T_ref, config["prony"], spec, poly=poly)
    card = fit.series.to_dict()
    print(
        f"card: N = {len(card['tau'])}, G_eq = {card['G_eq']:.4f} MPa, "
        f"kappa = {card['kappa']:.1f} MPa"
    )

    # 5. one strip protocol of config.yaml on that card (finite-strain model, eqs. 1-2)
    protocol = protocols_from_config(config["protocols"])[case]
    control = StepControl.from_dict(config["recovery"].get("step_control"))
    material = ViscoelasticMaterial.from_prony(card)
    result = run_protocol(material, fit.series.shift, protocol, control)
    m = config["recovery"]["metrics"]
    metrics = recovery_metrics(
        result.frame,
        unload_segment=m["unload_segment"],
        levels=m["levels"],
        smoothing_C=m["rate_smoothing_C"],
    )
    print(
        f"{case}: {result.n_steps} steps, shape fixity {metrics['shape_fixity']:.3f}, "
        f"T_10 = {metrics['T_recovery_10_C']:.1f} degC, "
        f"T_50 = {metrics['T_recovery_50_C']:.1f} degC, "
        f"recovery at the end {metrics['recovery_final']:.3f}"
    )
    return {"card": card, "metrics": metrics, "frame": result.frame}


if __name__ == "__main__":
    main(*sys.argv[1:])
