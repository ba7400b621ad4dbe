"""Unit conversions. Internally compfem works in mm, N and MPa (N/mm^2)."""

MMHG_PER_KPA = 7.500615758
KPA_PER_MPA = 1000.0


def mpa_to_kpa(pressure_mpa):
    """Pressure in MPa -> kPa."""
    return pressure_mpa * KPA_PER_MPA


def kpa_to_mmhg(pressure_kpa):
    """Pressure in kPa -> mmHg."""
    return pressure_kpa * MMHG_PER_KPA


def mmhg_to_kpa(pressure_mmhg):
    """Pressure in mmHg -> kPa."""
    return pressure_mmhg / MMHG_PER_KPA
