"""Our shift factors of pyvisco's Eplexor sweeps against pyvisco's own, on one yardstick.

The yardstick (:func:`smpvisco.identification.superposition.adjacent_mismatch`): after
shifting the sweeps as exported (tests/config.pyvisco_eplexor.yaml) by a set of factors,
the RMS difference of log10 E' and of log10 E'' between neighbouring isotherms in their
overlap, averaged over the 20 pairs. Ours must not be larger than pyvisco's on either
modulus. pyvisco's factors are those pyvisco 2.1.3's ``master.get_aT`` gives on the same
file (tests/data/pyvisco/freq_Eplexor_raw__pyvisco_get_aT.csv, written by
benchmarks/bench_pyvisco.py --write-factors; re-derived here when pyvisco is installed)
and those pyvisco's own example master curve was built with
(freq_user_master__shift_factors.csv)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from smpvisco.identification.formats.by_format import ingest_by_format
from smpvisco.identification.shift.by_format import shift_by_format
from smpvisco.identification.superposition import adjacent_mismatch, shifted

ROOT = Path(__file__).resolve().parents[1]
PYVISCO = ROOT / "tests" / "data" / "pyvisco"
GET_AT = PYVISCO / "freq_Eplexor_raw__pyvisco_get_aT.csv"
EXAMPLE = PYVISCO / "freq_user_master__shift_factors.csv"


@pytest.fixture(scope="module")
def eplexor():
    """The sweeps read by the config alone, and our factors at its T_ref (-5 degC)."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_identification import load_config

    cfg = load_config(ROOT / "tests" / "config.pyvisco_eplexor.yaml")
    frame, _ = ingest_by_format([str(ROOT / cfg["dataset"]["path"])], cfg["dataset"], cfg["ingest"])
    factors = shift_by_format(frame, "frequency", cfg["mastercurve"])["factors"]
    return frame, factors.sort_values("temperature_C").reset_index(drop=True)


def _by_segment(ours: pd.DataFrame, theirs: pd.DataFrame) -> dict:
    """Their factors keyed by our segments, matched in temperature order; their set-point
    temperatures lie within 1 degC of our measured ones (0.5 degC measured at most)."""
    theirs = theirs.sort_values("T").reset_index(drop=True)
    assert len(theirs) == len(ours)
    assert np.max(np.abs(theirs["T"].to_numpy() - ours["temperature_C"].to_numpy())) < 1.0
    return dict(zip(ours["segment"].astype(str), theirs["log_aT"].astype(float), strict=True))


def _mismatch(frame, factors: dict) -> pd.DataFrame:
    return adjacent_mismatch(shifted(frame, factors))[["rms_log10_storage", "rms_log10_loss"]]


def test_recorded_factors_are_what_pyvisco_gives():
    pytest.importorskip("pyvisco")
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_pyvisco import pyvisco_once

    _, live = pyvisco_once()
    recorded = pd.read_csv(GET_AT, skiprows=[1])  # the units row
    np.testing.assert_allclose(live["T"], recorded["T"])
    # written with 6 decimals
    np.testing.assert_allclose(live["log_aT"], recorded["log_aT"], atol=1e-6)


@pytest.mark.parametrize("source", [GET_AT, EXAMPLE], ids=["get_aT", "example_master"])
def test_our_factors_superpose_the_sweeps_no_worse_than_pyviscos(eplexor, source):
    frame, factors = eplexor
    theirs = pd.read_csv(source, skiprows=[1], encoding="utf-8-sig")  # both have a units row
    ours = dict(zip(factors["segment"].astype(str), factors["log10_aT"], strict=True))
    pyvisco = _by_segment(factors, theirs)
    print("T [degC]   ours   pyvisco")
    for row in factors.itertuples():
        print(f"{row.temperature_C:8.2f} {row.log10_aT:8.3f} {pyvisco[str(row.segment)]:8.3f}")
    t_ours, t_theirs = _mismatch(frame, ours), _mismatch(frame, pyvisco)
    assert t_ours.notna().all().all()  # every neighbour pair overlaps with our factors
    # the mean over the pairs that overlap with theirs too (the example's leave the two
    # coldest sweeps apart: no overlap there counts as missing, not as zero)
    both = t_theirs.notna().all(axis=1)
    m_ours, m_theirs = t_ours[both].mean().to_numpy(), t_theirs[both].mean().to_numpy()
    print(f"mean mismatch E', E'': ours {m_ours}, pyvisco {m_theirs}, {both.sum()} pairs")
    # measured: ours 0.0037 (E') and 0.090 (E'') against get_aT's 0.0038 and 0.098 (20
    # pairs); on the 19 pairs the example's factors overlap, ours 0.0034 and 0.093 against
    # theirs 0.027 and 0.12. Shifted jointly with the
    # point noise as the only weight, ours were 0.0050 on E': the comparison can fail
    assert m_ours[0] <= m_theirs[0]
    assert m_ours[1] <= m_theirs[1]
