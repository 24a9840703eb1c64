"""Tests of the protocol schema, its validation messages and the recovery metrics."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from smpvisco.analysis.claims.recovery import (
    heating_curve,
    merge_temperature,
    recovery_metrics,
    separation_temperature,
)
from smpvisco.core.errors import InputError
from smpvisco.mechanics.protocols import (
    CONTROLS,
    SEGMENT_KINDS,
    build_protocol,
    protocols_from_config,
)

ROOT = Path(__file__).resolve().parents[1]


def minimal(**segment):
    return {"initial_temperature_C": 100.0, "segments": [segment]}


# --- the shipped configuration -----------------------------------------------------------------


def test_config_protocols_are_the_papers_experiments():
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    protocols = protocols_from_config(config["protocols"])
    assert {"tme_155", "tme_120", "tme_85", "multi_stage"} <= set(protocols)
    assert {"dual_155_120", "dual_155_85", "dual_120_85"} <= set(protocols)
    for Td in (155, 120, 85):
        p = protocols[f"tme_{Td}"]
        assert p.family == "temperature_memory" and p.initial_temperature_C == Td
        seg = {s.name: s for s in p.segments}
        assert seg["stretch"].strain_target == 0.5 and seg["stretch"].duration_s == 120.0
        # cooling Td -> 40 degC at 3 degC/min; heating 40 -> 180 degC at 1 degC/min
        assert seg["cool"].duration_s == pytest.approx((Td - 40) / 3 * 60)
        assert seg["recover"].duration_s == pytest.approx(140 * 60)
        assert seg["recover"].control == "force" and seg["cool"].control == "strain"
        assert p.choices  # the unstated rates are recorded as modelling choices
    dual = protocols["dual_155_85"]
    seg = {s.name: s for s in dual.segments}
    assert dual.initial_temperature_C == 155 and seg["cool_1"].temperature_target_C == 85
    assert seg["stretch_2"].strain_target == 0.8
    holds = [
        s for s in protocols["multi_stage"].segments if s.kind == "hold" and s.control == "force"
    ]
    assert [s.duration_s for s in holds[1:]] == [1200.0] * 5


def test_template_cases_substitute_parameters():
    section = {
        "fam": {
            "cases": [{"name": "a", "Tp": 90}, {"name": "b", "Tp": 60}],
            "initial_temperature_C": "{Tp}",
            "description": "programmed at {Tp} degC",
            "segments": [
                {"kind": "temperature_ramp", "temperature_target_C": 40, "rate_C_per_min": 2}
            ],
        }
    }
    p = protocols_from_config(section)
    assert p["a"].initial_temperature_C == 90 and p["b"].initial_temperature_C == 60
    assert p["b"].segments[0].duration_s == pytest.approx(10 * 60)
    assert p["a"].description == "programmed at 90 degC"
    assert p["a"].parameters == {"Tp": 90}


# --- validation messages name protocol, segment index and key ----------------------------------


@pytest.mark.parametrize(
    "segment, where, words",
    [
        ({"kind": "jump"}, "p.segments[0].kind", "unknown segment kind"),
        ({"kind": "hold"}, "p.segments[0].duration_s", "needs this key"),
        ({"kind": "hold", "duration_s": "long"}, "p.segments[0].duration_s", "expected a number"),
        ({"kind": "hold", "duration_s": -1}, "p.segments[0].duration_s", ">= 0"),
        ({"kind": "hold", "duration_s": 1, "rate": 2}, "p.segments[0].rate", "not allowed"),
        (
            {"kind": "hold", "duration_s": 1, "control": "stress"},
            "p.segments[0].control",
            "control",
        ),
        ({"kind": "strain_ramp", "strain_target": 0.5}, "p.segments[0]", "exactly one of"),
        (
            {"kind": "temperature_ramp", "temperature_target_C": 40, "rate_C_per_min": 0},
            "p.segments[0].rate_C_per_min",
            "> 0",
        ),
        (
            {"kind": "release", "duration_s": 1, "control": "strain"},
            "p.segments[0].control",
            "zero",
        ),
    ],
)
def test_bad_segments_raise_input_errors_with_location(segment, where, words):
    with pytest.raises(InputError) as info:
        build_protocol("p", minimal(**segment), source="config.yaml:protocols")
    message = str(info.value)
    assert message.startswith(f"config.yaml:protocols:{where}:")
    assert words in message


def test_family_level_errors():
    with pytest.raises(InputError, match=r"protocols:x.initial_temperature_C: placeholder \{Td\}"):
        protocols_from_config(
            {"fam": {"cases": [{"name": "x", "T": 1}], "initial_temperature_C": "{Td}",
                     "segments": [{"kind": "hold", "duration_s": 1}]}}
        )  # fmt: skip
    with pytest.raises(InputError, match="need a list of cases"):
        protocols_from_config(
            {
                "fam": {
                    "initial_temperature_C": "{Td}",
                    "segments": [{"kind": "hold", "duration_s": 1}],
                }
            }
        )
    with pytest.raises(InputError, match="segment names must be unique"):
        build_protocol(
            "p",
            {"initial_temperature_C": 20, "segments": [
                {"name": "h", "kind": "hold", "duration_s": 1},
                {"name": "h", "kind": "hold", "duration_s": 2}]},
        )  # fmt: skip
    with pytest.raises(InputError, match="initial_temperature_C"):
        build_protocol("p", {"segments": [{"kind": "hold", "duration_s": 1}]})


# --- metrics on curves with known answers ------------------------------------------------------


def synthetic_run(T50=100.0, width=5.0, eps_before=0.5, eps_fixed=0.45):
    """Unload then heat 40 -> 160 degC with a logistic recovery R(T) = 1/(1+exp(-(T-T50)/w)),
    shifted so that R(40) = 0; then a hold at 160 that gains 1e-3 of recovery."""
    T = np.linspace(40, 160, 2401)
    logistic = 1 / (1 + np.exp(-(T - T50) / width))
    R = (logistic - logistic[0]) / (1 - logistic[0])
    eps = eps_fixed * (1 - R)
    rows = [(0.0, 40.0, eps_before, "fix", "hold"), (60.0, 40.0, eps_fixed, "unload", "release")]
    rows += [
        (60.0 + 60 * (t - 40), t, e, "recover", "temperature_ramp")
        for t, e in zip(T, eps, strict=True)
    ]
    rows += [(8000.0, 160.0, eps[-1] - 1e-3 * eps_fixed, "hold_160", "hold")]
    return pd.DataFrame(rows, columns=["time_s", "temperature_C", "strain", "segment",
                                       "segment_kind"])  # fmt: skip


def test_recovery_metrics_of_a_logistic_recovery():
    frame = synthetic_run()
    m = recovery_metrics(frame, smoothing_C=1.0)
    assert m["shape_fixity"] == pytest.approx(0.9, rel=1e-12)
    # R = 1/2 at T50 (the R(40) = 2e-6 offset moves it by ~1e-5 degC); T_10 = T50 - w ln 9
    assert m["T_recovery_50_C"] == pytest.approx(100.0, abs=1e-3)
    assert m["T_recovery_10_C"] == pytest.approx(100 - 5 * np.log(9), abs=1e-3)
    assert m["T_recovery_90_C"] == pytest.approx(100 + 5 * np.log(9), abs=1e-3)
    # dR/dT peaks at T50; grid 0.25 degC
    assert m["T_peak_rate_C"] == pytest.approx(100.0, abs=0.26)
    assert m["peak_rate_per_C"] == pytest.approx(1 / (4 * 5), rel=0.01)  # logistic: 1/(4w)
    hold = m["holds"]["hold_160"]
    assert hold["recovery_during_hold"] == pytest.approx(1e-3, rel=1e-9)
    assert hold["temperature_C"] == 160.0
    assert m["recovery_final"] == pytest.approx(hold["recovery_end"])


def test_recovery_metrics_reject_a_missing_unload():
    with pytest.raises(InputError, match="no segment named 'unload'"):
        recovery_metrics(synthetic_run().replace({"segment": {"unload": "x"}}))


def test_separation_and_merge_temperatures():
    T = np.linspace(40, 170, 1301)
    base = np.zeros_like(T)
    apart_after_80 = 0.001 * np.clip(T - 80, 0, None)  # |diff| = 0.01 at 90 degC
    together_after_120 = 0.001 * np.clip(130 - T, 0, None)  # |diff| <= 0.01 from 120 degC
    assert separation_temperature((T, base), (T, apart_after_80), 0.01) == pytest.approx(90.0)
    assert merge_temperature((T, base), (T, together_after_120), 0.01) == pytest.approx(120.0)
    assert np.isnan(separation_temperature((T, base), (T, base + 0.005), 0.01))
    assert np.isnan(merge_temperature((T, base), (T, base + 0.02), 0.01))
    assert merge_temperature((T, base), (T, base), 0.01) == 40.0
    with pytest.raises(InputError, match="increase strictly"):
        separation_temperature((T[::-1], base), (T, base), 0.01)


def test_heating_curve_measures_recovery_from_the_fixed_strain():
    curve = heating_curve(synthetic_run(), "recover")
    assert curve["strain"].iloc[0] == pytest.approx(0.45)  # starts at the unloaded state
    assert curve["recovered_strain"].iloc[0] == 0.0
    np.testing.assert_allclose(curve["recovery_ratio"], curve["recovered_strain"] / 0.45)
    T = curve["temperature_C"].to_numpy()
    other = curve.assign(recovered_strain=curve["recovered_strain"] + 0.02 * (T > 100.0))
    sep = separation_temperature(curve.iloc[1:], other.iloc[1:], 0.01, column="recovered_strain")
    assert 100.0 <= sep <= 100.1


def test_case_groups_of_the_shipped_config():
    import yaml

    from smpvisco.analysis.claims.cases import case_groups

    cfg = yaml.safe_load(open("config.yaml"))
    groups = case_groups(cfg["protocols"], cfg["recovery"])
    assert groups.groups["tme"] == ["tme_155", "tme_120", "tme_85"]
    assert groups.programming == {"tme_155": 155.0, "tme_120": 120.0, "tme_85": 85.0}
    assert groups.dual_pairs["dual_155_85"] == [155.0, 85.0]


def test_case_groups_name_the_bad_key():
    import copy

    import yaml

    from smpvisco.analysis.claims.cases import case_groups
    from smpvisco.core.errors import InputError

    cfg = yaml.safe_load(open("config.yaml"))
    recovery = copy.deepcopy(cfg["recovery"])
    recovery["dual_merge"] = ["dual_155_120", "dual_160_85"]
    with pytest.raises(InputError, match=r"recovery\.dual_merge.*dual_160_85"):
        case_groups(cfg["protocols"], recovery)
    recovery = copy.deepcopy(cfg["recovery"])
    recovery["claims"]["dual_family"] = "dual"
    with pytest.raises(InputError, match=r"recovery\.claims\.dual_family"):
        case_groups(cfg["protocols"], recovery)


# --- the schema (smpvisco/core/schemas/protocol.schema.yaml) ----------------------------------


def test_template_errors_name_the_family_key_path():
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    section = config["protocols"]
    section["temperature_memory"]["segments"][3]["duration_s"] = -5
    with pytest.raises(InputError) as info:
        protocols_from_config(section)
    assert str(info.value) == (
        "config.yaml:protocols:temperature_memory.segments[3].duration_s: must be >= 0, got -5"
    )
    section["temperature_memory"]["segments"][3] = "hold"
    with pytest.raises(InputError, match=r"temperature_memory\.segments\[3\]: a segment"):
        protocols_from_config(section)


def test_a_substituted_value_is_checked_like_a_written_one():
    section = {
        "fam": {
            "cases": [{"name": "a", "rate": -1.0}],
            "initial_temperature_C": 100,
            "segments": [{"kind": "temperature_ramp", "temperature_target_C": 40,
                          "rate_C_per_min": "{rate}"}],
        }
    }  # fmt: skip
    with pytest.raises(
        InputError, match=r"protocols:a\.segments\[0\]\.rate_C_per_min: must be > 0"
    ):
        protocols_from_config(section)


def test_membrane_protocol_refuses_placeholders_and_unknown_keys():
    spec = minimal(kind="hold", duration_s="{t}")
    with pytest.raises(InputError, match=r"membrane\.segments\[0\]\.duration_s: placeholders"):
        build_protocol("membrane", spec, source="config.yaml:membrane.protocol")
    spec = {**minimal(kind="hold", duration_s=1), "cases": [{"name": "x"}]}
    with pytest.raises(InputError, match=r"membrane\.cases: key not allowed for a protocol"):
        build_protocol("membrane", spec, source="config.yaml:membrane.protocol")


def test_schema_kinds_are_the_module_kinds():
    from smpvisco.core.schema import load

    branches = load("protocol")["$defs"]
    assert tuple(branches[k]["properties"]["kind"]["const"] for k in SEGMENT_KINDS) == SEGMENT_KINDS
    assert tuple(branches["control"]["enum"]) == CONTROLS
