"""Unit conversions. Internally compfem works in mm, N and MPa (N/mm^2); pressures are reported in
kPa and mmHg, tissue moduli are given in kPa and probe air volumes in ml.

kpa_to_mpa divides by 1000, mpa_from_kpa multiplies by 1e-3: the two can differ in the last bit, and
each place keeps the arithmetic it had (outputs stay bit-identical); one of them can go when a
1-ulp change in the outputs is acceptable.
"""

MMHG_PER_KPA = 7.500615758
KPA_PER_MPA = 1000.0
KPA_PER_PA = 1e-3
MM3_PER_ML = 1e3


def mpa_to_kpa(pressure_mpa):
    """Pressure in MPa (N/mm^2) -> kPa."""
    return pressure_mpa * KPA_PER_MPA


def kpa_to_mpa(pressure_kpa):
    """Pressure in kPa -> MPa (N/mm^2)."""
    return pressure_kpa / KPA_PER_MPA


def mpa_from_kpa(value_kpa):
    """A pressure or modulus in kPa -> MPa (N/mm^2), as 1e-3 * value (see the module's note); also
    kPa mm^2 -> N."""
    return 1e-3 * value_kpa


def ml_to_mm3(volume_ml):
    """A volume in ml -> mm^3."""
    return MM3_PER_ML * volume_ml


def kpa_to_mmhg(pressure_kpa):
    """Pressure in kPa -> mmHg."""
    return pressure_kpa * MMHG_PER_KPA


def mmhg_to_kpa(pressure_mmhg):
    """Pressure in mmHg -> kPa."""
    return pressure_mmhg / MMHG_PER_KPA


def pressure_kpa(force_n, area_mm2):
    """A normal force (N) spread over an area (mm^2), in kPa."""
    return mpa_to_kpa(force_n / area_mm2)


def force_n(pressure_kpa_value, area_mm2):
    """The normal force (N) of a pressure (kPa) on an area (mm^2)."""
    return kpa_to_mpa(pressure_kpa_value) * area_mm2
