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
from smpvisco.identification.steps.card import card as card_step
from smpvisco.identification.steps.ingest import ingest as ingest_step
from smpvisco.identification.steps.shift import shift as shift_step
from smpvisco.identification.steps.spectrum import spectrum as spectrum_step
from smpvisco.mechanics.material import ViscoelasticMaterial
from smpvisco.mechanics.protocols import protocols_from_config
from smpvisco.mechanics.uniaxial import StepControl, run_protocol

ROOT = Path(__file__).resolve().parents[1]


def main(case: str = "tme_120") -> dict:
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    dataset = config["dataset"]

    # The workflow's own step functions (smpvisco.identification.steps), without files:
    # each rule's script is read -> step -> write around the same call.
    # 1. raw segment CSVs -> validated, trimmed, log-resampled segments (long table)
    ingested = ingest_step(ROOT / dataset["path"], dataset, config["ingest"])
    segments = ingested.frame
    print(f"ingest: {segments['segment'].nunique()} segments, {len(segments)} points")

    # 2. automatic time-temperature shifting -> shift factors, shift function, master curve
    shifted = shift_step(segments, dataset["format"], config["mastercurve"])
    selected = shifted.shift_fit["selected"]  # the law config selects (eq. 10 cubic by default)
    print(f"shift: {selected}, log10 a(40 degC) = {float(shifted.shift_function.log10a(40.0)):.2f}")

    # 3. 7th-order log-log fit and the Schwarzl-Staverman spectrum (eqs. 4-6)
    spec = spectrum_step(shifted.master_curve, config["spectrum"], config["prony"]["E_eq_rule"])
    H = spec.table.loc[spec.table["route"].str.startswith("ss_"), "H_MPa"]
    print(f"spectrum: H from {H.min():.3g} to {H.max():.4g} MPa")

    # 4. staircase discretisation (eqs. 7-9): the material card every simulation reads; the
    #    card carries its reference temperature and shift function
    series = card_step(shifted, spec.poly, config, compare=False).series
    card = series.to_dict()
    print(
        f"card: N = {len(card['tau'])}, G_eq = {card['G_eq']:.4f} MPa, "
        f"kappa = {card['kappa']:.1f} MPa"
    )

    # 5. one strip protocol of config.yaml on that card (finite-strain model, eqs. 1-2)
    protocol = protocols_from_config(config["protocols"])[case]
    control = StepControl.from_dict(config["recovery"].get("step_control"))
    material = ViscoelasticMaterial.from_prony(series)
    result = run_protocol(material, series.shift, protocol, control)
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
