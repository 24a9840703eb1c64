"""Mesh-convergence analysis of the membrane's claim temperatures on synthetic sequences.

The sequences are T(h) = T* + C h^p on h = 1, 1/2, 1/4 (refinement ratio 2), for which
Richardson's estimate recovers p and T* exactly (up to round-off), so the order is checked to
1e-12; the unobservable cases (differences within the resolution, oscillation, growth) must
give no order at all.
"""

from __future__ import annotations

import math

import pandas as pd
import pytest

from smpvisco.analysis.studies.mesh_convergence import (
    MeshRun,
    convergence_summary,
    convergence_table,
    heating_increment,
    matching_mesh,
    nested_sequence,
    observed_order,
    run_from_artifacts,
    thickness_effect,
)


def sequence(limit, c, p):
    return [limit + c * h**p for h in (1.0, 0.5, 0.25)]


@pytest.mark.parametrize("p", [1.0, 2.0, 0.7, 3.3])
@pytest.mark.parametrize("c", [4.0, -6.0])
def test_observed_order_recovers_a_known_order(p, c):
    result = observed_order(sequence(70.0, c, p), resolution=0.1)
    assert result["observable"]
    # exact for a pure power law: only round-off of the logs
    assert result["order"] == pytest.approx(p, abs=1e-12)
    assert result["extrapolated"] == pytest.approx(70.0, abs=1e-10)


def test_differences_within_the_resolution_give_no_order():
    result = observed_order(sequence(82.0, 1.5, 2.0), resolution=2.0)
    assert not result["observable"]
    assert math.isnan(result["order"])
    assert "resolution" in result["reason"]


def test_quantised_values_give_no_order():
    # read at 2 degC increments: one mesh jumps a whole increment, the others agree
    result = observed_order([84.0, 82.0, 82.0], resolution=2.0)
    assert not result["observable"] and math.isnan(result["order"])


def test_oscillating_or_growing_differences_give_no_order():
    assert "opposite" in observed_order([60.0, 70.0, 65.0], 0.1)["reason"]
    growing = observed_order([60.0, 61.0, 64.0], 0.1)
    assert not growing["observable"] and "not converging" in growing["reason"]


def test_heating_increment_includes_the_step_into_the_segment():
    T = [40.0, 40.0, 42.0, 43.5, 45.5]
    seg = ["start", "release", "heat", "heat", "heat"]
    assert heating_increment(T, seg, "heat") == 2.0
    assert heating_increment([40.0, 45.0, 48.0], ["release", "release", "heat"], "heat") == 3.0
    assert math.isnan(heating_increment(T, seg, "cool"))


def run(name, nt, nr, layers, temps, aspects=(1.1, 1.3), increment=2.0):
    keys = ("onset_C", "most_open_C", "most_closed_C", "complete_C")
    recovery = dict(zip(keys, temps, strict=True))
    recovery.update(aspect_open=aspects[0], aspect_closed=aspects[1])
    return MeshRun(
        name=name,
        n_theta=nt,
        n_radial=nr,
        layers=layers,
        hexahedra=16 * nt * nr * layers,
        dofs=0,
        recovery=recovery,
        increment_C=increment,
    )


def study(onsets):
    return [
        run("coarse", 8, 4, 1, (onsets[0], 82.0, 126.0, 168.0)),
        run("medium", 16, 8, 1, (onsets[1], 82.0, 126.0, 168.2)),
        run("two_layers", 16, 8, 2, (onsets[1] + 0.5, 84.0, 126.0, 168.1)),
        run("fine", 32, 16, 1, (onsets[2], 82.0, 126.0, 168.3)),
        run("odd", 12, 4, 1, (40.0, 60.0, 100.0, 150.0)),
    ]


def test_nested_sequence_skips_meshes_that_are_not_refinements():
    names = [r.name for r in nested_sequence(study([40.0, 45.0, 46.0]))]
    assert names == ["coarse", "medium", "fine"]
    assert nested_sequence(study([40.0, 45.0, 46.0])[:2]) == []


def test_summary_orders_bounds_thickness_and_tolerance():
    onsets = sequence(50.0, -16.0, 2.0)  # 34, 46, 49: differences 12 and 3, above 2 degC
    summary = convergence_summary(study(onsets), tolerance_C=1.0, default_mesh="medium")
    assert summary["reference"] == "fine"
    assert summary["sequence"] == ["coarse", "medium", "fine"]
    assert summary["orders"]["onset_C"]["order"] == pytest.approx(2.0, abs=1e-12)
    closed = summary["orders"]["most_closed_C"]
    assert not closed["observable"] and closed["max_abs_diff_from_finest"] == 0.0
    complete = summary["orders"]["complete_C"]
    assert not complete["observable"]
    assert complete["max_abs_diff_from_finest"] == pytest.approx(0.3)
    (effect,) = summary["thickness"]
    assert (effect["one_layer"], effect["layers"]) == ("medium", "two_layers")
    assert effect["d_most_open_C"] == 2.0
    # medium: onset 3 degC off the finest -> outside 1 degC; only the finest is within
    assert summary["within_tolerance"] == ["fine"]
    assert summary["default_within_tolerance"] is False


def test_table_rows_and_deviations():
    rows = convergence_table(study([48.0, 48.5, 48.6]), tolerance_C=1.0)
    by_name = {r["mesh"]: r for r in rows}
    assert [r["hexahedra"] for r in rows] == sorted(r["hexahedra"] for r in rows)
    assert by_name["coarse"]["max_abs_dT_C"] == pytest.approx(0.6)
    assert by_name["coarse"]["within_tolerance"]
    assert not by_name["two_layers"]["within_tolerance"]  # most open 2 degC off
    assert not by_name["odd"]["within_tolerance"]
    assert thickness_effect(study([48.0, 48.5, 48.6])[:2]) == []


def test_run_from_artifacts_and_matching_mesh():
    steps = pd.DataFrame(
        {"temperature_C": [160.0, 40.0, 42.0, 44.0], "segment": ["a", "release", "heat", "heat"]}
    )
    metrics = {"n_elements": 512, "n_dofs": 2286, "recovery": {"onset_C": 48.6}}
    r = run_from_artifacts("hex512", {"n_theta": 8, "n_radial": 4}, metrics, steps, "heat")
    assert (r.hexahedra, r.layers, r.increment_C, r.value("onset_C")) == (512, 1, 2.0, 48.6)
    assert math.isnan(r.value("complete_C"))
    meshes = {"a": {"n_theta": 8, "n_radial": 4, "layers": 2}, "b": {"n_theta": 8, "n_radial": 4}}
    assert matching_mesh(meshes, {"n_theta": 8, "n_radial": 4, "layers": 1}) == "b"
    assert matching_mesh(meshes, {"n_theta": 9, "n_radial": 4}) is None


def test_report_section_only_when_the_study_ran():
    from smpvisco.reporting.mesh_convergence_section import mesh_convergence_sections

    assert mesh_convergence_sections({}, {}) == []
    runs = study([48.0, 48.5, 48.6])
    summary = convergence_summary(runs, tolerance_C=1.0, default_mesh="coarse")
    summary["table"] = convergence_table(runs, 1.0)
    ((title, body),) = mesh_convergence_sections({"mesh_convergence": summary}, {})
    assert "mesh convergence" in title
    assert "Default mesh coarse: claim temperatures within 1.0" in body
    assert "not observable" in body and "differences within the temperature resolution" in body
