"""The report's identification tables follow the configured rules and polynomial order."""

import copy

import yaml

from smpvisco.reporting.figure_numbers import identification_numbers
from smpvisco.reporting.report_inputs import ReportInputs

CONFIG = yaml.safe_load(open("config.yaml"))


def _numbers(**changes):
    config = copy.deepcopy(CONFIG)
    for dotted, value in changes.items():
        section, key = dotted.split("__")
        config[section][key] = value
    shift = {"polynomial_c3": 2e-6, "polynomial_c2": 1e-4, "polynomial_c1": -0.3}
    return identification_numbers(ReportInputs(config=config, metrics={"mastercurve": shift}))


def test_default_cubic_lines_up_with_the_paper_coefficients():
    rows = _numbers()[2]
    coefficients = [r for r in rows if r["quantity"].startswith("c")]
    assert [r["quantity"] for r in coefficients] == ["c3 (T^3)", "c2 (T^2)", "c1 (T^1)", "c0 (T^0)"]
    assert [r["paper"] for r in coefficients] == CONFIG["paper"]["shift_polynomial"]
    assert coefficients[0]["ours"] == 2e-6
    notes = [r["note"] for r in _numbers()[1]]
    assert "smallest measured modulus" in notes[0] and "nu_r = 0.5" in notes[0]
    assert "largest measured modulus" in notes[1] and "nu_g = 0.35" in notes[1]


def test_other_order_and_rules_are_reported_as_configured():
    numbers = _numbers(
        mastercurve__polynomial_order=2,
        prony__E_eq_rule="polynomial_at_tmax",
        prony__nu_rubbery=0.49,
        dma__transition_fraction=0.2,
    )
    coefficients = [r for r in numbers[2] if r["quantity"].startswith("c")]
    assert [r["quantity"] for r in coefficients] == ["c2 (T^2)", "c1 (T^1)", "c0 (T^0)"]
    # a quadratic is not comparable with the paper's cubic term by term
    assert all(r["paper"] is None for r in coefficients)
    assert "the paper's fit has order 3" in coefficients[0]["note"]
    assert "longest time" in numbers[1][0]["note"] and "nu_r = 0.49" in numbers[1][0]["note"]
    assert "20 % of peak" in numbers[3][0]["note"]
