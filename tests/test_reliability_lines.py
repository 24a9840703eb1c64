"""The report's top lines when the bands' premises fail (smpvisco.reporting.reliability_lines):
each sign of failure gives its line, and data that meet the premises give none."""

from smpvisco.reporting.reliability_lines import reliability_lines

SIMPLE = {
    "mastercurve": {
        "selected": "polynomial",
        "shift_law_model_form_dominates": False,
        "birge_factor": 1.03,
        "chain_chi2_reduced": 1.07,
    },
    "consistency": {"warnings": []},
}


def test_no_line_when_the_premises_hold():
    assert reliability_lines(SIMPLE) == []
    assert reliability_lines({}) == []  # nothing checked, nothing claimed


def test_each_failed_premise_gives_its_line():
    metrics = {
        "mastercurve": {
            **SIMPLE["mastercurve"],
            "shift_law_model_form_dominates": True,
            "shift_law_model_form_sigma": 0.4,
            "shift_law_sigma_rms": 0.45,
            "shift_factor_noise_rms": 0.05,
            "birge_factor": 9.2,
            "chain_chi2_reduced": 84.0,
        },
        "consistency": {
            "warnings": [
                "2 of 21 isotherms do not superpose (RMS log10 distance ...): s1 (0.0 degC): 0.3",
                "Kramers-Kronig: E'' predicted from E' misses it",
            ]
        },
    }
    lines = reliability_lines(metrics)
    assert len(lines) == 3  # the Kramers-Kronig warning is not a superposition failure
    assert lines[0].startswith("The data are not thermorheologically simple: 2 of 21")
    assert "polynomial" in lines[1] and "0.4 decades" in lines[1]
    assert "Birge factor 9.2" in lines[2] and "84" in lines[2]
    assert "not thermorheologically simple" in lines[2]


def test_a_small_complexity_is_named_and_the_simple_specimens_are_not():
    """The Birge line's threshold between the chi^2 of data that superpose (the virtual
    specimens: up to 1.07) and of a two-process specimen whose laws differ by 3 % (1.3)."""
    for chi2 in (0.77, 1.07):
        metrics = {"mastercurve": {**SIMPLE["mastercurve"], "chain_chi2_reduced": chi2,
                                   "birge_factor": max(1.0, chi2) ** 0.5}}  # fmt: skip
        assert reliability_lines(metrics) == []
    metrics = {"mastercurve": {**SIMPLE["mastercurve"], "chain_chi2_reduced": 1.3,
                               "birge_factor": 1.3**0.5}}  # fmt: skip
    (line,) = reliability_lines(metrics)
    assert "Birge factor 1.14" in line


def test_the_two_process_line_needs_strong_support():
    """delta AICc below -10 gives the line (the complex specimen: -1400 to -1600); the
    simple specimens' chance preferences (down to -2, weight 0.73, on the kinked one) and
    weak support do not."""

    def lines(delta):
        weight = 1.0 / (1.0 + 2.718281828459045 ** (delta / 2.0))
        mc = {**SIMPLE["mastercurve"], "two_process_weight": weight}
        mc["two_process_delta_aicc"] = delta
        return reliability_lines({**SIMPLE, "mastercurve": mc})

    assert lines(+34.0) == [] and lines(-2.0) == [] and lines(-10.0) == []
    (line,) = lines(-1500.0)
    assert "two relaxation processes" in line and "-1500" in line and "weight 1" in line
