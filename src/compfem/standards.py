"""Compression classes of medical hosiery at the ankle (point B), mmHg, by standard.

Each class is a closed band [low, high] of the pressure at B; the first band that holds a pressure
names its class, so a pressure on a shared limit (French 36 mmHg) takes the lower class. An open top
(high None) has no upper limit. Between bands (RAL 21-23 mmHg) there is no class.
"""

from dataclasses import dataclass

from .errors import InputError


@dataclass(frozen=True)
class Standard:
    """A compression-class standard: its name and its classes at B (mmHg), in rising order."""

    key: str
    name: str
    classes_mmhg: dict

    def compression_class(self, pressure_mmhg):
        """Name of the class whose band holds `pressure_mmhg` (mmHg), or None."""
        for name, (low, high) in self.classes_mmhg.items():
            if pressure_mmhg >= low and (high is None or pressure_mmhg <= high):
                return name
        return None


STANDARDS = {
    "fr": Standard("fr", "France (NF G30-102)", {"1": (10, 15), "2": (15.1, 20), "3": (20.1, 36), "4": (36, None)}),
    "ral": Standard("ral", "Germany (RAL-GZ 387)", {"I": (18, 21), "II": (23, 32), "III": (34, 46), "IV": (49, None)}),
    "uk": Standard("uk", "UK (BS 6612)", {"I": (14, 17), "II": (18, 24), "III": (25, 35)}),
}
DEFAULT_STANDARD = "fr"  # the paper's class II stocking is rated on the French standard


def standard(key):
    """The Standard of a short key: fr, ral or uk."""
    if not isinstance(key, str) or key.lower() not in STANDARDS:
        raise InputError(f"standard must be one of {', '.join(STANDARDS)} "
                         f"({'; '.join(f'{k}: {s.name}' for k, s in STANDARDS.items())}), got {key!r}")
    return STANDARDS[key.lower()]


def compression_class(pressure_mmhg, standard_key=DEFAULT_STANDARD):
    """Name of the class of `pressure_mmhg` (mmHg at B) under the standard `standard_key`, or None."""
    return standard(standard_key).compression_class(pressure_mmhg)


def compression_classes(pressure_mmhg):
    """{standard key: class name or None} under every standard."""
    return {key: s.compression_class(pressure_mmhg) for key, s in STANDARDS.items()}
