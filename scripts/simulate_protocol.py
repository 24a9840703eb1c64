"""Snakemake adapter: one strip protocol on a material card, repeated with finer steps.

The card is the identified ``prony.json`` (rule simulate_protocol) or, for the virtual
experiment (rule simulate_virtual_experiment), a dense Prony discretisation of the truth.
"""

from dataclasses import replace

from smpvisco.analysis.claims.recovery_claims import run_metrics
from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.core.labels import MODEL_LABEL, VIRTUAL_LABEL
from smpvisco.core.provenance import add_timings, pipeline_step
from smpvisco.identification.prony import PronySeries
from smpvisco.mechanics.material import ViscoelasticMaterial
from smpvisco.mechanics.protocols import protocols_from_config
from smpvisco.mechanics.uniaxial import StepControl, run_protocol
from smpvisco.synthetic import truth_file, truth_response

with pipeline_step(snakemake) as log:
    if "truth" in snakemake.input.keys():
        spec = truth_file.load_truth(snakemake.input.truth)
        series = PronySeries.from_dict(
            truth_response.dense_prony(spec, snakemake.params.n_branches), snakemake.input.truth
        )
        label = VIRTUAL_LABEL
    else:
        series = PronySeries.load_json(snakemake.input.prony)
        label = MODEL_LABEL
    material = ViscoelasticMaterial.from_prony(series.to_dict())
    protocol = protocols_from_config(snakemake.params.protocols)[snakemake.wildcards.case]
    control = StepControl.from_dict(snakemake.params.step_control)
    fine_control = replace(
        control, step_factor=control.step_factor * snakemake.params.convergence_step_factor
    )
    result = run_protocol(material, series.shift, protocol, control)
    fine = run_protocol(material, series.shift, protocol, fine_control)
    m = snakemake.params.metrics
    metrics = run_metrics(
        result,
        fine,
        unload_segment=m["unload_segment"],
        levels=m["levels"],
        smoothing_C=m["rate_smoothing_C"],
        fine_step_factor=fine_control.step_factor,
    )
    metrics["material"] = label
    # Wall times vary from run to run: they go to the timing log, not to the artifact.
    add_timings(
        run_s=metrics.pop("wall_time_s"),
        fine_run_s=metrics["convergence"].pop("wall_time_fine_s"),
    )
    metrics["n_branches"] = material.n_branches
    log.info(
        "%s on %s (%d branches): %d steps in %.2f s; convergence %s",
        protocol.name,
        label,
        material.n_branches,
        result.n_steps,
        result.wall_time_s,
        metrics["convergence"],
    )
    atomic_write_csv(snakemake.output.history, result.frame)
    atomic_write_json(
        snakemake.output.snapshots,
        {
            "material": {
                "label": label,
                "tau_s": material.tau,
                "G_MPa": material.G,
                "G_eq_MPa": material.G_eq,
                "kappa_MPa": material.kappa,
            },
            "segments": result.snapshots,
        },
    )
    atomic_write_json(snakemake.output.metrics, metrics)
