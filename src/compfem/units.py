"""Unit conversions. Internally compfem works in mm, N and MPa (N/mm^2); pressures are reported in
kPa and mmHg."""

MMHG_PER_KPA = 7.500615758
KPA_PER_MPA = 1000.0


def mpa_to_kpa(pressure_mpa):
    """Pressure in MPa (N/mm^2) -> kPa."""
    return pressure_mpa * KPA_PER_MPA


def kpa_to_mpa(pressure_kpa):
    """Pressure in kPa -> MPa (N/mm^2)."""
    return pressure_kpa / KPA_PER_MPA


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
