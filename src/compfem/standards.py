"""Compression classes of medical hosiery (ankle pressure, mmHg), as quoted in the source paper."""

#: class -> (low, high) mmHg; high None means open-ended.
CLASSES_MMHG = {
    "France (NF G30-102)": {"1": (10, 15), "2": (15, 20), "3": (20, 36), "4": (36, None)},
    "Germany (RAL-GZ 387/1)": {"I": (18, 21), "II": (23, 32), "III": (34, 46), "IV": (49, None)},
    "UK (BS 6612)": {"1": (14, 17), "2": (18, 24), "3": (25, 35)},
}
DEFAULT_STANDARD = "France (NF G30-102)"  # the paper's class II stocking is rated on this one


def compression_class(pressure_mmhg, standard=DEFAULT_STANDARD):
    """Name of the class whose band holds `pressure_mmhg`, or None (between or below the bands)."""
    for name, (lo, hi) in CLASSES_MMHG[standard].items():
        if pressure_mmhg >= lo and (hi is None or pressure_mmhg < hi):
            return name
    return None
