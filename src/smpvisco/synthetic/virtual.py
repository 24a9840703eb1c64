"""Synthetic "virtual specimen" generator: instrument-like raw DMA files of a known truth.

The generator reads a truth file (:func:`smpvisco.synthetic.truth_file.load_truth`) and writes
raw CSVs as an instrument would (``data/raw/<specimen>/``): :func:`generate` the
stress-relaxation segments and the temperature sweep, :func:`generate_frequency_sweeps`
isothermal frequency sweeps, :func:`generate_master_curve` a master curve with its shift
factors. The material's response is computed by :mod:`smpvisco.synthetic.truth_response`.
No analysis module may import this module; tests and the report's truth tables do.

Command line: ``python -m smpvisco.synthetic.virtual TRUTH_YAML OUT_DIR``.

Notes
-----
Noise (seeded; all draws from ``numpy.random.default_rng(seed)`` in this fixed order):
for each segment in protocol order, ``standard_normal(n)`` three times, for the
temperature read-out, the multiplicative stress noise and the force noise; then for the
sweep, ``standard_normal(m)`` three times for temperature, E' and E''. Measured stress
``sigma (1 + s_rel z1) + (F_sd / A) z2``, measured temperature ``T_set + T_sd z0``.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from smpvisco.core.io import atomic_write_text
from smpvisco.synthetic.truth_file import (
    VirtualSpecimen,
    load_truth,
    segment_times,
    sweep_temperatures,
)
from smpvisco.synthetic.truth_response import dynamic_moduli, ramp_stress, relaxation_modulus

SEGMENT_FORMAT = "smpvisco-dma-segment/1"


SWEEP_FORMAT = "smpvisco-dma-sweep/1"


# Conversions from the package's internal units to the units a CSV may be written in.
TIME_FROM_S = {"s": 1.0, "min": 1.0 / 60.0}


STRESS_FROM_MPA = {"Pa": 1e6, "kPa": 1e3, "MPa": 1.0, "GPa": 1e-3}


STRAIN_FROM_FRACTION = {"%": 100.0, "-": 1.0}


TEMPERATURE_OFFSET_FROM_C = {"degC": 0.0, "K": 273.15}


def noise_free_segments(spec: VirtualSpecimen) -> list[dict]:
    """Per segment: set point, times, strain and exact stress (internal units)."""
    p = spec.protocol
    t = segment_times(p)
    strain = p.strain_step * np.minimum(t / p.rise_time, 1.0)
    return [
        {
            "segment": i + 1,
            "temperature": T,
            "time": t,
            "strain": strain,
            "stress": ramp_stress(spec, t, T, p.strain_step, p.rise_time),
        }
        for i, T in enumerate(p.temperatures)
    ]


def noise_free_sweep(spec: VirtualSpecimen) -> dict:
    T = sweep_temperatures(spec.sweep)
    storage, loss = dynamic_moduli(spec, 2.0 * math.pi * spec.sweep.frequency, T)
    return {"temperature": T, "storage": storage, "loss": loss}


def _fmt(x: float) -> str:
    return f"{x:g}"


def _source_line(spec):
    return f"# source: synthetic, smpvisco.synthetic.virtual seed {spec.seed} (NOT measured data)\n"


def _segment_text(spec, seg, T_read, stress_meas) -> str:
    p, u = spec.protocol, spec.protocol.units
    header = (
        f"# format: {SEGMENT_FORMAT}\n"
        f"# specimen: {spec.name}\n"
        f"# segment: {seg['segment']}\n"
        f"# temperature_setpoint [degC]: {_fmt(seg['temperature'])}\n"
        f"# strain_step [%]: {_fmt(100.0 * p.strain_step)}\n"
        f"# rise_time [s]: {_fmt(p.rise_time)}\n"
        f"# record_length [s]: {_fmt(p.record_length)}\n"
        f"# cross_section [mm^2]: {_fmt(p.cross_section)}\n"
        + _source_line(spec)
        + f"time [{u['time']}],temperature [{u['temperature']}],"
        f"strain [{u['strain']}],stress [{u['stress']}]\n"
    )
    columns = (
        seg["time"] * TIME_FROM_S[u["time"]],
        T_read + TEMPERATURE_OFFSET_FROM_C[u["temperature"]],
        seg["strain"] * STRAIN_FROM_FRACTION[u["strain"]],
        stress_meas * STRESS_FROM_MPA[u["stress"]],
    )
    rows = [f"{a:.10g},{b:.3f},{c:.7g},{d:.7g}\n" for a, b, c, d in zip(*columns, strict=True)]
    return header + "".join(rows)


def _sweep_text(spec, T_read, storage, loss) -> str:
    sw = spec.sweep
    header = (
        f"# format: {SWEEP_FORMAT}\n"
        f"# specimen: {spec.name}\n"
        f"# frequency [Hz]: {_fmt(sw.frequency)}\n"
        f"# strain_amplitude [%]: {_fmt(100.0 * sw.strain_amplitude)}\n"
        f"# heating_rate [degC/min]: {_fmt(sw.heating_rate)}\n"
        + _source_line(spec)
        + "temperature [degC],storage_modulus [MPa],loss_modulus [MPa],tan_delta [-]\n"
    )
    rows = [
        f"{T:.3f},{e1:.7g},{e2:.7g},{e2 / e1:.7g}\n"
        for T, e1, e2 in zip(T_read, storage, loss, strict=True)
    ]
    return header + "".join(rows)


def segment_filename(segment: int, T: float) -> str:
    return f"segment_{segment:02d}_{_fmt(T)}C.csv"


def generate(truth_yaml, out_dir, seed: int | None = None) -> list[Path]:
    """Write ``relaxation/segment_XX_<T>C.csv`` and ``temperature_sweep.csv`` under out_dir.

    ``truth_yaml`` is a truth file or a :class:`VirtualSpecimen` (a truth drawn by
    :func:`perturbed_truth`). ``seed`` replaces the truth's seed: another noise realisation
    of the same truth (the coverage study draws many).
    """
    spec = truth_yaml if isinstance(truth_yaml, VirtualSpecimen) else load_truth(truth_yaml)
    out_dir = Path(out_dir)
    if seed is not None:
        spec = replace(spec, seed=int(seed))
    rng = np.random.default_rng(spec.seed)
    nz = spec.noise
    force_stress_sd = nz.force_sd / spec.protocol.cross_section  # N/mm^2 = MPa
    written = []
    for seg in noise_free_segments(spec):
        n = seg["time"].size
        z_temperature = rng.standard_normal(n)
        z_relative = rng.standard_normal(n)
        z_force = rng.standard_normal(n)
        T_read = seg["temperature"] + nz.temperature_sd * z_temperature
        stress = seg["stress"] * (1.0 + nz.stress_relative_sd * z_relative)
        stress = stress + force_stress_sd * z_force
        path = out_dir / "relaxation" / segment_filename(seg["segment"], seg["temperature"])
        atomic_write_text(path, _segment_text(spec, seg, T_read, stress))
        written.append(path)

    sweep = noise_free_sweep(spec)
    m = sweep["temperature"].size
    z_temperature = rng.standard_normal(m)
    z_storage = rng.standard_normal(m)
    z_loss = rng.standard_normal(m)
    T_read = sweep["temperature"] + nz.sweep_temperature_sd * z_temperature
    storage = sweep["storage"] * (1.0 + nz.sweep_modulus_relative_sd * z_storage)
    loss = sweep["loss"] * (1.0 + nz.sweep_modulus_relative_sd * z_loss)
    path = out_dir / "temperature_sweep.csv"
    atomic_write_text(path, _sweep_text(spec, T_read, storage, loss))
    written.append(path)
    return written


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m smpvisco.synthetic.virtual",
        description="Write the synthetic DMA raw data of a virtual specimen.",
    )
    parser.add_argument("truth_yaml", help="e.g. data/reference/virtual_nafion.yaml")
    parser.add_argument("out_dir", help="e.g. data/raw/virtual_nafion")
    args = parser.parse_args(argv)
    for path in generate(args.truth_yaml, args.out_dir):
        print(path)


if __name__ == "__main__":
    main()


FREQUENCY_SWEEP_HZ = tuple(float(f) for f in np.round(10.0 ** np.linspace(-1.0, 2.0, 16), 6))


def sweep_filename(segment: int, T: float) -> str:
    return f"sweep_{segment:02d}_{_fmt(T)}C.csv"


def _frequency_sweep_text(spec, segment, T_set, *, frequency, T_read, storage, loss) -> str:
    header = (
        "# format: smpvisco-dma-frequency-sweep/1\n"
        f"# specimen: {spec.name}\n"
        f"# segment: {segment}\n"
        f"# temperature_setpoint [degC]: {_fmt(T_set)}\n"
        f"# strain_amplitude [%]: {_fmt(100.0 * spec.sweep.strain_amplitude)}\n"
        + _source_line(spec)
        + "frequency [Hz],temperature [degC],storage_modulus [MPa],loss_modulus [MPa],"
        "tan_delta [-]\n"
    )
    rows = [
        f"{f:.6g},{T:.3f},{e1:.7g},{e2:.7g},{e2 / e1:.7g}\n"
        for f, T, e1, e2 in zip(frequency, T_read, storage, loss, strict=True)
    ]
    return header + "".join(rows)


def generate_frequency_sweeps(
    truth_yaml, out_dir, *, frequencies_hz=FREQUENCY_SWEEP_HZ, temperatures=None
) -> list[Path]:
    """Write isothermal frequency sweeps ``sweep_XX_<T>C.csv`` of a virtual specimen.

    E', E'' are the exact dynamic moduli (:func:`dynamic_moduli`) at each set point (default:
    the relaxation protocol's temperatures) and frequency (default 0.1-100 Hz, 5 per decade,
    as instruments programme a sweep), with the truth's sweep noise: multiplicative
    ``sweep_modulus_relative_sd`` on E' and E'' independently and ``sweep_temperature_sd_C``
    on the temperature read-out. The draws come from ``default_rng([seed, 1])`` (a stream
    apart from the relaxation segments'), per sweep in order: temperature, E', E''.

    Parameters
    ----------
    truth_yaml : str or Path
        The specimen's truth file.
    out_dir : str or Path
        Folder for the sweep files.
    frequencies_hz : sequence of float
        Frequencies of each sweep (Hz).
    temperatures : sequence of float, optional
        Set points (degC).

    Returns
    -------
    list of Path
        The files written.
    """
    spec = load_truth(truth_yaml)
    temperatures = spec.protocol.temperatures if temperatures is None else temperatures
    frequency = np.asarray(frequencies_hz, dtype=float)
    rng = np.random.default_rng([spec.seed, 1])
    nz = spec.noise
    written = []
    for k, T in enumerate(temperatures, 1):
        storage, loss = dynamic_moduli(spec, 2.0 * math.pi * frequency, float(T))
        T_read = T + nz.sweep_temperature_sd * rng.standard_normal(frequency.size)
        storage = storage * (
            1.0 + nz.sweep_modulus_relative_sd * rng.standard_normal(frequency.size)
        )
        loss = loss * (1.0 + nz.sweep_modulus_relative_sd * rng.standard_normal(frequency.size))
        path = Path(out_dir) / sweep_filename(k, float(T))
        text = _frequency_sweep_text(
            spec, k, float(T), frequency=frequency, T_read=T_read, storage=storage, loss=loss
        )
        atomic_write_text(path, text)
        written.append(path)
    return written


def generate_master_curve(
    truth_yaml, out_dir, *, log10_t_range=(-7.0, 8.0), points_per_decade=10, T_ref=None
) -> list[Path]:
    """Write ``master_curve.csv`` (E(t) at T_ref) and ``shift_factors.csv`` of a specimen.

    What other software exports after shifting: the relaxation modulus at T_ref on a log
    grid of reduced time, in the protocol's time and stress units ("Time (min)",
    "E(t) (Pa)"), with the segments' multiplicative stress noise; and the shift factors
    log10 a(T) - log10 a(T_ref) at the relaxation set points, with noise of 0.01 decade
    (standard deviation written beside each). Draws from ``default_rng([seed, 2])``: the
    moduli, then the shift factors.

    Parameters
    ----------
    truth_yaml : str or Path
        The specimen's truth file.
    out_dir : str or Path
        Folder for the two files.
    log10_t_range : (float, float)
        Reduced-time span (s, log10).
    points_per_decade : int
        Grid density.
    T_ref : float, optional
        Reference temperature (default the truth's).

    Returns
    -------
    list of Path
        A thermorheologically complex truth (a shift law per process) has neither:
        ``ValueError``.
    """
    spec = load_truth(truth_yaml)
    if not spec.thermorheologically_simple:
        raise ValueError(
            f"generate_master_curve: {spec.name} is thermorheologically complex (a shift law "
            "per process): it has no master curve and no shift factors to write"
        )
    T_ref = spec.T_ref if T_ref is None else float(T_ref)
    rng = np.random.default_rng([spec.seed, 2])
    lo, hi = log10_t_range
    log10_t = np.linspace(lo, hi, int(round((hi - lo) * points_per_decade)) + 1)
    E = relaxation_modulus(spec, 10.0**log10_t, T_ref)
    E = E * (1.0 + spec.noise.stress_relative_sd * rng.standard_normal(E.size))
    u = spec.protocol.units
    T = np.asarray(spec.protocol.temperatures, dtype=float)
    log10a = spec.shift.log10a(T) - spec.shift.log10a(T_ref)
    std = np.full(T.size, 0.01)
    log10a_noisy = log10a + std * rng.standard_normal(T.size)
    head = f"# specimen: {spec.name}\n# T_ref [degC]: {_fmt(T_ref)}\n" + _source_line(spec)
    master = (
        head
        + f"Time ({u['time']}),E(t) ({u['stress']})\n"
        + "".join(
            f"{t * TIME_FROM_S[u['time']]:.8g},{e * STRESS_FROM_MPA[u['stress']]:.7g}\n"
            for t, e in zip(10.0**log10_t, E, strict=True)
        )
    )
    factors = (
        head
        + "temperature [degC],log10_aT,log10_aT_std\n"
        + "".join(f"{a:g},{b:.6f},{c:g}\n" for a, b, c in zip(T, log10a_noisy, std, strict=True))
    )
    out_dir = Path(out_dir)
    written = [out_dir / "master_curve.csv", out_dir / "shift_factors.csv"]
    atomic_write_text(written[0], master)
    atomic_write_text(written[1], factors)
    return written
