"""Benchmark: the CPU the real-data uncertainty steps add, on pyvisco's Eplexor sweeps and on
the shipped virtual Nafion (raw segments).

Per dataset, one line per step, CPU seconds of this process (one BLAS thread):

- ``shift``: the shift step itself, for scale;
- ``model form``: leave-one-isotherm-out cross-validation of every law
  (:func:`smpvisco.identification.shift.law_crossval.add_model_form`, added to the shift step);
- ``misfit walk``: the data's shift once more and the walk
  (:meth:`ReplicateModel.with_misfit`, once per bootstrap batch);
- ``coverage_real``: every fold of the leave-one-isotherm-out coverage
  (:func:`smpvisco.analysis.uncertainty.coverage_real.leave_one_isotherm_out`).

    .venv/bin/python benchmarks/bench_uncertainty_real.py
"""

from __future__ import annotations

import os
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import yaml  # noqa: E402

from smpvisco.analysis.checks.run_config import prepare_config  # noqa: E402
from smpvisco.analysis.uncertainty.coverage_real import leave_one_isotherm_out  # noqa: E402
from smpvisco.analysis.uncertainty.replicate_noise import ReplicateModel  # noqa: E402
from smpvisco.identification.shift.law_crossval import add_model_form  # noqa: E402
from smpvisco.identification.steps.ingest import ingest as ingest_step  # noqa: E402
from smpvisco.identification.steps.shift import shift as shift_step  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _config(path: Path) -> dict:
    config = yaml.safe_load(path.read_text())
    if config.get("base", "config.yaml") is not None and path.name != "config.yaml":
        config = {**yaml.safe_load((ROOT / "config.yaml").read_text()), **config}
    prepare_config(config, ROOT)
    return config


def _inputs(config: dict):
    dataset = config["dataset"]
    source = Path(dataset["path"])
    files = sorted(source.glob(dataset["pattern"])) if source.is_dir() else [source]
    ingested = ingest_step(files, dataset, config["ingest"])
    return ingested.frame, ingested.report


def _cpu(call):
    start = time.process_time()
    out = call()
    return out, time.process_time() - start


def bench(name: str, path: Path) -> None:
    """Print the CPU of each step on the dataset of the config ``path``."""
    config = _config(path)
    fmt = config["dataset"]["format"]
    frame, report = _inputs(config)
    shifted, t_shift = _cpu(lambda: shift_step(frame, fmt, config["mastercurve"]))
    record, t_model = _cpu(
        lambda: add_model_form(
            shifted.shift_fit, shifted.metrics, shifted.factors, config["mastercurve"]
        )
    )
    model = ReplicateModel.of(frame, report, fmt)
    _, t_walk = _cpu(lambda: model.with_misfit(config))
    study, t_cov = _cpu(lambda: leave_one_isotherm_out(frame, config, fmt))
    n = study["n_isotherms"]
    print(f"{name}: {n} isotherms, chain chi2_red {record['chain_chi2_reduced']:.3g}")
    print(f"  shift              {t_shift:7.2f} s")
    print(f"  model form (LOO)   {t_model:7.2f} s  (every law, once per run)")
    print(f"  misfit walk        {t_walk:7.2f} s  (once per bootstrap batch)")
    print(
        f"  coverage_real      {t_cov:7.2f} s  ({n - len(study['skipped'])} folds run, "
        f"{len(study['skipped'])} skipped)"
    )


def main() -> None:
    bench("pyvisco Eplexor sweeps", ROOT / "tests/config.pyvisco_eplexor.yaml")
    bench("virtual Nafion segments", ROOT / "config.yaml")


if __name__ == "__main__":
    main()
