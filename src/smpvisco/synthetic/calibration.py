"""A virtual specimen's spectrum calibrated to the paper's DMA numbers (claims 1-3) only.

Finds the truth spectrum (E_inf, E_neq_total and the log-normal processes of
``smpvisco.synthetic.virtual``) whose measured DMA numbers
(:mod:`smpvisco.synthetic.dma_numbers`: G_eq, kappa, the G_i and tau spans of the card, the
tan d onset and end by the report's rule) are the paper's, with the shift function the
paper's eq. 10 (``paper.shift_polynomial``) used as written, as in the shipped truth:

1. optionally a screen of shapes around the first guess on a cheap proxy
   (:mod:`smpvisco.synthetic.calibration_screen`), whose best few are measured;
2. ``scipy.optimize.least_squares`` of :func:`dma_numbers.residuals` (each gap over the
   claim's reproduced band) from the best of them, in the coordinates of
   :func:`dma_numbers.to_coordinates` scaled by ``SEARCH_UNITS``, with a forward-difference
   Jacobian whose steps (``JACOBIAN_STEPS``) are far above the chain's round-off but well
   below the scale over which the numbers change.

Only :func:`dma_numbers.dma_inputs` of the config is read: never the strip or membrane
protocols or the paper's claims 4-8. ``python -m smpvisco.synthetic.calibration`` writes the
truth file and a JSON record of the residual per number and the parameters found.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import yaml

from smpvisco.core.errors import InputError
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.synthetic import truth_ensemble, truth_file
from smpvisco.synthetic.calibration_screen import screen
from smpvisco.synthetic.dma_numbers import (
    CONSTRAINTS,
    FAILED_RESIDUAL,
    KAPPA_TRUTH_CHECK,
    NUMBERS,
    RESIDUAL_KEYS,
    RESIDUAL_SCALES,
    Targets,
    dma_inputs,
    from_coordinates,
    measure,
    per_coordinate,
    residuals,
    to_coordinates,
)

# Forward-difference steps per coordinate kind. The chain is smooth in the parameters only
# down to its discrete steps (0.5 degC sweep grid read by linear interpolation, the
# staircase's fixed tau grid): 0.02 decade of a modulus or width and 0.05 decade of a
# centre move the onset and end by a few tenths of a degC, well above the grid's
# interpolation kinks, while the numbers stay linear over such a step.
JACOBIAN_STEPS = {"log_modulus": 0.02, "centre": 0.05, "log_width": 0.02, "log_weight": 0.05}
# The search's unit per coordinate kind: the least squares runs on (x - x_start) / unit, so
# its first trust region (radius 1) moves the moduli and widths by at most ~12 %, a centre
# by half a decade and a weight ratio by ~28 %, steps over which the numbers change by about
# one claim band (seen on the shipped truth's Jacobian).
SEARCH_UNITS = {"log_modulus": 0.05, "centre": 0.5, "log_width": 0.05, "log_weight": 0.25}


@dataclass(frozen=True)
class Calibration:
    """The result: the truth found, its measured numbers, their residuals, the search."""

    spec: truth_file.VirtualSpecimen
    targets: Targets
    measured: dict
    start_measured: dict
    evaluations: int
    cost: float
    message: str

    def record(self) -> dict:
        """JSON-ready: targets, measured, gap and residual per number, parameters."""
        res = residuals(self.measured, self.targets)
        start = residuals(self.start_measured, self.targets)
        rows = {}
        for i, key in enumerate(NUMBERS):
            target = getattr(self.targets, key)
            rows[key] = {
                "paper": target,
                "measured": self.measured[key],
                "gap": self.measured[key] - target,
                "band": RESIDUAL_SCALES[key],
                "residual": float(res[i]),
                "start_measured": self.start_measured[key],
                "start_residual": float(start[i]),
            }
        return {
            "numbers": rows,
            "kappa_vs_truth": {
                "check": KAPPA_TRUTH_CHECK,
                "measured": self.measured["kappa_vs_truth"],
                "residual": float(res[len(NUMBERS)]),
                "start_measured": self.start_measured["kappa_vs_truth"],
            },
            "end_rule": self.measured["end_rule"],
            "tan_delta_peak_C": self.measured["tan_delta_peak_C"],
            "tan_delta_valley_C": self.measured["tan_delta_valley_C"],
            "sum_of_squares": float(res @ res),
            "start_sum_of_squares": float(start @ start),
            "parameters": truth_ensemble.truth_parameters(self.spec)
            | {"E_neq_total_MPa": self.spec.E_neq_total},
            "evaluations": self.evaluations,
            "message": self.message,
        }


class _Objective:
    """:func:`residuals` of the truth at coordinates ``x`` (cached: the Jacobian and the
    search ask for the same points), and its forward-difference Jacobian."""

    def __init__(self, template, cfg: dict, targets: Targets, progress=None):
        self.template, self.cfg, self.targets, self.progress = template, cfg, targets, progress
        self.steps = per_coordinate(JACOBIAN_STEPS, len(template.processes))
        self.cache: dict[bytes, np.ndarray] = {}
        self.count = 0

    def residuals(self, x) -> np.ndarray:
        key = np.asarray(x, dtype=float).tobytes()
        if key not in self.cache:
            self.count += 1
            try:
                spec = from_coordinates(x, self.template)
                self.cache[key] = residuals(measure(spec, self.cfg), self.targets)
            except (InputError, ValueError):
                # the chain refuses this truth (e.g. the staircase's negative terms beyond
                # prony.negative_tolerance): far off, so the trust region shrinks away from it
                self.cache[key] = np.full(len(RESIDUAL_KEYS), FAILED_RESIDUAL)
            if self.progress is not None:
                self.progress(self.count, x, self.cache[key])
        return self.cache[key]

    def jacobian(self, x) -> np.ndarray:
        f0 = self.residuals(x)
        columns = []
        for i, h in enumerate(self.steps):
            xi = np.array(x, dtype=float)
            xi[i] += h
            columns.append((self.residuals(xi) - f0) / h)
        return np.column_stack(columns)


def calibrate(
    start: truth_file.VirtualSpecimen,
    config: dict,
    *,
    max_iterations: int = 30,
    screen_draws: int = 0,
    screen_seed: int = 0,
    screen_keep: int = 20,
    progress=None,
) -> Calibration:
    """Least squares of :func:`residuals` over the spectrum parameters of ``start``.

    Parameters
    ----------
    start : VirtualSpecimen
        The first guess; its protocol, noise, Poisson's ratios and number of processes are
        kept, its shift replaced by the paper's eq. 10.
    config : dict
        A workflow config; only :func:`dma_inputs` of it is read.
    max_iterations : int
        Residual evaluations of the search, not counting the Jacobian's (each costs about
        2 s of CPU: generating 26 segments and identifying them).
    screen_draws, screen_seed, screen_keep : int
        Draws of the stage-1 :func:`screen` around ``start`` (0: start the least squares at
        ``start`` itself), the seed of its generator and how many of its best are then
        measured (:func:`measure`); the least squares starts from the best measured one, or
        from ``start`` if none is better.
    progress : callable, optional
        Called as ``progress(n, x, residuals)`` after each new evaluation.

    Returns
    -------
    Calibration
    """
    from scipy.optimize import least_squares

    cfg = dma_inputs(config)
    targets = Targets.from_paper(cfg["paper"])
    template = replace(start, shift=ShiftFunction.polynomial(cfg["paper"]["shift_polynomial"]))
    units = per_coordinate(SEARCH_UNITS, len(template.processes))
    objective = _Objective(template, cfg, targets, progress)
    fun, jac = objective.residuals, objective.jacobian
    start_measured = measure(template, cfg)
    x0 = to_coordinates(template)
    if screen_draws:
        candidates = [x0] + [
            to_coordinates(spec)
            for _, spec in screen(template, cfg, targets, screen_draws, screen_seed, screen_keep)
        ]
        x0 = min(candidates, key=lambda x: float(fun(x) @ fun(x)))
    fit = least_squares(
        lambda u: fun(x0 + units * u),
        np.zeros_like(x0),
        jac=lambda u: jac(x0 + units * u) * units,
        method="trf",
        max_nfev=max_iterations,
    )
    spec = from_coordinates(x0 + units * fit.x, template)
    return Calibration(
        spec=spec,
        targets=targets,
        measured=measure(spec, cfg),
        start_measured=start_measured,
        evaluations=objective.count,
        cost=float(fit.cost),
        message=str(fit.message),
    )


# --- the truth file ----------------------------------------------------------------------


def truth_yaml_text(spec: truth_file.VirtualSpecimen, base_truth, record: dict) -> str:
    """The truth file of ``spec``: ``base_truth``'s protocol, noise and seed, the
    calibrated spectrum, a header saying how it was found and with what residuals."""
    raw = yaml.safe_load(Path(base_truth).read_text())
    raw["specimen"] = spec.name
    raw["description"] = (
        "Virtual Nafion calibrated to the paper's DMA numbers only (claims 1-3 and eq. 10) by "
        "smpvisco.synthetic.calibration; the strip and membrane claims 4-8 are predictions."
    )
    raw["shift"] = spec.shift.to_dict()
    raw["E_inf_MPa"] = round(spec.E_inf, 6)
    raw["E_neq_total_MPa"] = round(spec.E_neq_total, 4)
    raw["processes"] = [
        {
            "name": p.name,
            "center_log10_tau": round(p.center_log10_tau, 4),
            "width_decades": round(p.width_decades, 4),
            "weight": p.weight,
        }
        for p in spec.processes
    ]
    raw["processes"] = _rounded_weights(raw["processes"])
    lines = [
        f"# TRUTH of the synthetic specimen {spec.name} (docs/virtual-specimens.md).",
        "# Read ONLY by the generator, tests and the report's truth tables. SYNTHETIC data.",
        "# Spectrum found by python -m smpvisco.synthetic.calibration (least squares on the",
        "# paper's DMA numbers; residual = gap / the claim's reproduced band):",
    ]
    for key, row in record["numbers"].items():
        lines.append(
            f"#   {key}: paper {row['paper']:g}, measured {row['measured']:.4g}, "
            f"residual {row['residual']:+.3f}"
        )
    body = yaml.safe_dump(raw, sort_keys=False, default_flow_style=None, width=100)
    return "\n".join(lines) + "\n" + body


def _rounded_weights(processes: list[dict]) -> list[dict]:
    """Weights to 6 digits that add up to 1 exactly (load_truth demands it to 1e-9)."""
    weights = [round(p["weight"], 6) for p in processes]
    weights[-1] = round(1.0 - sum(weights[:-1]), 6)
    return [{**p, "weight": w} for p, w in zip(processes, weights, strict=True)]


def written_record(result: Calibration, truth_path, config: dict) -> dict:
    """``result``'s record for the truth as written (its parameters rounded), measured again:
    what ``tests/test_calibration.py`` can check against the committed file."""
    written = truth_file.load_truth(truth_path)
    again = replace(result, spec=written, measured=measure(written, config))
    return again.record()


def first_guess_record(spec: truth_file.VirtualSpecimen, config: dict, path) -> dict:
    """The first-guess truth file's measured numbers and residuals (with the paper's
    eq. 10 shift, as the calibration uses it): what the calibration improved on."""
    cfg = dma_inputs(config)
    spec = replace(spec, shift=ShiftFunction.polynomial(cfg["paper"]["shift_polynomial"]))
    got = measure(spec, cfg)
    res = residuals(got, Targets.from_paper(cfg["paper"]))
    return {
        "truth": str(path),
        "measured": {k: got[k] for k in (*NUMBERS, *CONSTRAINTS)},
        "residuals": dict(zip(RESIDUAL_KEYS, map(float, res), strict=True)),
        "sum_of_squares": float(res @ res),
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m smpvisco.synthetic.calibration",
        description="Calibrate a virtual specimen's spectrum to the paper's DMA numbers.",
    )
    parser.add_argument("config", help="workflow config with the paper layer (config.yaml)")
    parser.add_argument("start_truth", help="first guess, e.g. data/reference/virtual_nafion.yaml")
    parser.add_argument("out_truth", help="e.g. data/reference/virtual_nafion_paper_dma.yaml")
    parser.add_argument("--name", default=None, help="specimen name (default: out file stem)")
    parser.add_argument("--record", default=None, help="JSON of residuals and parameters")
    parser.add_argument("--max-iterations", type=int, default=30)
    parser.add_argument("--screen-draws", type=int, default=0)
    parser.add_argument("--screen-seed", type=int, default=0)
    parser.add_argument("--screen-keep", type=int, default=20)
    parser.add_argument(
        "--start-coordinates",
        default=None,
        help="comma-separated coordinates (dma_numbers.to_coordinates) to start the least "
        "squares from instead of the start truth's own, e.g. to resume a stopped search",
    )
    parser.add_argument("--note", default="", help="how the start was found, for the record")
    args = parser.parse_args(argv)
    config = yaml.safe_load(Path(args.config).read_text())
    first_guess = truth_file.load_truth(args.start_truth)
    start = replace(first_guess, name=args.name or Path(args.out_truth).stem)
    if args.start_coordinates:
        x = [float(v) for v in args.start_coordinates.split(",")]
        start = from_coordinates(x, start)

    def progress(n, x, res):
        print(f"{n:4d} {np.round(x, 4).tolist()} {np.round(res, 3).tolist()}", flush=True)

    result = calibrate(
        start,
        config,
        max_iterations=args.max_iterations,
        screen_draws=args.screen_draws,
        screen_seed=args.screen_seed,
        screen_keep=args.screen_keep,
        progress=progress,
    )
    Path(args.out_truth).write_text(truth_yaml_text(result.spec, args.start_truth, result.record()))
    record = written_record(result, args.out_truth, config)
    record["first_guess"] = first_guess_record(first_guess, config, args.start_truth)
    record["command"] = "python -m smpvisco.synthetic.calibration " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    record["note"] = args.note
    Path(args.out_truth).write_text(truth_yaml_text(result.spec, args.start_truth, record))
    if args.record:
        Path(args.record).write_text(json.dumps(record, indent=2) + "\n")
    print(json.dumps(record, indent=2))


if __name__ == "__main__":
    main()
