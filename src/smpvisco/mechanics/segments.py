"""Where a protocol segment goes from where it starts: duration, end temperature, end strain.

Both the homogeneous strip (``smpvisco.mechanics.uniaxial``) and the FE membrane
(``smpvisco.fe.stepping``) run a segment as a path in the segment fraction s in [0, 1]:
time, temperature and prescribed strain go linearly from their start values to the
targets below, and a ``release`` ramps the load it starts with linearly to zero. The
targets depend on the state at the start of the segment (a ``strain_ramp`` given by its
rate lasts |strain_target - strain_start| / rate; every other segment keeps the strain,
every segment but a ``temperature_ramp`` keeps the temperature), so they are computed
here once, from that state, for both routes.
"""

from __future__ import annotations

from dataclasses import dataclass

from smpvisco.mechanics.protocols import Segment


@dataclass(frozen=True)
class SegmentTargets:
    """Start and end values of one segment run from a given state.

    ``strain`` is the engineering strain the segment prescribes or, for the segments that
    do not prescribe it, the strain at the start (which a force-controlled segment does
    not hold; it only sets the start of the path).
    """

    kind: str
    duration_s: float
    temperature_start_C: float
    temperature_end_C: float
    strain_start: float
    strain_end: float

    @classmethod
    def of(cls, segment: Segment, *, temperature_C: float, strain: float) -> SegmentTargets:
        """Targets of ``segment`` started at temperature ``temperature_C`` and strain ``strain``.

        Parameters
        ----------
        segment
            A validated segment (``smpvisco.mechanics.protocols.build_protocol``).
        temperature_C, strain
            Temperature (degC) and engineering strain at the start of the segment.

        Returns
        -------
        SegmentTargets
        """
        duration = float(segment.duration_s or 0.0)
        if segment.kind == "strain_ramp" and segment.strain_rate_per_s is not None:
            duration = abs(segment.strain_target - strain) / segment.strain_rate_per_s
        T_end = (
            segment.temperature_target_C if segment.kind == "temperature_ramp" else temperature_C
        )
        eps_end = segment.strain_target if segment.kind == "strain_ramp" else strain
        return cls(
            kind=segment.kind,
            duration_s=duration,
            temperature_start_C=temperature_C,
            temperature_end_C=T_end,
            strain_start=strain,
            strain_end=eps_end,
        )

    @property
    def temperature_change_C(self) -> float:
        return self.temperature_end_C - self.temperature_start_C

    @property
    def strain_change(self) -> float:
        return self.strain_end - self.strain_start

    def temperature_at(self, s: float) -> float:
        """Temperature at segment fraction ``s``."""
        return self.temperature_start_C + s * (self.temperature_end_C - self.temperature_start_C)

    def strain_at(self, s: float) -> float:
        """Prescribed engineering strain at segment fraction ``s``."""
        return self.strain_start + s * (self.strain_end - self.strain_start)

    def stretch_at(self, s: float) -> float:
        """Prescribed stretch 1 + strain at segment fraction ``s`` (summed from 1 + start,
        the order the strip has always used)."""
        return 1.0 + self.strain_start + (self.strain_end - self.strain_start) * s

    def remaining_load_fraction(self, s: float) -> float:
        """Share of the start load still applied at fraction ``s``: 1 - s in a ``release``
        (the load ramps to zero), 0 in every other segment (force control holds zero)."""
        return 1.0 - s if self.kind == "release" else 0.0
