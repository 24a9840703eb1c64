"""Tests of the relaxation readers and segment preparation (smpvisco.identification.formats,
.segments, .resample, .dataset): readers, unit handling, rise correction,
resampling, validation.

The files are written here by an independent writer of the documented formats; expected
values come from closed-form relaxation functions, never from the reader itself.
"""

import math
import re
from pathlib import Path

import numpy as np
import pytest

from smpvisco.core.errors import InputError
from smpvisco.identification import dataset, segments
from smpvisco.identification.dataset import load_dataset
from smpvisco.identification.formats import long_table
from smpvisco.identification.formats import segments as segment_csv
from smpvisco.identification.formats import table as text_table
from smpvisco.identification.formats.long_table import read_long_table
from smpvisco.identification.formats.segments import read_segment_csv
from smpvisco.identification.resample import LogBins, log_resample
from smpvisco.identification.segments import prepare_segments

# Conversions from package units, written out independently of the module's tables.
TIME_FACTOR = {"s": 1.0, "min": 1.0 / 60.0}
STRAIN_FACTOR = {"%": 100.0, "-": 1.0}
STRESS_FACTOR = {"Pa": 1e6, "kPa": 1e3, "MPa": 1.0, "GPa": 1e-3}
TEMP_OFFSET = {"degC": 0.0, "K": 273.15}


def exp_ramp_stress(t, eps0, t_rise, E_inf, E1, tau):
    """Exact stress for a linear strain rise 0 -> eps0 over t_rise of E = E_inf + E1 e^(-t/tau).

    Boltzmann: sigma = (eps0 / t_rise) integral_{max(0, t - t_rise)}^{t} E(u) du.
    """
    a = np.maximum(t - t_rise, 0.0)
    integral = E_inf * (t - a) + E1 * tau * (np.exp(-a / tau) - np.exp(-t / tau))
    return eps0 / t_rise * integral


def instrument_times(t_rise):
    """Sampling like the virtual instrument: 0.1 t_r steps to 10 t_r, then 1 t_r to 1000 t_r."""
    fine = np.arange(1, 101) * 0.1 * t_rise
    coarse = np.arange(11, 1001) * t_rise
    return np.concatenate([fine, coarse])


def write_segment(
    path,
    t,
    T,
    strain,
    stress,
    units=("s", "degC", "%", "MPa"),
    meta=None,
    header=None,
    extra_lines=(),
):
    tu, Tu, eu, su = units
    meta = {"format": "smpvisco-dma-segment/1", "specimen": "test"} | (meta or {})
    lines = [f"# {k}: {v}" for k, v in meta.items()]
    lines += list(extra_lines)
    lines.append(header or f"time [{tu}],temperature [{Tu}],strain [{eu}],stress [{su}]")
    cols = np.column_stack(
        [
            np.asarray(t) * TIME_FACTOR[tu],
            np.asarray(T) + TEMP_OFFSET[Tu],
            np.asarray(strain) * STRAIN_FACTOR[eu],
            np.asarray(stress) * STRESS_FACTOR[su],
        ]
    )
    lines += [",".join(f"{v:.17g}" for v in row) for row in cols]
    path.write_text("\n".join(lines) + "\n")
    return path


def ramp_strain(t, eps0, t_rise):
    return eps0 * np.clip(t / t_rise, 0.0, 1.0)


def good_segment(
    path,
    T=100.0,
    E_inf=2.0,
    E1=50.0,
    tau=30.0,
    t_rise=1.0,
    eps0=0.004,
    segment=1,
    rng=None,
    temperature_noise=0.0,
    **kwargs,
):
    t = instrument_times(t_rise)
    stress = exp_ramp_stress(t, eps0, t_rise, E_inf, E1, tau)
    temps = np.full(t.size, float(T))
    if rng is not None:
        temps = temps + temperature_noise * rng.standard_normal(t.size)
    meta = {"segment": segment, "rise_time [s]": t_rise} | kwargs.pop("meta", {})
    return write_segment(path, t, temps, ramp_strain(t, eps0, t_rise), stress, meta=meta, **kwargs)


N_META_LINES = 4  # format, specimen, segment, rise_time written by good_segment
FIRST_DATA_LINE = N_META_LINES + 2  # + header line, 1-based


# --------------------------------------------------------------------------- readers


def test_units_are_converted_to_package_units(tmp_path):
    # Same physical record written in two unit systems must read identically; in
    # package units the values are the ones generated (to text round-off, 17 digits).
    t = instrument_times(2.0)
    stress = exp_ramp_stress(t, 0.005, 2.0, 1.5, 80.0, 40.0)
    strain = ramp_strain(t, 0.005, 2.0)
    temps = np.full(t.size, 80.0)
    a = read_segment_csv(write_segment(tmp_path / "a.csv", t, temps, strain, stress))
    b = read_segment_csv(
        write_segment(tmp_path / "b.csv", t, temps, strain, stress, units=("min", "K", "-", "Pa"))
    )
    for seg in (a, b):
        np.testing.assert_allclose(seg.time_s, t, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(seg.temperature_C, 80.0, rtol=1e-13)
        np.testing.assert_allclose(seg.strain, strain, rtol=1e-13)
        np.testing.assert_allclose(seg.stress_MPa, stress, rtol=1e-13)
    assert a.rise_time_source == "strain" and a.rise_time_s == pytest.approx(2.0, rel=1e-9)


def test_time_origin_and_rise_time_detected_from_strain(tmp_path):
    # The record starts 7.3 s before the rise and has samples before it; the straight-line
    # fit through the rise samples must put the origin at the start of the rise (the strain
    # is exact, so to round-off).
    t_rise, shift = 1.5, 7.3
    t = np.arange(1, 4001) * 0.15
    since = t - shift
    strain = ramp_strain(since, 0.004, t_rise)
    stress = exp_ramp_stress(np.maximum(since, 0.0), 0.004, t_rise, 1.0, 10.0, 5.0)
    seg = read_segment_csv(
        write_segment(tmp_path / "s.csv", t, np.full(t.size, 50.0), strain, stress)
    )
    assert seg.time_origin_s == pytest.approx(shift, abs=1e-9)
    assert seg.rise_time_s == pytest.approx(t_rise, rel=1e-9)
    np.testing.assert_allclose(seg.time_s, since, atol=1e-9)


def test_metadata_rise_time_takes_precedence_and_is_reported(tmp_path):
    seg = read_segment_csv(good_segment(tmp_path / "s.csv", t_rise=1.0))
    assert seg.rise_time_source == "metadata"
    assert seg.rise_time_detected_s == pytest.approx(1.0, rel=1e-9)
    assert seg.segment == 1


def test_rise_correction_matches_exact_ramp_response(tmp_path):
    # For E = E_inf + E1 exp(-t/tau) the exact ramp response after the rise is
    #   sigma/eps0 = E_inf + E1 exp(-(t - t_r/2)/tau) sinh(x)/x,  x = t_r / (2 tau),
    # so at the corrected time t_c = t - t_r/2 the reported modulus must equal
    # E(t_c) + E1 exp(-t_c/tau) (sinh(x)/x - 1) (round-off only: 1e-11), and the deviation
    # from E(t_c) must respect the docstring's worst-case bound 0.0226 E1 / (t/t_r - 1/2)^2.
    E_inf, E1, tau, t_r = 1.0, 100.0, 3.0, 1.0
    path = good_segment(tmp_path / "s.csv", E_inf=E_inf, E1=E1, tau=tau, t_rise=t_r)
    # 10000 points per decade: every sample is its own bin, no averaging.
    frame, _ = prepare_segments(
        [read_segment_csv(path)], trim_rise_times=10, points_per_decade=10000, min_points=5
    )
    tc = frame["time_s"].to_numpy()
    E = frame["modulus_MPa"].to_numpy()
    x = t_r / (2 * tau)
    exact = E_inf + E1 * np.exp(-tc / tau) * math.sinh(x) / x
    np.testing.assert_allclose(E, exact, rtol=1e-11)
    deviation = np.abs(E - (E_inf + E1 * np.exp(-tc / tau)))
    bound = 0.0226 * E1 / ((tc + t_r / 2) / t_r - 0.5) ** 2
    assert np.all(deviation <= bound)
    # Without the half-rise shift the first-order error is far larger (so the test can fail).
    uncorrected = np.abs(E - (E_inf + E1 * np.exp(-(tc + t_r / 2) / tau)))
    assert uncorrected[0] > 20 * deviation[0]
    assert tc[0] == pytest.approx(10 * t_r - t_r / 2)


def test_log_resampling_is_exact_for_a_power_law():
    # log E linear in log t: the bin means of (log t, log E) lie on the same line.
    t = np.arange(1, 20001) * 0.05
    E = 3.0 * t**-0.3
    tr, Er, counts, noise = log_resample(t, E, 10)
    np.testing.assert_allclose(Er, 3.0 * tr**-0.3, rtol=1e-12)
    assert counts.sum() == t.size
    assert noise < 1e-10  # a straight line in each bin leaves no residual


def test_noise_estimate_and_averaging():
    # Multiplicative log-normal noise of known sigma on a power law.  The pooled within-bin
    # estimate has ~19000 degrees of freedom: relative standard error sqrt(1/(2 dof)) = 0.5 %,
    # so 5 % is a 10-sigma tolerance.  The resampled points scatter by sigma/sqrt(n_bin):
    # their normalised residuals must have unit RMS within 3 sigma of a chi2 with ~40 dof.
    rng = np.random.default_rng(1)
    sigma = 0.003
    t = np.arange(1, 20001) * 0.05
    E = 3.0 * t**-0.3 * 10 ** (sigma * rng.standard_normal(t.size))
    tr, Er, counts, noise = log_resample(t, E, 10)
    assert noise == pytest.approx(sigma, rel=0.05)
    z = (np.log10(Er) - np.log10(3.0 * tr**-0.3)) / (sigma / np.sqrt(counts))
    assert abs(np.sqrt(np.mean(z**2)) - 1) < 3 * np.sqrt(1 / (2 * z.size))


def _power_law_with_instrument_noise(rng, s_rel, s_abs, n=20_000):
    """A power law in log-log (no curvature within a bin, so the bins' straight lines
    leave noise only) with relative and absolute noise of known size."""
    t = np.arange(1, n + 1) * 0.05
    E = 200.0 * t**-0.8  # 2200 .. 0.8 MPa: s_abs / E from 5e-6 to 0.013
    return t, E * (1.0 + s_rel * rng.standard_normal(n)) + s_abs * rng.standard_normal(n)


def _fisher_standard_errors(t, E_true, points_per_decade, s_rel, s_abs):
    """Standard errors of the two variances a = (s_rel / ln 10)^2, b = (s_abs / ln 10)^2
    from the Fisher information at the truth: per bin of n >= 3 samples, SSR / (n - 2)
    has variance 2 v^2 / (n - 2), v = a + b / E^2 (written out here, not taken from the
    module)."""
    bins = np.floor(np.log10(t) * points_per_decade + 1e-9)
    _, inverse, counts = np.unique(bins, return_inverse=True, return_counts=True)
    E_bin = 10 ** (np.bincount(inverse, weights=np.log10(E_true)) / counts)
    use = counts >= 3
    x = np.column_stack([np.ones(use.sum()), 1.0 / E_bin[use] ** 2])
    v = (s_rel**2 + (s_abs / E_bin[use]) ** 2) / math.log(10) ** 2
    information = (x * ((counts[use] - 2) / (2 * v**2))[:, None]).T @ x
    return np.sqrt(np.diag(np.linalg.inv(information)))


def test_noise_model_recovers_relative_and_absolute_noise():
    # The maximum-likelihood estimate is unbiased to first order with the Fisher standard
    # errors; 4 of them (a two-sided normal tail of 6e-5) bound the estimate of each
    # variance. The estimate's own covariance is the same Fisher information at the
    # estimate: within 10 % of the truth's (the estimate is within a few per cent).
    rng = np.random.default_rng(11)
    s_rel, s_abs = 0.003, 0.01
    t, E = _power_law_with_instrument_noise(rng, s_rel, s_abs)
    resampler = LogBins(20)
    resampler.add(t, E)
    model = resampler.noise_model()
    se = _fisher_standard_errors(t, 200.0 * t**-0.8, 20, s_rel, s_abs)
    truth = np.array([s_rel, s_abs]) ** 2 / math.log(10) ** 2
    assert np.all(np.abs(model.variances - truth) < 4 * se), (model.variances, truth, se)
    assert se[0] < 0.05 * truth[0] and se[1] < 0.05 * truth[1]  # the test can fail
    np.testing.assert_allclose(np.sqrt(np.diag(model.covariance)), se, rtol=0.1)
    # and the sigma of a sample at E follows: at the last bin (E ~ 0.8 MPa) the absolute
    # part is four times the relative one, at the first (E ~ 2200 MPa) it is nothing
    sd_true = np.hypot(s_rel, s_abs / np.array([2200.0, 0.8])) / math.log(10)
    np.testing.assert_allclose(model.sd_log10E([2200.0, 0.8]), sd_true, rtol=0.05)


def test_noise_model_of_relative_noise_alone_is_the_pooled_sigma():
    # Without absolute noise, the estimate of b is 0 within its standard error and the
    # model's sigma is the pooled one (noise_log10E_sample) to its standard error
    # (relative sqrt(1 / (2 dof)) = 0.5 % at ~19000 dof): within 2 %.
    rng = np.random.default_rng(12)
    t, E = _power_law_with_instrument_noise(rng, 0.003, 0.0)
    resampler = LogBins(20)
    resampler.add(t, E)
    pooled = resampler.result()[3]
    model = resampler.noise_model()
    se = _fisher_standard_errors(t, 200.0 * t**-0.8, 20, 0.003, 1e-12)
    assert model.variances[1] < 4 * se[1]
    np.testing.assert_allclose(model.sd_log10E([2200.0, 0.8]), pooled, rtol=0.02)


def test_ingest_reports_the_noise_model_of_each_file(tmp_path):
    # A segment CSV whose stress (a power law, 50 t^-1 MPa of modulus, so the bins see no
    # curvature) carries relative noise 0.002 and absolute noise 2e-6 MPa (a force
    # resolution over the cross-section, 1 % of the last stress): the report gives both,
    # the absolute part as modulus (stress / hold strain) and as stress, each variance
    # within 4 Fisher standard errors of this design (~1000 samples in 40 bins).
    rng = np.random.default_rng(5)
    t = instrument_times(1.0)
    eps0, s_rel, s_stress = 0.004, 0.002, 2e-6
    stress = eps0 * 50.0 / np.maximum(t - 0.5, 0.05)
    noisy = stress * (1 + s_rel * rng.standard_normal(t.size))
    noisy = noisy + s_stress * rng.standard_normal(t.size)
    strain = ramp_strain(t, eps0, 1.0)
    meta = {"segment": 1, "rise_time [s]": 1.0}
    path = write_segment(tmp_path / "s.csv", t, np.full(t.size, 80.0), strain, noisy, meta=meta)
    _, report = prepare_segments([read_segment_csv(path)])
    model = report["segments"][0]["noise_log10E_model"]
    kept = t[t >= 10.0] - 0.5
    se = _fisher_standard_errors(kept, 50.0 / kept, 20, s_rel, s_stress / eps0)
    got = np.array([model["relative_sd"], model["absolute_sd_MPa"]]) ** 2 / math.log(10) ** 2
    truth = np.array([s_rel, s_stress / eps0]) ** 2 / math.log(10) ** 2
    assert np.all(np.abs(got - truth) < 4 * se), (got, truth, se)
    assert np.all(se < 0.3 * truth)  # informative enough that a wrong model fails
    assert model["absolute_sd_stress_MPa"] == pytest.approx(model["absolute_sd_MPa"] * eps0)
    assert model["dof"] > 0 and model["bins"] > 10


def test_prepare_reports_temperature_mean_and_modulus(tmp_path):
    rng = np.random.default_rng(7)
    path = good_segment(tmp_path / "s.csv", T=120.0, rng=rng, temperature_noise=0.05)
    raw = read_segment_csv(path)
    frame, report = prepare_segments([raw], points_per_decade=20)
    entry = report["segments"][0]
    assert entry["temperature_mean_C"] == pytest.approx(np.mean(raw.temperature_C), abs=1e-12)
    assert entry["hold_strain"] == pytest.approx(0.004, rel=1e-12)
    assert entry["n_raw"] == raw.time_s.size
    assert entry["n_kept"] == np.count_nonzero(raw.time_s >= 10.0)
    assert set(frame.columns) == {
        "segment",
        "temperature_C",
        "time_s",
        "modulus_MPa",
        "n_samples",
    }
    # every kept raw sample lands in exactly one resampled point
    assert frame["n_samples"].sum() == entry["n_kept"]
    # Geometric-mean resampling: with x = log10 t, f = log10 E(x) and a bin of width
    # w = 1/20 decade, Jensen's inequality bounds |mean f(x) - f(mean x)| by
    # max|f''| var(x) / 2 <= max|f''| w^2 / 8 (var of anything on an interval <= (w/2)^2).
    tc = frame["time_s"].to_numpy()
    x = 1.0 / (2 * 30.0)

    def log_exact(xx):
        return np.log10(2.0 + 50.0 * np.exp(-(10**xx) / 30.0) * math.sinh(x) / x)

    grid = np.linspace(np.log10(tc[0]) - 0.05, np.log10(tc[-1]) + 0.05, 4001)
    h = grid[1] - grid[0]
    f2 = np.abs(np.diff(log_exact(grid), 2)) / h**2
    bound = f2.max() * (1 / 20) ** 2 / 8
    error = np.abs(np.log10(frame["modulus_MPa"].to_numpy()) - log_exact(np.log10(tc)))
    assert np.all(error <= bound)
    assert error.max() > 0.05 * bound  # the bound is not vacuous here


def write_long(path, rows, header="set,Time [min],E [Pa],Temp [K]"):
    lines = [header] + [",".join(str(v) for v in r) for r in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_long_table_reader_with_mapping_and_units(tmp_path):
    t = np.geomspace(1, 1000, 30)
    # The sets alternate row by row: rows of a segment need not be contiguous.
    rows = [
        (f"run{k}", ti / 60.0, E0 * ti**-0.2 * 1e6, T + 273.15)
        for ti in t
        for k, (T, E0) in enumerate([(90.0, 500.0), (100.0, 300.0)])
    ]
    path = write_long(tmp_path / "long.csv", rows)
    columns = {"time": "Time", "modulus": "E", "temperature": "Temp", "segment": "set"}
    segs = read_long_table(path, columns=columns)
    assert [s.segment for s in segs] == ["run0", "run1"]
    for s, (T, E0) in zip(segs, [(90.0, 500.0), (100.0, 300.0)], strict=True):
        np.testing.assert_allclose(s.temperature_C, T, rtol=1e-12)
        np.testing.assert_allclose(s.modulus_MPa, E0 * s.time_s**-0.2, rtol=1e-12)
    # Units may come from arguments when the header has none.
    path2 = write_long(tmp_path / "long2.csv", rows, header="set,Time,E,Temp")
    segs2 = read_long_table(
        path2, columns=columns, units={"time": "min", "modulus": "Pa", "temperature": "K"}
    )
    np.testing.assert_allclose(segs2[0].time_s, segs[0].time_s, rtol=1e-14)
    # A min_time trim replaces the rise-based trim (no rise information in long tables).
    frame, report = prepare_segments(segs, min_time_s=10.0, points_per_decade=10, min_points=5)
    assert frame["time_s"].min() >= 10.0
    assert report["segments"][0]["rise_time_s"] is None


def test_long_table_bad_inputs(tmp_path):
    rows = [("a", 1.0, 5e8, 300.0), ("a", 2.0, 4e8, 300.0)]
    path = write_long(tmp_path / "l.csv", rows)
    columns = {"time": "Time", "modulus": "E", "temperature": "Temp", "segment": "set"}
    with pytest.raises(InputError, match="unit 'min' in the header but 's' given"):
        read_long_table(path, columns=columns, units={"time": "s"})
    with pytest.raises(InputError, match="missing column") as err:
        read_long_table(path, columns=columns | {"modulus": "Modulus"})
    assert err.value.where == "column 'modulus'"
    nounit = write_long(tmp_path / "n.csv", rows, header="set,Time,E [Pa],Temp [K]")
    with pytest.raises(InputError, match="no unit given"):
        read_long_table(nounit, columns=columns)
    again = write_long(tmp_path / "b.csv", rows + [("a", 1.0, 3e8, 300.0)])
    with pytest.raises(InputError, match="appears twice") as err:
        read_long_table(again, columns=columns)
    assert err.value.where == "row 4"


def test_load_dataset_reads_a_folder(tmp_path):
    # Three segments of the same material at shifts 0, 1, 2 decades (tau scaled): they
    # overlap, come back sorted by temperature, and the report has one entry each.
    for k, T in enumerate([140.0, 120.0, 100.0]):
        good_segment(tmp_path / f"seg_{k}.csv", T=T, tau=30.0 * 10**k, segment=k + 1)
    frame, report = load_dataset(tmp_path, "segments", {"points_per_decade": 10})
    assert report["n_segments"] == 3
    assert [e["temperature_mean_C"] for e in report["segments"]] == [100.0, 120.0, 140.0]
    assert list(frame.groupby("segment", sort=False)["temperature_C"].first()) == [
        100.0,
        120.0,
        140.0,
    ]
    assert len(report["files"]) == 3


# --------------------------------------------------------------------------- bad input

# Each case: (mutation of a good file's lines, expected 'where', pattern of the problem).
# Line numbers are 1-based as an editor shows them; the first data row is FIRST_DATA_LINE.
ROW = FIRST_DATA_LINE + 150  # a row in the hold


def _replace_cell(lines, line_no, column, value):
    cells = lines[line_no - 1].split(",")
    cells[column] = value
    lines[line_no - 1] = ",".join(cells)


def _mut_cell(line_no, column, value):
    def mutate(lines):
        _replace_cell(lines, line_no, column, value)

    return mutate


def _mut_header(new_header):
    def mutate(lines):
        lines[FIRST_DATA_LINE - 2] = new_header

    return mutate


def _mut_extra_field(lines):
    lines[ROW - 1] += ",3"


def _mut_meta(key_line):
    def mutate(lines):
        lines.insert(0, key_line)

    return mutate


BAD_CASES = {
    "missing column": (
        _mut_header("time [s],temperature [degC],strain [%]"),
        "column 'stress'",
        "missing column",
    ),
    "unknown unit case": (
        _mut_header("time [s],temperature [degC],strain [%],stress [mpa]"),
        "column 'stress'",
        "ambiguous unit 'mpa'",
    ),
    "unknown unit": (
        _mut_header("time [h],temperature [degC],strain [%],stress [MPa]"),
        "column 'time'",
        "unknown unit 'h'",
    ),
    "missing unit": (
        _mut_header("time [s],temperature,strain [%],stress [MPa]"),
        "column 'temperature'",
        "no unit",
    ),
    "non-numeric": (_mut_cell(ROW, 3, "1.2.3"), f"row {ROW}", "non-numeric"),
    "empty cell": (_mut_cell(ROW, 1, ""), f"row {ROW}", "non-numeric or missing"),
    "nan cell": (_mut_cell(ROW, 2, "nan"), f"row {ROW}", "non-numeric or missing"),
    "extra field": (_mut_extra_field, f"row {ROW}", "5 fields"),
    "repeated time": (
        lambda ls: _replace_cell(ls, ROW, 0, ls[ROW - 2].split(",")[0]),
        f"row {ROW}",
        f"appears twice \\(rows {ROW - 1} and {ROW}\\)",
    ),
    "negative time": (_mut_cell(FIRST_DATA_LINE, 0, "-0.05"), f"row {FIRST_DATA_LINE}", "negative"),
    "overflow": (_mut_cell(ROW, 3, "1e308"), f"row {ROW}", "not finite"),
    "negative stress": (_mut_cell(ROW, 3, "-0.001"), f"row {ROW}", "non-positive modulus"),
    "zero stress": (_mut_cell(ROW, 3, "0"), f"row {ROW}", "non-positive modulus"),
    "second temperature": (_mut_cell(ROW, 1, "103.5"), f"row {ROW}", "more than one temperature"),
    "bad rise metadata": (_mut_meta("# rise_time [s]: fast"), "row 1", "not a number"),
    "bad metadata unit": (_mut_meta("# rise_time [h]: 1"), "row 1", "unknown unit 'h'"),
    "wrong format": (lambda ls: ls.__setitem__(0, "# format: other-tool/2"), "metadata", "is not"),
}


@pytest.mark.parametrize("case", list(BAD_CASES))
def test_bad_segment_files_raise_input_error(tmp_path, case):
    mutate, where, pattern = BAD_CASES[case]
    path = good_segment(tmp_path / "bad.csv")
    lines = path.read_text().splitlines()
    mutate(lines)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=pattern) as err:
        load_dataset(path, "segments", {"temperature_tolerance_C": 1.0})
    assert err.value.where == where
    assert str(path) in str(err.value)


@pytest.mark.parametrize("seed", range(6))
def test_reported_row_is_the_editor_line_for_random_corruptions(tmp_path, seed):
    # Property: wherever a non-numeric cell is put, the error names exactly its line,
    # also with blank lines and comments inside the data that shift the numbering.
    rng = np.random.default_rng(seed)
    path = good_segment(tmp_path / "r.csv")
    lines = path.read_text().splitlines()
    blank_at = int(rng.integers(FIRST_DATA_LINE, len(lines)))
    lines.insert(blank_at, "")
    lines.insert(int(rng.integers(FIRST_DATA_LINE, len(lines))), "# operator note")
    data_lines = [
        i + 1
        for i, s in enumerate(lines)
        if i + 1 >= FIRST_DATA_LINE and s and not s.startswith("#")
    ]
    target = int(rng.choice(data_lines))
    _replace_cell(lines, target, int(rng.integers(0, 4)), rng.choice(["x", "--", "1e", "n/a"]))
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as err:
        read_segment_csv(path)
    assert err.value.where == f"row {target}"


def test_empty_and_header_only_files(tmp_path):
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    with pytest.raises(InputError, match="empty file"):
        read_segment_csv(empty)
    comments_only = tmp_path / "comments.csv"
    comments_only.write_text("# format: smpvisco-dma-segment/1\n\n")
    with pytest.raises(InputError, match="empty file"):
        read_segment_csv(comments_only)
    header_only = tmp_path / "header.csv"
    header_only.write_text("time [s],temperature [degC],strain [%],stress [MPa]\n")
    with pytest.raises(InputError, match="no data rows"):
        read_segment_csv(header_only)


def test_no_files_matching(tmp_path):
    (tmp_path / "notes.txt").write_text("nothing here")
    with pytest.raises(InputError, match=r"no files matching '\*\.csv'"):
        load_dataset(tmp_path, "segments")
    with pytest.raises(InputError, match="no such file"):
        load_dataset(tmp_path / "missing", "segments")


def test_unresolved_rise_without_metadata(tmp_path):
    # Ideal step sampled only in the hold, no rise_time metadata: nothing to detect from.
    t = np.arange(1, 2001) * 1.0
    path = write_segment(
        tmp_path / "s.csv", t, np.full(t.size, 90.0), np.full(t.size, 0.004), np.full(t.size, 1.0)
    )
    with pytest.raises(InputError, match="cannot determine the rise time"):
        read_segment_csv(path)


def test_too_few_points_after_trimming(tmp_path):
    path = good_segment(tmp_path / "s.csv")
    with pytest.raises(InputError, match="at least 500 are needed"):
        load_dataset(path, "segments", {"min_points": 500})
    with pytest.raises(InputError, match="only 0 resampled points"):
        load_dataset(path, "segments", {"min_time_s": 1e6})


def test_two_segments_at_the_same_temperature(tmp_path):
    a = good_segment(tmp_path / "a.csv", T=100.0, segment=1)
    b = good_segment(tmp_path / "b.csv", T=100.4, segment=2, tau=60.0)
    with pytest.raises(InputError, match="same temperature") as err:
        load_dataset(tmp_path, "segments", {"temperature_tolerance_C": 1.0})
    assert str(a) in str(err.value) and str(b) in str(err.value)


def test_non_overlapping_neighbours_name_both_files_and_ranges(tmp_path):
    # Flat curves at 100 and 2 MPa: no common modulus, so no horizontal shift can match.
    a = good_segment(tmp_path / "a.csv", T=80.0, E_inf=100.0, E1=1.0, segment=1)
    b = good_segment(tmp_path / "b.csv", T=90.0, E_inf=2.0, E1=0.01, segment=2)
    with pytest.raises(InputError, match="does not overlap") as err:
        load_dataset(tmp_path, "segments")
    message = str(err.value)
    assert str(a) in message and str(b) in message
    # Both ranges are quoted (a: 100..100.7 MPa, b: 2..2.007 MPa from the analytic curves).
    assert re.search(r"100(\.\d+)?\.\.100\.\d+ MPa", message)
    assert re.search(r" 2(\.\d+)?\.\.2\.\d+ MPa", message)


def test_duplicate_segment_ids_and_collected_problems(tmp_path):
    good_segment(tmp_path / "a.csv", T=80.0, segment=3)
    good_segment(tmp_path / "b.csv", T=90.0, segment=3, tau=3.0)
    with pytest.raises(InputError, match="segment id 3 also used"):
        load_dataset(tmp_path, "segments")
    # Two independently broken files: one error that lists both.
    for name, header in (
        ("a.csv", "time [h],temperature [degC],strain [%],stress [MPa]"),
        ("b.csv", "time [s],temperature [degC],strain [%]"),
    ):
        lines = (tmp_path / name).read_text().splitlines()
        lines[FIRST_DATA_LINE - 2] = header
        (tmp_path / name).write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match="2 problems") as err:
        load_dataset(tmp_path, "segments")
    assert "a.csv:column 'time'" in str(err.value) and "b.csv:column 'stress'" in str(err.value)


def test_unknown_option_is_rejected(tmp_path):
    good_segment(tmp_path / "a.csv")
    with pytest.raises(InputError, match="unknown option 'points_per_decad'"):
        load_dataset(tmp_path, "segments", {"points_per_decad": 10})
    with pytest.raises(InputError, match="trim_rise_times = 0.5 < 1"):
        load_dataset(tmp_path, "segments", {"trim_rise_times": 0.5})


# --------------------------------------------------------------------------- repairs and variants


def _two_segments(tmp_path, **kwargs):
    tmp_path.mkdir(exist_ok=True)
    good_segment(tmp_path / "a.csv", T=100.0, segment=1, **kwargs)
    good_segment(tmp_path / "b.csv", T=110.0, segment=2, tau=3.0, **kwargs)
    return tmp_path


def _rewrite(path, mutate):
    lines = path.read_text().splitlines()
    mutate(lines)
    path.write_text("\n".join(lines) + "\n")


def test_unsorted_time_is_sorted_and_noted(tmp_path):
    reference = load_dataset(_two_segments(tmp_path / "ref"), "segments")[0]
    folder = _two_segments(tmp_path / "rev")
    head = FIRST_DATA_LINE - 1
    _rewrite(folder / "a.csv", lambda ls: ls.__setitem__(slice(head, None), ls[head:][::-1]))
    frame, report = load_dataset(folder, "segments")
    # Same numbers as the sorted file: the order of the rows carries no information.
    pd_equal = frame.reset_index(drop=True).equals(reference.reset_index(drop=True))
    assert pd_equal
    entry = next(e for e in report["segments"] if e["file"].endswith("a.csv"))
    assert entry["time_sorted"] is True
    assert any("not ascending; sorted" in w for w in report["warnings"])


def test_extra_columns_are_ignored_and_listed(tmp_path):
    reference = load_dataset(_two_segments(tmp_path / "ref"), "segments")[0]
    folder = _two_segments(tmp_path / "extra")

    def add_column(lines):
        lines[FIRST_DATA_LINE - 2] += ",force [N],note"
        for k in range(FIRST_DATA_LINE - 1, len(lines)):
            lines[k] += ",1.5,ok"

    _rewrite(folder / "a.csv", add_column)
    frame, report = load_dataset(folder, "segments")
    assert frame.equals(reference)
    assert any("extra columns ignored: 'force', 'note'" in w for w in report["warnings"])


@pytest.mark.parametrize(
    "header",
    [
        "time [S],temperature [degc],strain [%],stress [MPA]",
        "Time [sec],Temperature [°C],Strain [-],Stress [KPA]",
    ],
)
def test_unit_spellings_that_are_unambiguous_are_accepted(tmp_path, header):
    t = instrument_times(1.0)
    stress = exp_ramp_stress(t, 0.004, 1.0, 2.0, 50.0, 30.0)
    strain = ramp_strain(t, 0.004, 1.0)
    ref = read_segment_csv(
        write_segment(tmp_path / "r.csv", t, np.full(t.size, 90.0), strain, stress)
    )
    strain_scale = 1.0 if "[-]" in header else 100.0
    stress_scale = 1e3 if "KPA" in header else 1.0
    lines = [header] + [
        f"{float(a)!r},90.0,{float(b * strain_scale)!r},{float(c * stress_scale)!r}"
        for a, b, c in zip(t, strain, stress, strict=True)
    ]
    (tmp_path / "v.csv").write_text("\n".join(lines) + "\n")
    seg = read_segment_csv(tmp_path / "v.csv")
    np.testing.assert_allclose(seg.stress_MPa, ref.stress_MPa, rtol=1e-14)
    np.testing.assert_allclose(seg.strain, ref.strain, rtol=1e-14)


def test_millipascal_spelling_is_refused_as_ambiguous(tmp_path):
    path = good_segment(tmp_path / "s.csv")
    _rewrite(path, _mut_header("time [s],temperature [degC],strain [%],stress [mPa]"))
    with pytest.raises(InputError, match="ambiguous unit 'mPa': milli- or megapascal"):
        read_segment_csv(path)


def test_column_and_unit_mapping_from_config_for_segment_files(tmp_path):
    folder = _two_segments(tmp_path / "ref")
    reference = load_dataset(folder, "segments")[0]
    mapped = tmp_path / "mapped"
    mapped.mkdir()
    for name in ("a.csv", "b.csv"):
        lines = (folder / name).read_text().splitlines()
        lines[FIRST_DATA_LINE - 2] = "t,Temp [degC],eps,sig [MPa]"
        (mapped / name).write_text("\n".join(lines) + "\n")
    options = {
        "columns": {"time": "t", "temperature": "Temp", "strain": "eps", "stress": "sig"},
        "units": {"time": "s", "strain": "%"},
    }
    frame, _ = load_dataset(mapped, "segments", options)
    assert frame.equals(reference)
    with pytest.raises(InputError, match="no unit given") as err:
        load_dataset(mapped, "segments", {"columns": options["columns"]})
    assert err.value.where == "column 't'"
    with pytest.raises(InputError, match="unknown column role 'modulus'"):
        load_dataset(mapped, "segments", {"columns": {"modulus": "sig"}})


def test_set_point_far_from_the_measured_temperature_is_refused(tmp_path):
    folder = _two_segments(tmp_path, meta={"temperature_setpoint [degC]": 120})
    with pytest.raises(
        InputError, match="set point 120.000 degC but the temperature column"
    ) as err:
        load_dataset(folder, "segments")
    assert "a.csv" in err.value.source and "100.000 degC" in str(err.value)
    assert err.value.where == "metadata 'temperature_setpoint'"
    # Within the stated tolerance (5 degC by default, a thermocouple offset) it passes.
    load_dataset(folder, "segments", {"setpoint_tolerance_C": 25.0})


def test_a_single_segment_is_refused_at_ingest(tmp_path):
    good_segment(tmp_path / "only.csv")
    with pytest.raises(InputError, match="only one segment") as err:
        load_dataset(tmp_path, "segments")
    assert err.value.source.endswith("only.csv")


@pytest.mark.parametrize("label", ["=HYPERLINK(1)", "+1+2", "-x", "@SUM(A1)"])
def test_formula_like_labels_are_quoted(tmp_path, label):
    good_segment(tmp_path / "a.csv", T=100.0, segment=label)
    good_segment(tmp_path / "b.csv", T=110.0, segment=2, tau=3.0)
    frame, report = load_dataset(tmp_path, "segments")
    labels = set(frame["segment"].astype(str))
    assert f"'{label}" in labels and not any(x.startswith(("=", "+", "-", "@")) for x in labels)
    assert any("quoted" in w for w in report["warnings"])


def test_huge_cell_is_cut_in_the_message(tmp_path):
    path = good_segment(tmp_path / "s.csv")
    _rewrite(path, _mut_cell(ROW, 3, "x" * 5_000_000))
    with pytest.raises(InputError) as err:
        read_segment_csv(path)
    message = str(err.value)
    assert err.value.where == f"row {ROW}" and "(5000000 characters)" in message
    assert len(message) < 300 and "\n" not in message


def test_fast_and_line_by_line_readers_agree(tmp_path, monkeypatch):
    # A bad cell (here: the C reader refused) sends the file to the line-by-line reader;
    # the values and the row numbers must be those of the regular file read in C.
    path = good_segment(tmp_path / "s.csv")
    fast = read_segment_csv(path)
    _rewrite(path, lambda ls: ls.insert(len(ls), "# end of record"))
    monkeypatch.setattr(text_table, "_fast_cells", lambda *args, **kwargs: None)
    slow = read_segment_csv(path)
    np.testing.assert_array_equal(fast.stress_MPa, slow.stress_MPa)
    np.testing.assert_array_equal(fast.rows, slow.rows)
    assert fast.rows[0] == FIRST_DATA_LINE


# --------------------------------------------------------------------------- chunks
# The readers parse CHUNK_ROWS rows at a time and the resampling is a streaming reduction
# over chunks of samples.  Results must be bit-identical to the whole record at once:
# same floats, same rows in messages.  Small chunks put many boundaries inside bins.

SHIPPED = Path(__file__).resolve().parents[1] / "data/raw/virtual_nafion/relaxation"


def whole_record_binning(time_s, modulus_MPa, points_per_decade):
    """The log-uniform binning over the whole record at once, written out plainly: the
    route the chunked reduction must reproduce bit for bit."""
    x, y = np.log10(time_s), np.log10(modulus_MPa)
    bins = np.floor(x * points_per_decade + 1e-9).astype(np.int64)
    _, inverse, counts = np.unique(bins, return_inverse=True, return_counts=True)
    x_mean = np.bincount(inverse, weights=x) / counts
    y_mean = np.bincount(inverse, weights=y) / counts
    dx, dy = x - x_mean[inverse], y - y_mean[inverse]
    sxx = np.bincount(inverse, weights=dx * dx)
    sxy = np.bincount(inverse, weights=dx * dy)
    syy = np.bincount(inverse, weights=dy * dy)
    usable = (counts >= 3) & (sxx > 0)
    ssr = syy[usable] - sxy[usable] ** 2 / sxx[usable]
    noise = math.sqrt(max(float(np.sum(ssr)), 0.0) / np.sum(counts[usable] - 2))
    return 10.0**x_mean, 10.0**y_mean, counts, noise


def _noisy_record(n=20_000, seed=3):
    rng = np.random.default_rng(seed)
    t = np.arange(1, n + 1) * 0.05  # uniform sampling: late bins hold thousands of samples
    return t, 10.0 * t**-0.2 * np.exp(0.01 * rng.standard_normal(n))


@pytest.mark.parametrize("chunk", [1, 7, 250, 1000, 10**9])
def test_streamed_binning_equals_whole_record_binning(chunk):
    t, E = _noisy_record()
    bins = np.floor(np.log10(t) * 20 + 1e-9)
    if chunk < t.size:  # boundaries inside bins, and a bin spanning several chunks
        inside = [k for k in range(chunk, t.size, chunk) if bins[k - 1] == bins[k]]
        assert inside and np.max(np.unique(bins, return_counts=True)[1]) > 2 * chunk
    resampler = LogBins(20)
    for k in range(0, t.size, chunk):
        resampler.add(t[k : k + chunk], E[k : k + chunk])
    got, expected = resampler.result(), whole_record_binning(t, E, 20)
    for a, b in zip(got[:3], expected[:3], strict=True):
        np.testing.assert_array_equal(a, b)
    assert got[3] == expected[3]
    got = log_resample(t, E, 20)
    for a, b in zip(got, expected, strict=True):
        np.testing.assert_array_equal(a, b)


def test_streamed_binning_refuses_time_going_back():
    resampler = LogBins(20)
    resampler.add([1.0, 2.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="ascending"):
        resampler.add([1.5], [1.0])


# the modules whose chunked loops default to CHUNK_ROWS
CHUNKED_MODULES = (text_table, segment_csv, long_table, segments, dataset)


def _small_chunks(monkeypatch, rows=7, scan_bytes=61):
    # every chunked loop of the module, and the block scan of the file for blank and
    # comment lines, at sizes that put boundaries everywhere (also inside lines)
    for module in CHUNKED_MODULES:
        monkeypatch.setattr(module, "CHUNK_ROWS", rows)
    monkeypatch.setattr(text_table, "_SCAN_BYTES", scan_bytes)


def _same_segment(a, b):
    for name in ("time_s", "temperature_C", "rows", "stress_MPa", "strain", "modulus_MPa"):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            np.testing.assert_array_equal(x, y, err_msg=name)
    for name in ("segment", "rise_time_s", "time_origin_s", "time_sorted", "ignored_columns"):
        assert getattr(a, name) == getattr(b, name), name


def test_chunked_reader_equals_whole_file_reader(tmp_path, monkeypatch):
    path = good_segment(tmp_path / "s.csv", rng=np.random.default_rng(1), temperature_noise=0.1)
    n_rows = len(path.read_text().splitlines()) - FIRST_DATA_LINE + 1
    whole = read_segment_csv(path, chunk_rows=10**9)
    frame, report = prepare_segments([whole], chunk_rows=10**9)
    _small_chunks(monkeypatch)
    assert n_rows > 100 * text_table.CHUNK_ROWS
    chunked = read_segment_csv(path)
    _same_segment(chunked, whole)
    frame_c, report_c = prepare_segments([chunked])
    assert frame_c.equals(frame) and report_c == report


def test_chunked_long_table_equals_whole_file_reader(tmp_path, monkeypatch):
    t = np.arange(1, 2001) * 0.5
    rows = ["set,time [s],E [MPa],Temp [degC]"]
    for k, tk in enumerate(t):  # two segments interleaved row by row, one in reverse time
        seg, time = ("a", float(tk)) if k % 2 else ("b", float(t[-1 - k]))
        rows.append(f"{seg},{time!r},{10 * time**-0.1 * (1 + 0.01 * math.sin(k))!r},{50 + k % 2}")
    path = tmp_path / "long.csv"
    path.write_text("\n".join(rows) + "\n")
    columns = {"segment": "set", "modulus": "E", "temperature": "Temp"}
    whole = read_long_table(path, columns, chunk_rows=10**9)
    _small_chunks(monkeypatch, rows=5)
    chunked = read_long_table(path, columns)
    assert [s.segment for s in chunked] == ["b", "a"] and chunked[0].time_sorted
    for a, b in zip(chunked, whole, strict=True):
        _same_segment(a, b)


def test_chunked_dataset_equals_whole_files_on_the_shipped_data(monkeypatch):
    frame, report = load_dataset(SHIPPED, "segments", chunk_rows=10**9)
    _small_chunks(monkeypatch, rows=13)
    frame_c, report_c = load_dataset(SHIPPED, "segments")
    assert frame_c.equals(frame) and report_c == report


@pytest.mark.parametrize("case", list(BAD_CASES))
def test_bad_rows_are_named_alike_with_small_chunks(tmp_path, monkeypatch, case):
    mutate, _, _ = BAD_CASES[case]
    path = good_segment(tmp_path / "bad.csv")
    lines = path.read_text().splitlines()
    mutate(lines)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as whole:
        load_dataset(path, "segments", chunk_rows=10**9)
    _small_chunks(monkeypatch, rows=3, scan_bytes=5)
    with pytest.raises(InputError) as chunked:
        load_dataset(path, "segments")
    assert str(chunked.value) == str(whole.value)


def _line_by_line_refused(*args, **kwargs):
    raise AssertionError("the line-by-line reader was used")


def test_blank_and_comment_lines_found_across_scan_blocks(tmp_path, monkeypatch):
    # Blank and comment lines among the data are skipped by the C reader by their line
    # numbers, also when a block edge cuts them (or the blanks before a '#'); the rows are
    # numbered around them as the line-by-line reader numbers them.
    path = good_segment(tmp_path / "s.csv")
    regular = read_segment_csv(path)
    _rewrite(path, lambda ls: ls.insert(ROW, "   # note, with, commas") or ls.insert(ROW + 9, "  "))
    _rewrite(path, lambda ls: ls.insert(ROW + 9, "") or ls.append("# end of record"))
    with monkeypatch.context() as m:
        m.setattr(text_table, "_data_layout", lambda *args: None)
        expected = read_segment_csv(path)  # the line-by-line reader
    np.testing.assert_array_equal(expected.stress_MPa, regular.stress_MPa)
    assert expected.rows[ROW - FIRST_DATA_LINE + 1] == ROW + 2  # the row after the note
    assert expected.rows[-1] == regular.rows[-1] + 3
    body = [ROW + 1, ROW + 10, ROW + 11, len(path.read_text().splitlines())]  # editor lines
    monkeypatch.setattr(text_table, "_slow_cells", _line_by_line_refused)
    for scan_bytes in (1, 2, 3, 5, 64, 1 << 22):
        monkeypatch.setattr(text_table, "_SCAN_BYTES", scan_bytes)
        layout = text_table._data_layout(path, text_table._read_head(path), 4, ",")
        assert layout.skipped == [line - FIRST_DATA_LINE for line in body], scan_bytes
        _same_segment(read_segment_csv(path), expected)


def test_many_blank_lines_go_to_the_line_by_line_reader(tmp_path, monkeypatch):
    path = good_segment(tmp_path / "s.csv")
    _rewrite(path, lambda ls: ls.insert(ROW, "") or ls.insert(ROW, ""))
    expected = read_segment_csv(path)  # the C reader, skipping the two lines
    monkeypatch.setattr(text_table, "_MAX_SKIPPED_LINES", 1)
    assert text_table._data_layout(path, text_table._read_head(path), 4, ",") is None
    _same_segment(read_segment_csv(path), expected)
