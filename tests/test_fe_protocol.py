"""The full programme-and-recovery protocol of config.yaml on the CI mesh (slow, ~1-2 min).

Checks what the model must do regardless of the paper's claim 8 (whose temperatures are a
report verdict, not a test): the run completes with few Newton iterations, each
compression leaves alternating ellipses, the stretch at 120 degC reopens the holes, and
heating to 170 degC brings them back close to round.
"""

import copy
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from smpvisco.fe.driver import run_membrane
from smpvisco.fe.holes import alternating_pattern
from smpvisco.synthetic import truth_file, truth_response

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_full_protocol_ci_mesh(tmp_path):
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    section = copy.deepcopy(config["membrane"])
    card = truth_response.dense_prony(
        truth_file.load_truth(ROOT / "data/reference/virtual_nafion.yaml"), 27
    )
    metrics, run = run_membrane(section, card, tmp_path, "mesh_ci")
    assert metrics["status"] == "completed"
    assert metrics["mean_newton_iterations"] <= 5.0
    holes = pd.read_csv(tmp_path / "holes.csv")
    steps = pd.read_csv(tmp_path / "steps.csv")

    def at_end(segment):
        step = steps[steps["segment"] == segment]["step"].max()
        return holes[holes["step"] == step].sort_values("hole")

    for segment in ("compress_160", "compress_80"):
        h = at_end(segment)
        assert np.all(h["aspect_ratio"] > 2.0), segment
        assert alternating_pattern(h["orientation_deg"].to_numpy()), segment
    assert at_end("stretch_120")["aspect_ratio"].max() < 1.5
    assert at_end("heat")["aspect_ratio"].max() < 1.3
    # the paper's four recovery temperatures are all found (values judged in the report)
    rec = metrics["recovery"]
    for key in ("onset_C", "most_open_C", "most_closed_C", "complete_C"):
        assert np.isfinite(rec[key]), key
    assert rec["onset_C"] < rec["most_open_C"] < rec["most_closed_C"] < rec["complete_C"]
