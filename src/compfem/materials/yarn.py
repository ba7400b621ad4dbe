"""Inlay-yarn force-strain law: tabulated data, monotone C1 (PCHIP) interpolation."""

import math
from pathlib import Path

import numpy as np
from scipy.interpolate import PchipInterpolator

from ..errors import InputError, YarnStrainOutOfRange

EXTRAPOLATE_CHOICES = (None, "linear")


class YarnCurve:
    """Axial force F (N) of one inlay yarn as a function of its engineering strain eps.

    F(0) = 0 (the point is added if the data omit it); a yarn in compression is slack: zero force and
    zero stiffness. Beyond the last data point `force` raises YarnStrainOutOfRange unless the
    caller asks for linear extrapolation with the end slope.
    """

    def __init__(self, strain, force_n, *, source="array"):
        eps = np.asarray(strain, dtype=float).ravel()
        F = np.asarray(force_n, dtype=float).ravel()
        if eps.shape != F.shape or eps.size < 1:
            raise InputError(f"yarn curve ({source}): strain and force_n must be equal-length, non-empty lists")
        if not (np.all(np.isfinite(eps)) and np.all(np.isfinite(F))):
            raise InputError(f"yarn curve ({source}): strain and force_n must be finite numbers")
        if np.any(eps < 0) or np.any(F < 0):
            raise InputError(f"yarn curve ({source}): strain and force_n must be >= 0 (a yarn carries no compression)")
        if np.any(np.diff(eps) <= 0):
            k = int(np.flatnonzero(np.diff(eps) <= 0)[0])
            raise InputError(
                f"yarn curve ({source}): strains must increase strictly, but point {k + 2} "
                f"(strain {eps[k + 1]:g}) does not exceed point {k + 1} (strain {eps[k]:g})"
            )
        if eps[0] == 0.0 and F[0] != 0.0:
            raise InputError(f"yarn curve ({source}): force at zero strain must be 0, got {F[0]:g} N")
        if eps[0] > 0.0:
            eps, F = np.r_[0.0, eps], np.r_[0.0, F]
        if eps.size < 2:
            raise InputError(f"yarn curve ({source}): needs at least one point with strain > 0")
        self.strain = eps
        self.force_n = F
        self.source = source
        self._F = PchipInterpolator(eps, F, extrapolate=False)
        self._dF = self._F.derivative()
        self._work = self._F.antiderivative()  # integral of F d(eps), N
        self._end_slope = float(self._dF(eps[-1]))

    @classmethod
    def linear(cls, stiffness_n, max_strain=10.0):
        """F = stiffness_n * eps up to max_strain (for analytic checks)."""
        return cls([0.0, max_strain], [0.0, stiffness_n * max_strain], source=f"linear {stiffness_n:g} N")

    @classmethod
    def from_csv(cls, path):
        """Read a `strain,force_n` CSV; `#` lines are comments, one header line is allowed."""
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as exc:
            raise InputError(f"yarn curve file {path}: cannot be read ({exc.strerror or exc})") from None
        except UnicodeDecodeError:
            raise InputError(f"yarn curve file {path}: not a text file") from None
        rows, header_seen = [], False
        for lineno, raw in enumerate(text.splitlines(), start=1):
            line = raw.strip()
            if not line or line.startswith("#"):
                continue
            cells = [c.strip() for c in line.split(",")]
            if not header_seen and not rows and cells and not _is_number(cells[0]):
                if [c.lower() for c in cells[:2]] != ["strain", "force_n"]:
                    raise InputError(f"{path}, line {lineno}: header must be 'strain,force_n', got {line!r}")
                header_seen = True
                continue
            if len(cells) != 2 or not all(_is_number(c) for c in cells):
                raise InputError(f"{path}, line {lineno}: expected two numbers 'strain,force_n', got {line!r}")
            e, f = float(cells[0]), float(cells[1])
            if not (math.isfinite(e) and math.isfinite(f)) or e < 0 or f < 0:
                raise InputError(f"{path}, line {lineno}: strain and force_n must be finite and >= 0, got {line!r}")
            if rows and e <= rows[-1][0]:
                raise InputError(
                    f"{path}, line {lineno}: strains must increase strictly ({e:g} after {rows[-1][0]:g})"
                )
            rows.append((e, f))
        if not rows:
            raise InputError(f"yarn curve file {path}: no data rows")
        data = np.array(rows)
        return cls(data[:, 0], data[:, 1], source=str(path))

    # -- evaluation -------------------------------------------------------------------------------
    @property
    def max_strain(self):
        return float(self.strain[-1])

    def check_strain(self, strain, extrapolate=None):
        """Raise YarnStrainOutOfRange if any strain exceeds the data and extrapolation is off."""
        reached = float(np.max(strain)) if np.size(strain) else 0.0
        if extrapolate is None and reached > self.max_strain * (1 + 1e-12):
            raise YarnStrainOutOfRange(
                f"inlay yarn strain {reached:.4g} is beyond the yarn curve's data range [0, {self.max_strain:.4g}] "
                f"({self.source}); use extrapolate='linear' (--extrapolate linear) to continue"
            )
        return reached > self.max_strain

    def force_and_stiffness(self, strain, extrapolate=None):
        """(F in N, dF/deps in N) for an array of strains; slack below zero strain."""
        if extrapolate not in EXTRAPOLATE_CHOICES:
            raise InputError(f"extrapolate must be None or 'linear', got {extrapolate!r}")
        self.check_strain(strain, extrapolate)
        eps = np.asarray(strain, float)
        inside = np.clip(eps, 0.0, self.max_strain)
        F = np.where(eps > 0, self._F(inside), 0.0)
        dF = np.where(eps > 0, self._dF(inside), 0.0)
        beyond = eps > self.max_strain
        if np.any(beyond):
            F = np.where(beyond, self.force_n[-1] + self._end_slope * (eps - self.max_strain), F)
            dF = np.where(beyond, self._end_slope, dF)
        return F, dF

    def work(self, strain, extrapolate="linear"):
        """Integral of F d(eps) from 0 (N), the connector energy divided by its rest length."""
        eps = np.asarray(strain, float)
        inside = np.clip(eps, 0.0, self.max_strain)
        Wd = np.where(eps > 0, self._work(inside), 0.0)
        d = np.maximum(eps - self.max_strain, 0.0)
        return Wd + self.force_n[-1] * d + 0.5 * self._end_slope * d * d

    def __call__(self, strain):
        """Force (N) at the given strain(s); raises beyond the data."""
        return self.force_and_stiffness(strain)[0]

    def __repr__(self):
        return f"YarnCurve({len(self.strain)} points, strain 0..{self.max_strain:g}, source={self.source!r})"


def _is_number(text):
    try:
        float(text)
    except ValueError:
        return False
    return True


def default_yarn_curve():
    """The shipped inlay-yarn curve, identified from the paper (see data/inlay_yarn.csv)."""
    return YarnCurve.from_csv(Path(__file__).resolve().parent.parent / "data" / "inlay_yarn.csv")
