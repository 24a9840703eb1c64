"""The config-to-artifacts driver on a short protocol, and its input validation."""

import copy
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from smpvisco.core.errors import InputError
from smpvisco.fe.driver import build_membrane, run_membrane
from smpvisco.fe.newton import SolverOptions

ROOT = Path(__file__).resolve().parents[1]
CARD = {
    "G_eq": 0.1,
    "kappa": 300.0,
    "G": [5.0, 2.0],
    "tau": [100.0, 1.0],
    "shift": {"kind": "polynomial", "coefficients": [-0.1, 14.0]},  # a(140) = 1
}


@pytest.fixture()
def section():
    return copy.deepcopy(yaml.safe_load((ROOT / "config.yaml").read_text())["membrane"])


def test_short_protocol_writes_all_artifacts(section, tmp_path):
    section["protocol"] = {
        "initial_temperature_C": 140.0,
        "segments": [
            {"name": "compress", "kind": "strain_ramp", "strain_target": -0.03, "duration_s": 10},
            {
                "name": "cool",
                "kind": "temperature_ramp",
                "temperature_target_C": 130.0,
                "rate_C_per_min": 60.0,
                "control": "strain",
            },
            {"name": "release", "kind": "release", "duration_s": 5.0},
            {
                "name": "heat",
                "kind": "temperature_ramp",
                "temperature_target_C": 140.0,
                "rate_C_per_min": 60.0,
                "control": "force",
            },
        ],
    }
    metrics, run = run_membrane(section, CARD, tmp_path, "mesh_ci")
    assert metrics["status"] == "completed"
    for name in (
        "steps.csv",
        "holes.csv",
        "snapshots.csv",
        "membrane.xdmf",
        "membrane.h5",
        "mesh.vtu",
        "metrics.json",
        "branch_switches.json",
    ):
        assert (tmp_path / name).exists(), name
    written = json.loads((tmp_path / "metrics.json").read_text())
    assert written["n_dofs"] == metrics["n_dofs"] > 0
    holes = pd.read_csv(tmp_path / "holes.csv")
    assert sorted(holes["hole"].unique()) == [0, 1, 2, 3]
    steps = pd.read_csv(tmp_path / "steps.csv")
    assert steps["time_s"].is_monotonic_increasing
    assert np.isclose(steps["temperature_C"].iloc[-1], 140.0)


def test_bad_options_name_the_config_key(section):
    section.setdefault("stepping", {})["max_strain_step"] = 0.1  # misspelt key
    with pytest.raises(InputError, match="stepping"):
        build_membrane(section, CARD, "mesh_ci")
    with pytest.raises(InputError, match="mesh_huge"):
        build_membrane(section, CARD, "mesh_huge")


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [
        ("rtol", "1e-8", "must be a number, got '1e-8' (str)"),
        ("max_iterations", 2.5, "must be an integer"),
        ("threads", True, "must be an integer"),
        ("line_search", "yes", "must be true or false"),
        ("linear_solver", 1, "must be a string"),
    ],
)
def test_solver_option_of_the_wrong_type_names_the_key(section, key, value, expected):
    section.setdefault("solver", {})[key] = value
    where = re.escape(f"config.yaml:membrane.solver:{key}: {expected}")
    with pytest.raises(InputError, match=where):
        build_membrane(section, CARD, "mesh_ci")


def test_solver_options_accept_integers_for_numbers():
    options = SolverOptions.from_dict({"rtol": 1, "atol": np.float64(1e-12), "threads": 1})
    assert options.rtol == 1 and options.threads == 1
    with pytest.raises(InputError, match="unknown keys"):
        SolverOptions.from_dict({"rtols": 1e-8})


def test_membrane_job_splits_timings_and_keeps_a_failed_state(tmp_path, monkeypatch):
    """The job wrapper: timings apart from the artifact's metrics; on a solver failure the
    last converged state is copied beside the output folder (Snakemake deletes the outputs
    of a failed job) and the error still propagates."""
    import logging

    from smpvisco.fe import driver
    from smpvisco.fe.stepping import FESolveError

    def finished(section, card, out_dir, mesh_key, progress, threads):
        return {"status": "completed", "wall_time_s": 1.5, "timers": {"solve": 0.2}}, None

    monkeypatch.setattr(driver, "run_membrane", finished)
    log = logging.getLogger("test")
    metrics, timings = driver.run_membrane_job(
        {}, CARD, tmp_path / "run", mesh_key="mesh", progress=None, log=log
    )
    assert metrics == {"status": "completed"}
    assert timings == {"wall_time_s": 1.5, "timers": {"solve": 0.2}}

    def failing(section, card, out_dir, mesh_key, progress, threads):
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        (Path(out_dir) / "steps.csv").write_text("step\n0\n")
        raise FESolveError("no convergence", run=None)

    monkeypatch.setattr(driver, "run_membrane", failing)
    with pytest.raises(FESolveError):
        driver.run_membrane_job({}, CARD, tmp_path / "run", mesh_key="mesh", progress=None, log=log)
    assert (tmp_path / "run_failed" / "steps.csv").read_text() == "step\n0\n"
