"""The truth file of a virtual specimen: its material, virtual instrument and noise.

:func:`load_truth` reads a schema-valid truth file (``data/reference/<specimen>.yaml``,
units MPa, s, degC; described in ``docs/virtual-specimens.md``) into a
:class:`VirtualSpecimen`. No analysis module reads a truth file; the generator
(:mod:`smpvisco.synthetic.virtual`), the truth comparison, tests and the report's
"recovered vs truth" tables do.

Notes
-----
The relaxation modulus at the reference temperature has a continuous spectrum (paper
eqs. 3-4)::

    E(t) = E_inf + integral h10(s) exp(-t / 10^s) ds,        s = log10 tau
    h10(s) = E_neq_total * sum_k w_k N(s; c_k, sigma_k)      (per decade of tau)

one :class:`LogNormalProcess` per term of the sum. At temperature T every relaxation time
becomes ``tau a(T)`` with ``log10 a(T)`` from the truth's ``ShiftFunction`` used exactly as
written (it need not vanish at T_ref).

A thermorheologically complex truth gives each process its own shift law instead (a
``shift`` entry per process and none for the specimen): the relaxation times of process p
become ``tau a_p(T)``, so that::

    E(t, T) = E_inf + sum_p integral h10_p(s) exp(-t / (10^s a_p(T))) ds

and no single a(T) superposes its isotherms. Such a truth has no ``VirtualSpecimen.shift``
(None): there is no true log10 a(T) to compare a recovered one with.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from smpvisco.core.errors import InputError
from smpvisco.core.schema import load_yaml
from smpvisco.identification.shift.function import ShiftFunction


@dataclass(frozen=True)
class LogNormalProcess:
    """One relaxation process: weight * E_neq_total * N(log10 tau; center, width).

    ``shift``: the process's own shift law in a thermorheologically complex truth, None
    where the specimen's shift moves every process.
    """

    name: str
    center_log10_tau: float
    width_decades: float
    weight: float
    shift: ShiftFunction | None = None


@dataclass(frozen=True)
class RelaxationProtocol:
    temperatures: tuple[float, ...]  # set points in test order, degC
    strain_step: float  # fraction
    rise_time: float  # s
    record_length: float  # s, time of the last sample (origin: start of the rise)
    sampling: tuple[tuple[float, float], ...]  # (interval s, until s), consecutive stages
    cross_section: float  # mm^2
    units: dict  # column units: time, temperature, strain, stress


@dataclass(frozen=True)
class SweepProtocol:
    T_start: float  # degC
    T_end: float  # degC
    heating_rate: float  # degC/min
    frequency: float  # Hz
    strain_amplitude: float  # fraction
    sample_interval: float  # s


@dataclass(frozen=True)
class InstrumentNoise:
    """The virtual instrument's noise (standard deviations of its read-outs); not the
    noise estimate of measured data (``smpvisco.identification.noise_model.NoiseModel``)."""

    force_sd: float  # N
    stress_relative_sd: float  # fraction of the stress
    temperature_sd: float  # degC, relaxation segments
    sweep_modulus_relative_sd: float  # fraction, on E' and E'' independently
    sweep_temperature_sd: float  # degC


@dataclass(frozen=True)
class VirtualSpecimen:
    """A truth: ``shift`` is None for a thermorheologically complex one (each process
    then carries its own, :attr:`thermorheologically_simple`)."""

    name: str
    shift: ShiftFunction | None
    T_ref: float
    E_inf: float
    E_neq_total: float
    processes: tuple[LogNormalProcess, ...]
    nu_r: float
    nu_g: float
    protocol: RelaxationProtocol
    sweep: SweepProtocol
    noise: InstrumentNoise
    seed: int

    @property
    def E_glassy(self) -> float:
        return self.E_inf + self.E_neq_total

    @property
    def kappa(self) -> float:
        return self.E_neq_total / (3.0 * (1.0 - 2.0 * self.nu_g))

    @property
    def thermorheologically_simple(self) -> bool:
        """One shift law for every process (the specimen's ``shift``)?"""
        return self.shift is not None

    def single_shift(self, needed_by: str, consequence: str) -> ShiftFunction:
        """The specimen's one shift law, for what needs it (``needed_by``); a ValueError
        naming the specimen and ``consequence`` for a thermorheologically complex truth."""
        if not self.thermorheologically_simple:
            raise ValueError(
                f"{needed_by}: {self.name} is thermorheologically complex (a shift law per "
                f"process); {consequence}"
            )
        return self.shift

    def shift_groups(self) -> list[tuple[ShiftFunction, tuple[LogNormalProcess, ...]]]:
        """The processes grouped by the shift law that moves them, in file order: one
        group (the specimen's law, every process) for a thermorheologically simple truth."""
        if self.thermorheologically_simple:
            return [(self.shift, self.processes)]
        groups: list[tuple[ShiftFunction, list[LogNormalProcess]]] = []
        for process in self.processes:
            for law, members in groups:
                if law.to_dict() == process.shift.to_dict():  # some laws compare by identity
                    members.append(process)
                    break
            else:
                groups.append((process.shift, [process]))
        return [(law, tuple(members)) for law, members in groups]


def _instrument(raw: dict, path) -> tuple[RelaxationProtocol, SweepProtocol, InstrumentNoise]:
    """The virtual instrument of a schema-valid truth file: protocols and noise."""
    rel, sw, nz = raw["protocol"]["relaxation"], raw["protocol"]["temperature_sweep"], raw["noise"]
    protocol = RelaxationProtocol(
        temperatures=tuple(float(T) for T in rel["temperatures"]),
        strain_step=rel["strain_step_percent"] / 100.0,
        rise_time=float(rel["rise_time_s"]),
        record_length=float(rel["record_length_s"]),
        sampling=tuple((float(s["interval_s"]), float(s["until_s"])) for s in rel["sampling"]),
        cross_section=float(rel["width_mm"] * rel["thickness_mm"]),
        units={k: str(rel["units"][k]) for k in ("time", "temperature", "strain", "stress")},
    )
    if abs(protocol.sampling[-1][1] - protocol.record_length) > 1e-9:
        raise InputError(
            path, "last sampling stage must end at record_length_s", "protocol.relaxation.sampling"
        )
    sweep = SweepProtocol(
        T_start=float(sw["T_start_C"]),
        T_end=float(sw["T_end_C"]),
        heating_rate=float(sw["heating_rate_C_per_min"]),
        frequency=float(sw["frequency_Hz"]),
        strain_amplitude=sw["strain_amplitude_percent"] / 100.0,
        sample_interval=float(sw["sample_interval_s"]),
    )
    noise = InstrumentNoise(
        force_sd=float(nz["force_sd_N"]),
        stress_relative_sd=float(nz["stress_relative_sd"]),
        temperature_sd=float(nz["temperature_sd_C"]),
        sweep_modulus_relative_sd=float(nz["sweep_modulus_relative_sd"]),
        sweep_temperature_sd=float(nz["sweep_temperature_sd_C"]),
    )
    return protocol, sweep, noise


def load_truth(path) -> VirtualSpecimen:
    """Read a truth YAML (see ``data/reference/virtual_nafion.yaml``) and validate it.

    Keys, types and ranges are checked against ``smpvisco/core/schemas/truth.schema.yaml``;
    here only what a schema cannot say: weights that add up to 1, a sampling that ends at
    the record length, a shift function finite at every temperature the instrument visits,
    and a shift law either for the specimen or for every process (module docstring).

    Parameters
    ----------
    path : str or Path
        The truth file.

    Returns
    -------
    VirtualSpecimen
        The specimen; an ``InputError`` names the file and key path of a bad entry.
    """
    path = Path(path)
    raw = load_yaml(path, "truth")
    shift, own = _shift_laws(raw, path)
    processes = tuple(
        LogNormalProcess(
            name=str(p.get("name", f"process_{i}")),
            center_log10_tau=float(p["center_log10_tau"]),
            width_decades=float(p["width_decades"]),
            weight=float(p["weight"]),
            shift=law,
        )
        for i, (p, law) in enumerate(zip(raw["processes"], own, strict=True))
    )
    total_weight = sum(p.weight for p in processes)
    # Weights are fractions of E_neq_total written with a few digits: demand they add up.
    if abs(total_weight - 1.0) > 1e-9:
        raise InputError(path, f"process weights sum to {total_weight!r}, not 1", "processes")

    protocol, sweep, noise = _instrument(raw, path)
    spec = VirtualSpecimen(
        name=str(raw["specimen"]),
        shift=shift,
        T_ref=float(raw["T_ref_C"]),
        E_inf=float(raw["E_inf_MPa"]),
        E_neq_total=float(raw["E_neq_total_MPa"]),
        processes=processes,
        nu_r=float(raw["nu_r"]),
        nu_g=float(raw["nu_g"]),
        protocol=protocol,
        sweep=sweep,
        noise=noise,
        seed=int(raw["seed"]),
    )
    # A WLF shift is singular below T_ref - C2: every temperature the virtual instrument
    # visits must lie above it (ShiftFunction raises there), for each law of the truth.
    visited = [*protocol.temperatures, sweep.T_start, sweep.T_end]
    for law, _ in spec.shift_groups():
        try:
            log10a = law.log10a(np.array(visited))
        except ValueError as exc:
            raise InputError(path, f"protocol temperatures: {exc}", where="protocol") from None
        if not np.all(np.isfinite(log10a)):
            raise InputError(path, "shift factor not finite at a protocol temperature", "protocol")
    return spec


def _shift_law(entry: dict, path, where: str) -> ShiftFunction:
    try:
        return ShiftFunction.from_dict(entry)
    except ValueError as exc:
        raise InputError(path, f"bad shift function: {exc}", where=where) from None


def _shift_laws(raw: dict, path) -> tuple[ShiftFunction | None, list[ShiftFunction | None]]:
    """The specimen's shift and each process's own: either the specimen has one and no
    process has its own (thermorheologically simple), or every process has its own and the
    specimen none (complex). Anything else is an ``InputError`` naming the key."""
    own = [p.get("shift") for p in raw["processes"]]
    if "shift" in raw:
        for i, entry in enumerate(own):
            if entry is not None:
                raise InputError(
                    path,
                    "a process has its own shift law while the specimen has one: give either "
                    "the specimen's shift or one per process",
                    f"processes[{i}].shift",
                )
        return _shift_law(raw["shift"], path, "shift"), [None] * len(own)
    if all(entry is None for entry in own):
        raise InputError(
            path, "no shift law: give the specimen's shift, or one per process", "shift"
        )
    for i, entry in enumerate(own):
        if entry is None:
            raise InputError(
                path,
                "a thermorheologically complex truth (the other processes name their own shift "
                "law, the specimen none) needs one for every process",
                f"processes[{i}].shift",
            )
    return None, [_shift_law(e, path, f"processes[{i}].shift") for i, e in enumerate(own)]


def segment_times(protocol: RelaxationProtocol) -> np.ndarray:
    """Instrument sample times (s): stage k samples every interval_k until until_k."""
    times, start = [], 0.0
    for interval, until in protocol.sampling:
        n = int(round((until - start) / interval))
        # Integer multiples, rounded, so 0.2 * 3 prints as 0.6 on every machine.
        times.append(np.round(start + interval * np.arange(1, n + 1), 9))
        start = until
    return np.concatenate(times)


def sweep_temperatures(sweep: SweepProtocol) -> np.ndarray:
    step = sweep.heating_rate * sweep.sample_interval / 60.0
    n = int(round((sweep.T_end - sweep.T_start) / step))
    return np.round(sweep.T_start + step * np.arange(n + 1), 9)
