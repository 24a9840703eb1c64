"""Tests of the synthetic-specimen generator against independent computations.

The independent route reads the truth YAML directly and integrates over log10 tau with
adaptive scipy quadrature (scipy.integrate.quad / quad_vec), never the generator's own
trapezoidal grid.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers.specimens import truth_variant
from scipy import integrate, optimize
from scipy.stats import norm

from smpvisco.core.errors import InputError
from smpvisco.synthetic import truth_file, truth_response, virtual

ROOT = Path(__file__).resolve().parents[1]
TRUTH = {
    "virtual_nafion": ROOT / "data" / "reference" / "virtual_nafion.yaml",
    "virtual_wlf": ROOT / "data" / "reference" / "virtual_wlf.yaml",
    "virtual_acrylate": ROOT / "data" / "reference" / "virtual_acrylate.yaml",
    "virtual_nafion_paper_dma": ROOT / "data" / "reference" / "virtual_nafion_paper_dma.yaml",
}
RAW = {name: ROOT / "data" / "raw" / name for name in TRUTH}
OMEGA_1HZ = 2.0 * math.pi


# ----------------------------------------------------------------- independent route


class IndependentTruth:
    """The truth rebuilt straight from the YAML, integrated with scipy.integrate.quad."""

    def __init__(self, path):
        raw = yaml.safe_load(Path(path).read_text())
        self.raw = raw
        self.E_inf = raw["E_inf_MPa"]
        self.E_neq = raw["E_neq_total_MPa"]
        self.proc = [
            (p["center_log10_tau"], p["width_decades"], p["weight"]) for p in raw["processes"]
        ]
        self.lo = min(c - 15 * w for c, w, _ in self.proc)
        self.hi = max(c + 15 * w for c, w, _ in self.proc)
        sh = raw["shift"]
        if sh["kind"] == "polynomial":
            coeffs = sh["coefficients"]
            self.log10a = lambda T: sum(
                ck * T ** (len(coeffs) - 1 - k) for k, ck in enumerate(coeffs)
            )
        elif sh["kind"] == "arrhenius":  # T in K, R in J/(mol K)
            slope, Tr = sh["Ea"] / (8.314462618 * math.log(10.0)), sh["T_ref"] + 273.15
            self.log10a = lambda T: slope * (1.0 / (T + 273.15) - 1.0 / Tr)
        else:
            C1, C2, Tr = sh["C1"], sh["C2"], sh["T_ref"]
            self.log10a = lambda T: -C1 * (T - Tr) / (C2 + T - Tr)

    def h10(self, s):
        return self.E_neq * sum(w_k * norm.pdf(s, c, w) for c, w, w_k in self.proc)

    def _quad(self, f, breaks):
        pts = sorted({min(max(b, self.lo + 1e-3), self.hi - 1e-3) for b in breaks})
        pts += [c for c, _, _ in self.proc]
        val, _ = integrate.quad(
            f, self.lo, self.hi, points=sorted(pts), limit=400, epsabs=0.0, epsrel=1e-12
        )
        return val

    def E(self, t, T):
        la = self.log10a(T)
        return self.E_inf + self._quad(
            lambda s: self.h10(s) * math.exp(-t / 10.0 ** (s + la)), [math.log10(t) - la]
        )

    def dynamic(self, omega, T):
        la = self.log10a(T)
        centre = -math.log10(omega) - la

        def storage(s):
            x = omega * 10.0 ** (s + la)
            return self.h10(s) * x * x / (1.0 + x * x)

        def loss(s):
            x = omega * 10.0 ** (s + la)
            return self.h10(s) * x / (1.0 + x * x)

        return self.E_inf + self._quad(storage, [centre]), self._quad(loss, [centre])

    def tan_delta(self, omega, T):
        storage, loss = self.dynamic(omega, T)
        return loss / storage


@pytest.fixture(scope="module")
def nafion():
    return truth_file.load_truth(TRUTH["virtual_nafion"])


@pytest.fixture(scope="module")
def wlf():
    return truth_file.load_truth(TRUTH["virtual_wlf"])


@pytest.fixture(scope="module")
def nafion_ind():
    return IndependentTruth(TRUTH["virtual_nafion"])


def _spec(name):
    return truth_file.load_truth(TRUTH[name])


# ----------------------------------------------------------------- CSV reading (tests only)

_TO_S = {"s": 1.0, "min": 60.0}
_TO_MPA = {"Pa": 1e-6, "kPa": 1e-3, "MPa": 1.0, "GPa": 1e3}
_TO_FRACTION = {"%": 0.01, "-": 1.0}
_TO_C = {"degC": 0.0, "K": -273.15}


def read_csv(path):
    """(metadata, header names with units, data array) of a smpvisco CSV."""
    meta, header, rows = {}, None, []
    for line in Path(path).read_text().splitlines():
        if line.startswith("#"):
            key, _, value = line[1:].partition(":")
            meta[key.strip()] = value.strip()
        elif header is None:
            header = [h.strip() for h in line.split(",")]
        else:
            rows.append([float(x) for x in line.split(",")])
    return meta, header, np.array(rows)


def read_segment(path):
    meta, header, data = read_csv(path)
    units = [h.split("[")[1].rstrip("]") for h in header]
    assert [h.split(" [")[0] for h in header] == ["time", "temperature", "strain", "stress"]
    cols = {
        "time": data[:, 0] * _TO_S[units[0]],
        "temperature": data[:, 1] + _TO_C[units[1]],
        "strain": data[:, 2] * _TO_FRACTION[units[2]],
        "stress": data[:, 3] * _TO_MPA[units[3]],
    }
    return meta, units, cols


def sha256_tree(folder):
    folder = Path(folder)
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


# ----------------------------------------------------------------- committed data


@pytest.mark.parametrize("name", sorted(TRUTH))
def test_committed_data_is_what_the_generator_writes(name, tmp_path):
    # Any edit of a committed CSV (or a stray extra file) changes this comparison.
    virtual.generate(TRUTH[name], tmp_path / name)
    committed = sha256_tree(RAW[name])
    assert committed, f"no committed data under {RAW[name]}"
    assert sha256_tree(tmp_path / name) == committed


def test_file_layout_and_headers(nafion, wlf):
    for spec in (nafion, wlf):
        p = spec.protocol
        files = sorted((RAW[spec.name] / "relaxation").glob("*.csv"))
        assert len(files) == len(p.temperatures)
        for i, (path, T) in enumerate(zip(files, p.temperatures, strict=True), start=1):
            assert path.name == f"segment_{i:02d}_{T:g}C.csv"
            assert path.read_text().splitlines()[0] == "# format: smpvisco-dma-segment/1"
            meta, units, cols = read_segment(path)
            assert units == [p.units[k] for k in ("time", "temperature", "strain", "stress")]
            assert meta["specimen"] == spec.name
            assert int(meta["segment"]) == i
            assert float(meta["temperature_setpoint [degC]"]) == T
            assert float(meta["strain_step [%]"]) == pytest.approx(100 * p.strain_step)
            assert float(meta["rise_time [s]"]) == p.rise_time
            assert "NOT measured" in meta["source"] and str(spec.seed) in meta["source"]
            # Time origin at the start of the rise, instrument sampling, exact ramp strain;
            # 1e-9 relative: the 10-digit time and 7-digit strain formatting.
            t = cols["time"]
            assert t[0] == pytest.approx(p.sampling[0][0], rel=1e-9)
            assert t[-1] == pytest.approx(p.record_length, rel=1e-9)
            expected_strain = p.strain_step * np.minimum(t / p.rise_time, 1.0)
            np.testing.assert_allclose(cols["strain"], expected_strain, rtol=1e-6)
    # The Nafion protocol of the spec: 26 segments 190 -> 40 degC, 0.2 s to 10 s, 2 s to 1200 s.
    _, _, cols = read_segment(RAW["virtual_nafion"] / "relaxation" / "segment_01_190C.csv")
    dt = np.diff(cols["time"])
    assert len(cols["time"]) == 50 + 595
    np.testing.assert_allclose(dt[:49], 0.2, rtol=1e-6)
    np.testing.assert_allclose(dt[50:], 2.0, rtol=1e-6)
    assert nafion.protocol.temperatures == tuple(float(T) for T in range(190, 39, -6))


def test_temperature_sweep_file(nafion):
    meta, header, data = read_csv(RAW["virtual_nafion"] / "temperature_sweep.csv")
    assert meta["format"] == "smpvisco-dma-sweep/1"
    assert float(meta["frequency [Hz]"]) == 1.0
    assert float(meta["strain_amplitude [%]"]) == 0.4
    assert header == [
        "temperature [degC]",
        "storage_modulus [MPa]",
        "loss_modulus [MPa]",
        "tan_delta [-]",
    ]
    # 20 -> 180 degC at 1 degC/min sampled every 30 s: 321 rows 0.5 degC apart; read-out
    # noise (sd 0.05) keeps every reading within 0.5 degC of its nominal temperature.
    nominal = 20.0 + 0.5 * np.arange(321)
    assert data.shape == (321, 4)
    assert np.max(np.abs(data[:, 0] - nominal)) < 0.5
    # tan delta is the ratio of the written moduli (7 significant digits each).
    np.testing.assert_allclose(data[:, 3], data[:, 2] / data[:, 1], rtol=2e-6)


# ----------------------------------------------------------------- features of the truth


def test_reported_features_of_the_nafion_truth(nafion, nafion_ind):
    # The spec quotes E(1200 s, 190 degC) ~ 0.262 and E(1 s, 40 degC) ~ 665 MPa: allow half a
    # unit in the last quoted digit, computed by the independent quadrature.
    E_end_hot = nafion_ind.E(1200.0, 190.0)
    E_1s_cold = nafion_ind.E(1.0, 40.0)
    assert abs(E_end_hot - 0.262) < 0.0005
    assert abs(E_1s_cold - 665.0) < 0.5
    # kappa from the paper's rule with these two values: ~739 MPa (spec), i.e. within 0.5.
    kappa_rule = (E_1s_cold - E_end_hot) / (3 * (1 - 2 * 0.35))
    assert abs(kappa_rule - 739.0) < 0.5
    # The generator's own quadrature agrees with quad to 1e-9 (quad's epsrel is 1e-12, the
    # trapezoid error ~1e-30: the bound is rounding in the sums).
    assert truth_response.relaxation_modulus(nafion, 1200.0, 190.0) == pytest.approx(
        E_end_hot, 1e-9
    )
    assert truth_response.relaxation_modulus(nafion, 1.0, 40.0) == pytest.approx(E_1s_cold, 1e-9)
    assert nafion.kappa == pytest.approx(744.4, abs=1e-9)
    assert nafion.shift.log10a(160.0) == pytest.approx(-0.09184, abs=1e-12)


def test_tan_delta_peak_and_valley_at_1hz(nafion, nafion_ind):
    def extremum(sign, lo, hi):
        res = optimize.minimize_scalar(
            lambda T: sign * nafion_ind.tan_delta(OMEGA_1HZ, T),
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 0.01},
        )
        return res.x

    T_peak = extremum(-1.0, 95.0, 120.0)
    T_valley = extremum(+1.0, 115.0, 140.0)
    # The spec says "near 108" and "near 128": integers, so within 1 degC.
    assert abs(T_peak - 108.0) < 1.0
    assert abs(T_valley - 128.0) < 1.0
    # The same extrema from the generator's vectorised dynamic_moduli on a 0.01 degC grid.
    T = np.arange(95.0, 140.0, 0.01)
    storage, loss = truth_response.dynamic_moduli(nafion, OMEGA_1HZ, T)
    td = loss / storage
    assert T[np.argmax(td[T < 120])] == pytest.approx(T_peak, abs=0.02)
    assert T[T > 115][np.argmin(td[T > 115])] == pytest.approx(T_valley, abs=0.02)


@pytest.mark.parametrize("name", sorted(TRUTH))
def test_moduli_against_independent_quadrature(name):
    spec, ind = _spec(name), IndependentTruth(TRUTH[name])
    p = spec.protocol
    for T in (p.temperatures[0], p.temperatures[len(p.temperatures) // 2], p.temperatures[-1]):
        for t in (0.2, 3.0, 77.0, p.record_length):
            # 1e-9: quad's epsrel 1e-12 plus summation rounding over ~1500 nodes.
            assert truth_response.relaxation_modulus(spec, t, T) == pytest.approx(ind.E(t, T), 1e-9)
    for T in (spec.sweep.T_start, 0.5 * (spec.sweep.T_start + spec.sweep.T_end), spec.sweep.T_end):
        storage, loss = truth_response.dynamic_moduli(spec, OMEGA_1HZ, T)
        ref_storage, ref_loss = ind.dynamic(OMEGA_1HZ, T)
        assert storage == pytest.approx(ref_storage, 1e-9)
        # E'' can be ~1e-5 of E' deep in the glass: compare on the scale of E'.
        assert abs(loss - ref_loss) < 1e-9 * ref_storage


def test_spectrum_normalisation_and_cumulative(nafion, nafion_ind):
    # h per ln tau integrates over ln tau to E_neq_total; H(tau) = E_inf + integral above.
    total, _ = integrate.quad(
        lambda ln_tau: float(truth_response.spectrum_per_ln_tau(nafion, math.exp(ln_tau))),
        nafion_ind.lo * math.log(10),
        nafion_ind.hi * math.log(10),
        points=[-12 * math.log(10), -2 * math.log(10)],
        limit=200,
        epsrel=1e-12,
    )
    assert total == pytest.approx(nafion.E_neq_total, rel=1e-10)
    for log10_tau in (-25.0, -12.0, -5.0, 0.0, 6.0):
        above, _ = integrate.quad(nafion_ind.h10, log10_tau, nafion_ind.hi, epsrel=1e-12)
        H = truth_response.cumulative_spectrum(nafion, 10.0**log10_tau)
        assert H == pytest.approx(nafion.E_inf + above, rel=1e-10)
    assert truth_response.cumulative_spectrum(nafion, 1e60) == pytest.approx(
        nafion.E_inf, rel=1e-12
    )
    assert truth_response.cumulative_spectrum(nafion, 1e-80) == pytest.approx(
        nafion.E_glassy, 1e-12
    )


# ----------------------------------------------------------------- numerics of the generator


@pytest.mark.parametrize("name", sorted(TRUTH))
def test_quadrature_grid_converged(name):
    # Halving the trapezoidal step must change nothing the CSVs can show (7 significant
    # digits, 5e-8): demand 1e-12, the geometric convergence of the rule.  Absolute floor:
    # the grid ends 10 sigma out, so values below ~Phi(-10) E_neq ~ 1e-20 MPa (E'' deep in
    # the glass) are not resolved relatively; 1e-18 E_glassy is still far below any noise.
    spec = _spec(name)
    floor = 1e-18 * spec.E_glassy
    p = spec.protocol
    t = truth_file.segment_times(p)
    fine = truth_response.QUAD_STEP_DECADES / 2
    for T in p.temperatures[::4]:
        coarse_s = truth_response.ramp_stress(spec, t, T, p.strain_step, p.rise_time)
        fine_s = truth_response.ramp_stress(spec, t, T, p.strain_step, p.rise_time, step=fine)
        np.testing.assert_allclose(coarse_s, fine_s, rtol=1e-12)
        np.testing.assert_allclose(
            truth_response.relaxation_modulus(spec, t, T),
            truth_response.relaxation_modulus(spec, t, T, step=fine),
            rtol=1e-12,
        )
    T = truth_file.sweep_temperatures(spec.sweep)
    for coarse, fine_m in zip(
        truth_response.dynamic_moduli(spec, OMEGA_1HZ, T),
        truth_response.dynamic_moduli(spec, OMEGA_1HZ, T, step=fine),
        strict=True,
    ):
        np.testing.assert_allclose(coarse, fine_m, rtol=1e-12, atol=floor)


@pytest.mark.parametrize(("name", "T"), [("virtual_nafion", 100.0), ("virtual_wlf", 100.0)])
def test_ramp_stress_against_brute_force_convolution(name, T):
    # Segments where relaxation times of order the rise time carry much of the spectrum, so
    # stress != E(t) * strain during and just after the rise.
    spec = _spec(name)
    p = spec.protocol
    t = np.concatenate([truth_file.segment_times(p)[:12], [5.0, 11.0, 100.0, p.record_length]])
    start = np.maximum(t - p.rise_time, 0.0)
    width = t - start
    rate = p.strain_step / p.rise_time

    # sigma(t) = int_0^min(t, t_r) E(t - u) rate du = rate * width * int_0^1 E(start + width x) dx
    def integrand(x):
        return truth_response.relaxation_modulus(spec, start + width * x, T)

    mean_E, _ = integrate.quad_vec(integrand, 0.0, 1.0, epsrel=1e-11, epsabs=0.0, limit=2000)
    brute = rate * width * mean_E
    exact = truth_response.ramp_stress(spec, t, T, p.strain_step, p.rise_time)
    # 1e-8: quad_vec's requested 1e-11 with margin for its error estimate.
    np.testing.assert_allclose(exact, brute, rtol=1e-8)
    # The rise is visible: at the end of the rise the stress is well above E(t_r) * strain.
    i = np.argmin(np.abs(t - p.rise_time))
    E_end_rise = truth_response.relaxation_modulus(spec, p.rise_time, T)
    assert exact[i] > 1.05 * E_end_rise * p.strain_step


@pytest.mark.parametrize("name", sorted(TRUTH))
def test_noise_statistics(name):
    spec = _spec(name)
    nz, area = spec.noise, spec.protocol.cross_section
    truth = virtual.noise_free_segments(spec)
    files = sorted((RAW[name] / "relaxation").glob("*.csv"))
    T_res, stress_res, stress_true = [], [], []
    for seg, path in zip(truth, files, strict=True):
        _, _, cols = read_segment(path)
        T_res.append(cols["temperature"] - seg["temperature"])
        stress_res.append(cols["stress"] - seg["stress"])
        stress_true.append(seg["stress"])
    T_res, stress_res, stress_true = map(np.concatenate, (T_res, stress_res, stress_true))

    def check_unit_normal(z):
        # sd of a sample sd is sd/sqrt(2(n-1)), of a mean sd/sqrt(n): 5 of each.
        m = z.size
        assert abs(np.std(z, ddof=1) - 1.0) < 5 / math.sqrt(2 * (m - 1))
        assert abs(np.mean(z)) < 5 / math.sqrt(m)

    check_unit_normal(T_res / nz.temperature_sd)
    var_force = (nz.force_sd / area) ** 2  # N / mm^2 = MPa
    var_rel = (nz.stress_relative_sd * stress_true) ** 2
    check_unit_normal(stress_res / np.sqrt(var_force + var_rel))
    # Each component alone where it dominates (>= 90 % of the variance).
    rel_dominant = var_rel > 9 * var_force
    force_dominant = var_force > 9 * var_rel
    assert rel_dominant.sum() > 1000
    check_unit_normal(stress_res[rel_dominant] / np.sqrt(var_force + var_rel[rel_dominant]))
    # Only the Nafion data reach stresses where the force resolution dominates (its hot,
    # late samples); the stiffer virtual WLF rubber never does.
    if name == "virtual_nafion":
        assert force_dominant.sum() > 200
        check_unit_normal(stress_res[force_dominant] / np.sqrt(var_force + var_rel[force_dominant]))

    # Sweep: multiplicative noise on E' and E'', read-out noise on T.
    _, _, data = read_csv(RAW[name] / "temperature_sweep.csv")
    sweep = virtual.noise_free_sweep(spec)
    check_unit_normal((data[:, 0] - sweep["temperature"]) / nz.sweep_temperature_sd)
    check_unit_normal((data[:, 1] / sweep["storage"] - 1) / nz.sweep_modulus_relative_sd)
    check_unit_normal((data[:, 2] / sweep["loss"] - 1) / nz.sweep_modulus_relative_sd)


# ----------------------------------------------------------------- dense Prony card


def _prony_modulus(card, t, log10a=0.0):
    tau = np.asarray(card["tau"]) * 10.0**log10a
    return card["E_eq"] + np.exp(-np.asarray(t)[:, None] / tau) @ np.asarray(card["E"])


@pytest.mark.parametrize("name", sorted(TRUTH))
def test_dense_prony_reproduces_the_truth(name):
    spec = _spec(name)
    card = truth_response.dense_prony(spec)
    tau, E = np.asarray(card["tau"]), np.asarray(card["E"])
    assert len(tau) == 240 and np.all(np.diff(tau) < 0) and np.all(E > 0)
    assert E.sum() == pytest.approx(spec.E_neq_total, rel=1e-12)
    np.testing.assert_allclose(card["G"], E / (2 * (1 + spec.nu_g)), rtol=1e-14)
    assert card["G_eq"] == pytest.approx(spec.E_inf / (2 * (1 + spec.nu_r)))
    assert card["E_eq"] == spec.E_inf and card["T_ref"] == spec.T_ref
    assert card["kappa"] == pytest.approx(spec.E_neq_total / (3 * (1 - 2 * spec.nu_g)))
    assert card["shift"] == spec.shift.to_dict()
    # The tau range leaves 1e-6 of the spectral mass beyond each end.
    ind = IndependentTruth(TRUTH[name])
    below, _ = integrate.quad(ind.h10, ind.lo, math.log10(tau[-1]), epsrel=1e-10)
    above, _ = integrate.quad(ind.h10, math.log10(tau[0]), ind.hi, epsrel=1e-10)
    assert below / spec.E_neq_total == pytest.approx(1e-6, rel=1e-4)
    assert above / spec.E_neq_total == pytest.approx(1e-6, rel=1e-4)
    # Over the whole master curve at T_ref (first sample at the coldest to the last sample at
    # the hottest segment, one decade margin each side): < 0.5 % (spec).
    p = spec.protocol
    T = np.array(p.temperatures)
    lo = math.log10(p.sampling[0][0]) - spec.shift.log10a(T).max() - 1
    hi = math.log10(p.record_length) - spec.shift.log10a(T).min() + 1
    t = np.logspace(lo, hi, 400)
    err = _prony_modulus(card, t) / truth_response.relaxation_modulus(spec, t) - 1
    assert np.max(np.abs(err)) < 5e-3
    # Through the shift (the card carries it): E' at 1 Hz along the sweep, also < 0.5 %.
    Ts = truth_file.sweep_temperatures(spec.sweep)
    x = OMEGA_1HZ * tau[None, :] * 10.0 ** spec.shift.log10a(Ts)[:, None]
    storage_card = card["E_eq"] + (x**2 / (1 + x**2)) @ E
    storage, _ = truth_response.dynamic_moduli(spec, OMEGA_1HZ, Ts)
    assert np.max(np.abs(storage_card / storage - 1)) < 5e-3


# ----------------------------------------------------------------- truth-file validation


def test_bad_truth_files_are_rejected(tmp_path):
    def weights(raw):
        raw["processes"][0]["weight"] = 0.9

    def singular(raw):
        raw["protocol"]["relaxation"]["temperatures"].append(-10.0)

    def unit(raw):
        raw["protocol"]["relaxation"]["units"]["stress"] = "psi"

    def sampling(raw):
        raw["protocol"]["relaxation"]["sampling"][-1]["until_s"] = 600.0

    for edit, message in [
        (weights, "sum to"),
        (singular, "singularity"),
        (unit, "psi"),
        (sampling, "record_length_s"),
    ]:
        path = truth_variant(TRUTH["virtual_wlf"], tmp_path, edit)
        with pytest.raises(InputError, match=message) as info:
            truth_file.load_truth(path)
        assert str(path) in str(info.value)


def test_truth_errors_name_file_and_key_path(tmp_path):
    def missing(raw):
        del raw["noise"]["force_sd_N"]

    def negative(raw):
        raw["processes"][1]["width_decades"] = -1.0

    def shift_kind(raw):
        raw["shift"]["kind"] = "vogel_fulcher"

    for edit, where, words in [
        (missing, "noise.force_sd_N", "noise model needs this key"),
        (negative, "processes[1].width_decades", "must be > 0"),
        (shift_kind, "shift.kind", "unknown shift function kind 'vogel_fulcher'"),
    ]:
        path = truth_variant(TRUTH["virtual_wlf"], tmp_path, edit)
        with pytest.raises(InputError) as info:
            truth_file.load_truth(path)
        assert str(info.value).startswith(f"{path}:{where}: {words}")


def test_truth_schema_units_are_the_generator_units():
    from smpvisco.core.schema import load

    units = load("truth")["properties"]["protocol"]["properties"]["relaxation"]["properties"]
    units = {k: set(v["enum"]) for k, v in units["units"]["properties"].items()}
    assert units == {
        "time": set(virtual.TIME_FROM_S),
        "temperature": set(virtual.TEMPERATURE_OFFSET_FROM_C),
        "strain": set(virtual.STRAIN_FROM_FRACTION),
        "stress": set(virtual.STRESS_FROM_MPA),
    }
