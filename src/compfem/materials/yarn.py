"""Inlay-yarn force-strain law: tabulated data, monotone C1 (PCHIP) interpolation."""

import math
from pathlib import Path

import numpy as np

from ..atomic import atomic_write
from ..errors import InputError, YarnStrainOutOfRange

EXTRAPOLATE_CHOICES = (None, "linear")
#: a strain up to this factor past the data's last strain may sensibly be extrapolated
NEAR_DATA_END = 1.25


class MonotoneCubic:
    """Monotone piecewise-cubic Hermite interpolation (PCHIP, Fritsch-Carlson slopes with the
    three-point end conditions, as scipy.interpolate.PchipInterpolator, which costs 0.4 s to import):
    value, slope and integral from the first knot, for points inside [x0, x_end]."""

    def __init__(self, x, y):
        self.x, self.y = np.asarray(x, float), np.asarray(y, float)
        h = np.diff(self.x)
        m = np.diff(self.y) / h
        d = np.empty_like(self.x)
        if len(self.x) == 2:
            d[:] = m[0]
        else:
            w1, w2 = 2 * h[1:] + h[:-1], h[1:] + 2 * h[:-1]
            flat = (np.sign(m[1:]) != np.sign(m[:-1])) | (m[1:] == 0) | (m[:-1] == 0)
            with np.errstate(divide="ignore", invalid="ignore"):
                harmonic = (w1 / m[:-1] + w2 / m[1:]) / (w1 + w2)
                d[1:-1] = np.where(flat, 0.0, 1.0 / harmonic)
            d[0] = self._end_slope(h[0], h[1], m[0], m[1])
            d[-1] = self._end_slope(h[-1], h[-2], m[-1], m[-2])
        self.slopes = d
        # integral of each interval (Hermite cubic: h (y0 + y1) / 2 + h^2 (d0 - d1) / 12), cumulated
        seg = h * (self.y[:-1] + self.y[1:]) / 2 + h * h * (d[:-1] - d[1:]) / 12
        self._cumulative = np.concatenate([[0.0], np.cumsum(seg)])

    @staticmethod
    def _end_slope(h0, h1, m0, m1):
        d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
        if np.sign(d) != np.sign(m0):
            return 0.0
        if np.sign(m0) != np.sign(m1) and abs(d) > 3 * abs(m0):
            return 3.0 * m0
        return d

    def evaluate(self, t):
        """(value, slope, integral from x0) at points t within the knots."""
        t = np.asarray(t, float)
        k = np.clip(np.searchsorted(self.x, t, side="right") - 1, 0, len(self.x) - 2)
        x0, h = self.x[k], self.x[k + 1] - self.x[k]
        y0, y1, d0, d1 = self.y[k], self.y[k + 1], self.slopes[k], self.slopes[k + 1]
        s = (t - x0) / h
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        value = h00 * y0 + h10 * h * d0 + h01 * y1 + h11 * h * d1
        slope = ((6 * s**2 - 6 * s) * (y0 - y1) / h + (3 * s**2 - 4 * s + 1) * d0 + (3 * s**2 - 2 * s) * d1)
        # integrals of the Hermite basis from 0 to s, times h
        i00, i10 = s**4 / 2 - s**3 + s, s**4 / 4 - 2 * s**3 / 3 + s**2 / 2
        i01, i11 = -(s**4) / 2 + s**3, s**4 / 4 - s**3 / 3
        integral = self._cumulative[k] + h * (i00 * y0 + i10 * h * d0 + i01 * y1 + i11 * h * d1)
        return value, slope, integral


class YarnCurve:
    """Axial force of one inlay yarn as a function of its engineering strain: a monotone cubic through the data.

    F(0) = 0 (the point is added if the data omit it); a yarn in compression is slack: zero force and
    zero stiffness. Beyond the last data point `force_and_stiffness` raises YarnStrainOutOfRange unless
    the caller asks for linear extrapolation with the end slope. ``identified_for`` records the
    assumptions of a curve identified from pressures (`identify_yarn`), or None.

    Parameters
    ----------
    strain : array_like of float
        Engineering strains, a fraction (dimensionless: 0.5 is 50 %), >= 0 and strictly increasing.
    force_n : array_like of float
        The yarn force at each strain (N), >= 0; 0 at zero strain.
    source : str, optional
        Where the data came from, for messages and provenance.

    Raises
    ------
    InputError
        Lists of unequal length, empty, not finite, negative, strains not increasing, a force at zero
        strain, or no point with strain > 0.

    See Also
    --------
    identify_yarn : The curve that reproduces measured pressures.

    Examples
    --------
    >>> import compfem as cf
    >>> yarn = cf.YarnCurve([0.2, 0.5, 1.0], [0.01, 0.04, 0.1], source="bench test")
    >>> force, stiffness = yarn.force_and_stiffness(np.array([0.5]))
    >>> print(f"{force[0]:.3f} N at 50 % strain; data end at strain {yarn.max_strain:g}")
    0.040 N at 50 % strain; data end at strain 1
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
        #: for an identified curve, the assumptions it was identified under (law, E_mpa, nu, thickness_mm,
        #: free_z, contact_surface), else None; a CSV carries them in a comment "# identified_for: k=v ..."
        self.identified_for = None
        self._pchip = MonotoneCubic(eps, F)
        self._end_slope = float(self._pchip.slopes[-1])

    @classmethod
    def linear(cls, stiffness_n, max_strain=10.0):
        """Build the linear curve F = stiffness_n * eps up to max_strain (for analytic checks).

        Parameters
        ----------
        stiffness_n : float
            dF/deps (N: force per unit strain).
        max_strain : float, optional
            Where the data end (dimensionless strain).

        Returns
        -------
        YarnCurve
            The curve.
        """
        return cls([0.0, max_strain], [0.0, stiffness_n * max_strain], source=f"linear {stiffness_n:g} N")

    @classmethod
    def from_csv(cls, path, *, delimiter=None, strain_unit=None, force_unit=None):
        """Read a ``strain,force_n`` CSV; ``#`` lines are comments, one header line is allowed.

        Parameters
        ----------
        path : str or path-like
            The CSV file.
        delimiter : str, optional
            The column separator: "," (default), ";", "tab" or "space"; with ";", tab or space a decimal
            comma (0,5) is read as 0.5.
        strain_unit : str, optional
            "fraction" (0.5 = 50 %) or "percent" (converted); None: a fraction, and strains that reach 5
            (500 %) are refused as likely percent.
        force_unit : str, optional
            "N", "cN", "mN" or "gf" (converted to N); None: N, or the unit the header names
            (``strain,force_cn``).

        Returns
        -------
        YarnCurve
            The curve, its ``identified_for`` read from an ``# identified_for:`` comment.

        Raises
        ------
        InputError
            A file that cannot be read, an unknown unit or delimiter, a malformed or non-increasing row,
            strains that look like percent, or a header that contradicts the units given.
        """
        path = Path(path)
        sep = _delimiter(delimiter)
        if strain_unit not in (None, *STRAIN_UNITS):
            raise InputError(f"yarn curve strain_unit must be one of {', '.join(map(repr, STRAIN_UNITS))}, got {strain_unit!r}")
        if force_unit is not None and _force_unit(force_unit) is None:
            raise InputError(f"yarn curve force_unit must be one of {', '.join(map(repr, FORCE_UNITS_N))}, got {force_unit!r}")
        force_unit = None if force_unit is None else _force_unit(force_unit)
        try:
            text = path.read_bytes().decode("utf-8-sig")  # a byte-order mark (Excel's "CSV UTF-8") is fine
        except OSError as exc:
            raise InputError(f"yarn curve file {path}: cannot be read ({exc.strerror or exc})") from None
        except UnicodeDecodeError:
            raise InputError(f"yarn curve file {path}: not a text file") from None
        rows, header_seen, identified_for = [], False, None
        for lineno, raw in enumerate(text.splitlines(), start=1):
            line = raw.strip()
            if line.startswith(IDENTIFIED_FOR):
                identified_for = _parse_assumptions(line[len(IDENTIFIED_FOR):], f"{path}, line {lineno}")
            if not line or line.startswith("#"):
                continue
            where = f"{path}, line {lineno}"
            cells = _split(line, sep, where)
            if not header_seen and not rows and cells and not _is_number(cells[0]):
                header_unit = _header_units(cells, line, where)
                if header_unit is not None:
                    strain_from_header, force_from_header = header_unit
                    if strain_from_header and strain_unit == "fraction":
                        raise InputError(f"{where}: the header says the strains are in percent, strain_unit says "
                                         "fraction: drop one")
                    strain_unit = strain_from_header or strain_unit
                    if force_from_header and force_unit is not None and force_from_header != force_unit:
                        raise InputError(f"{where}: the header says the forces are in {force_from_header}, force_unit "
                                         f"says {force_unit}: drop one")
                    force_unit = force_from_header or force_unit
                header_seen = True
                continue
            if len(cells) != 2 or not all(_is_number(c) for c in cells):
                raise InputError(f"{where}: expected two numbers 'strain,force_n', got {line!r}")
            e, f = float(cells[0]), float(cells[1])
            if not (math.isfinite(e) and math.isfinite(f)) or e < 0 or f < 0:
                raise InputError(f"{where}: strain and force_n must be finite and >= 0, got {line!r}")
            if rows and e <= rows[-1][0]:
                raise InputError(f"{where}: strains must increase strictly ({e:g} after {rows[-1][0]:g})")
            rows.append((e, f))
        if not rows:
            raise InputError(f"yarn curve file {path}: no data rows")
        data = np.array(rows)
        reached = float(data[:, 0].max())
        if strain_unit is None and reached >= PERCENT_LIKE_STRAIN:
            raise InputError(f"yarn curve file {path}: its strains reach {reached:g}, which looks like percent (strain is "
                             "a fraction: 0.5 = 50 %): give --strain-unit percent ([yarn] strain_unit = \"percent\") to "
                             "convert them, or --strain-unit fraction if they are fractions")
        strain = data[:, 0] / 100.0 if strain_unit == "percent" else data[:, 0]
        force = data[:, 1] * FORCE_UNITS_N[force_unit] if force_unit not in (None, "N") else data[:, 1]
        curve = cls(strain, force, source=str(path))
        curve.identified_for = identified_for
        return curve

    def to_csv(self, path, comments=()):
        """Write the curve as a ``strain,force_n`` CSV (strain a fraction, force in N).

        Parameters
        ----------
        path : str or path-like
            The file (written atomically).
        comments : sequence of str, optional
            Lines written first as ``#`` comments, then its identified_for.
        """
        lines = [f"# {c}" for c in comments]
        if self.identified_for:
            lines.append(IDENTIFIED_FOR + " " + " ".join(f"{k}={_format(v)}" for k, v in self.identified_for.items()))
        lines += ["strain,force_n"] + [f"{e:.6f},{f:.8f}" for e, f in zip(self.strain, self.force_n) if e > 0]

        atomic_write(path, "\n".join(lines) + "\n")

    # -- evaluation -------------------------------------------------------------------------------
    @property
    def max_strain(self):
        """The last strain of the data (dimensionless)."""
        return float(self.strain[-1])

    def warnings(self):
        """List what is possible but implausible in the curve's data.

        Returns
        -------
        list of str
            A message if the force falls as the strain grows (a softening yarn, or a column in other units).
        """
        falls = np.flatnonzero(np.diff(self.force_n) < 0)
        if not len(falls):
            return []
        k = int(falls[0])
        return [f"yarn curve ({self.source}): the force falls with strain, from {self.force_n[k]:g} N at strain "
                f"{self.strain[k]:g} to {self.force_n[k + 1]:g} N at {self.strain[k + 1]:g}: a softening yarn (its "
                "hoop tension falls as the leg grows, and a static solve can jump there; compfem sweep follows it), "
                "or a column in other units or out of order?"]

    def past_data(self, strain):
        """Say whether the largest of some strains lies past the curve's data (its last strain, to round-off).

        Parameters
        ----------
        strain : array_like of float
            Strains (dimensionless).

        Returns
        -------
        bool
            True past the data.
        """
        return bool(np.size(strain)) and float(np.max(strain)) > self.max_strain * (1 + 1e-12)

    def check_strain(self, strain, extrapolate=None, where=None):
        """Check strains against the curve's data; raise past it unless extrapolating.

        Parameters
        ----------
        strain : array_like of float
            Strains (dimensionless).
        extrapolate : str, optional
            None (past the data is an error) or "linear".
        where : tuple, optional
            None, or (text, widens) of the most strained connector: text names its zone, height and girth
            ("zone 'ankle' at 218 mm (girth 292 mm)"); widens is True where the leg's girth over the zone's
            P0 there gives that strain, False where a units mistake may be.

        Returns
        -------
        bool
            True if a strain lies past the data (extrapolated).

        Raises
        ------
        YarnStrainOutOfRange
            A strain past the data with extrapolate None (an InputError naming the likely fix).
        """
        reached = float(np.max(strain)) if np.size(strain) else 0.0
        if extrapolate is None and self.past_data(strain):
            text, widens = where if where is not None else (None, False)
            if widens:
                digits = 4  # enough to tell the strain reached from the data's end
                while f"{reached:.{digits}g}" == f"{self.max_strain:.{digits}g}" and digits < 12:
                    digits += 1
                raise YarnStrainOutOfRange(
                    f"{text} stretches its yarn to {reached:.{digits}g}, past the curve's data "
                    f"({self.max_strain:.{digits}g}, "
                    f"{self.source}): a larger P0 for that zone, a shorter zone where the leg widens, or "
                    "extrapolate='linear' (--extrapolate linear)")
            if reached <= NEAR_DATA_END * self.max_strain:
                fix = "use extrapolate='linear' (--extrapolate linear) to continue the curve with its end slope"
            else:
                fix = ("that is far past the data, so an input is the likely mistake: the leg perimeter and P0 in "
                       "different units (both mm), or a yarn curve in other units; extrapolating that far would "
                       "invent the yarn")
            raise YarnStrainOutOfRange(
                f"inlay yarn strain {reached:.6g}" + (f" in {text}" if text else "")
                + f" is beyond the yarn curve's data range [0, {self.max_strain:.6g}] ({self.source}); {fix}"
            )
        return reached > self.max_strain

    def force_and_stiffness(self, strain, extrapolate=None):
        """Force and stiffness at given strains; slack below zero strain.

        Parameters
        ----------
        strain : array_like of float
            Strains (dimensionless).
        extrapolate : str, optional
            None (past the data raises) or "linear" (the end slope).

        Returns
        -------
        force : numpy.ndarray
            F (N).
        stiffness : numpy.ndarray
            dF/deps (N).

        Raises
        ------
        InputError
            An unknown extrapolate, or YarnStrainOutOfRange past the data without extrapolation.
        """
        if extrapolate not in EXTRAPOLATE_CHOICES:
            raise InputError(f"extrapolate must be None or 'linear', got {extrapolate!r}")
        self.check_strain(strain, extrapolate)
        eps = np.asarray(strain, float)
        inside = np.clip(eps, 0.0, self.max_strain)
        value, slope, _ = self._pchip.evaluate(inside)
        F = np.where(eps > 0, value, 0.0)
        dF = np.where(eps > 0, slope, 0.0)
        beyond = eps > self.max_strain
        if np.any(beyond):
            F = np.where(beyond, self.force_n[-1] + self._end_slope * (eps - self.max_strain), F)
            dF = np.where(beyond, self._end_slope, dF)
        return F, dF

    def force_and_stiffness_ahead(self, strain, lookahead):
        """Force and stiffness bounded over the strains [eps, eps + lookahead], for a stable explicit time step.

        The force at the upper end and the largest slope sampled on the way (the yarn stiffens).

        Parameters
        ----------
        strain : array_like of float
            Strains (dimensionless).
        lookahead : float
            How far ahead to sample (dimensionless strain).

        Returns
        -------
        force : numpy.ndarray
            F at eps + lookahead (N).
        stiffness : numpy.ndarray
            The largest dF/deps sampled (N).
        """
        eps = np.asarray(strain, float)
        samples = eps[..., None] + lookahead * np.linspace(0.0, 1.0, 17)
        F, dF = self.force_and_stiffness(samples, extrapolate="linear")
        return F[..., -1], dF.max(axis=-1)

    def work(self, strain, extrapolate="linear"):
        """Integral of F d(eps) from 0: the connector energy divided by its rest length.

        Parameters
        ----------
        strain : array_like of float
            Strains (dimensionless).
        extrapolate : str, optional
            "linear" (default): continued with the end slope past the data.

        Returns
        -------
        numpy.ndarray
            The work per rest length (N).
        """
        eps = np.asarray(strain, float)
        inside = np.clip(eps, 0.0, self.max_strain)
        Wd = np.where(eps > 0, self._pchip.evaluate(inside)[2], 0.0)
        d = np.maximum(eps - self.max_strain, 0.0)
        return Wd + self.force_n[-1] * d + 0.5 * self._end_slope * d * d

    def __call__(self, strain):
        """Force (N) at the given strain(s); raises beyond the data."""
        return self.force_and_stiffness(strain)[0]

    @property
    def sha256(self):
        """SHA-256 of the curve's data (strains and forces as float64), to tell curves apart."""
        import hashlib

        return hashlib.sha256(np.ascontiguousarray(np.stack([self.strain, self.force_n]), "<f8").tobytes()).hexdigest()

    def __repr__(self):
        return f"YarnCurve({len(self.strain)} points, strain 0..{self.max_strain:g}, source={self.source!r})"


IDENTIFIED_FOR = "# identified_for:"


def identification_assumptions(law, *, free_z, axial_stretch, contact_surface):
    """The assumptions a yarn curve is identified under (YarnCurve.identified_for), from a bound membrane
    law and the solve's axial condition and contact surface."""
    return {"law": law.name, "E_mpa": law.E_mpa, "nu": law.nu, "thickness_mm": law.thickness_mm,
            "free_z": bool(free_z), "axial_stretch": float(axial_stretch), "contact_surface": contact_surface}


#: the keys of YarnCurve.identified_for and what each holds
ASSUMPTION_KINDS = {"law": str, "E_mpa": float, "nu": float, "thickness_mm": float, "free_z": (bool, str),
                    "axial_stretch": float, "contact_surface": str}


def check_assumptions(table, where):
    """A copy of an identified_for table (a scene's [yarn] identified_for, a result.json's) with its keys known and
    its values of their kinds; InputError naming `where` otherwise.

    Parameters
    ----------
    table : dict
        {key: value} of the assumptions (law, E_mpa, nu, thickness_mm, free_z, axial_stretch, contact_surface)
    where : str
        the input's name, for the error

    Returns
    -------
    dict
    """
    if not isinstance(table, dict):
        raise InputError(f"{where} must be a table of the curve's assumptions, got {table!r}")
    out = {}
    for key, value in table.items():
        if key not in ASSUMPTION_KINDS:
            raise InputError(f"{where}: unknown key {key!r} (allowed: {', '.join(ASSUMPTION_KINDS)})")
        kind = ASSUMPTION_KINDS[key]
        number = kind is float and isinstance(value, (int, float)) and not isinstance(value, bool)
        if not (number or (kind is not float and isinstance(value, kind))):
            raise InputError(f"{where} {key} must be {'a number' if kind is float else 'a string' if kind is str else 'true, false or a string'}, got {value!r}")
        out[key] = float(value) if number else value
    return out


def _format(value):
    return str(value).lower() if isinstance(value, bool) else f"{value:g}" if isinstance(value, float) else str(value)


def _parse_assumptions(text, where):
    """{key: value} of an identified_for comment: numbers, true/false, or words."""
    out = {}
    for item in text.split():
        key, sep, value = item.partition("=")
        if not sep:
            raise InputError(f"{where}: identified_for items are key=value, got {item!r}")
        out[key] = {"true": True, "false": False}.get(value, float(value) if _is_number(value) else value)
    return out


#: the units a yarn curve's forces may be given in, and their size in N
FORCE_UNITS_N = {"N": 1.0, "cN": 0.01, "mN": 0.001, "gf": 0.00980665}
STRAIN_UNITS = ("fraction", "percent")
#: strains in a CSV that reach this are taken for percent unless the strain unit is given
PERCENT_LIKE_STRAIN = 5.0
DELIMITERS = {",": ",", ";": ";", "tab": "\t", "\t": "\t", "space": None, " ": None}
_DELIMITER_NAMES = {",": "comma", ";": "semicolon", "\t": "tab", None: "space"}


def _delimiter(delimiter):
    """The separator of a yarn CSV's columns (None: runs of whitespace) from a delimiter option."""
    if delimiter is None:
        return ","
    if delimiter not in DELIMITERS:
        raise InputError(f"yarn curve delimiter must be one of {', '.join(repr(d) for d in (',', ';', 'tab', 'space'))}, "
                         f"got {delimiter!r}")
    return DELIMITERS[delimiter]


def _force_unit(name):
    """The canonical name of a force unit (case aside), or None."""
    return {k.lower(): k for k in FORCE_UNITS_N}.get(str(name).lower())


def _split(line, sep, where):
    """The cells of one CSV line; a line separated otherwise than `sep` is named as such."""
    if sep == ",":
        for other, name, option in ((";", "semicolon", ";"), ("\t", "tab", "tab")):
            if other in line:
                raise InputError(f"{where}: {name}-separated ({line!r}): use commas, or --delimiter '{option}' "
                                 f"([yarn] delimiter = \"{option}\" in a scene)")
        if "," not in line:
            if len(line.split()) == 2:
                raise InputError(f"{where}: space-separated ({line!r}): use commas, or --delimiter space")
        cells = [c.strip() for c in line.split(",")]
        if len(cells) in (3, 4) and all(c.isdigit() for c in cells if c):
            raise InputError(f"{where}: decimal commas? ({line!r}): write decimal points (0.5, not 0,5), or separate "
                             "the columns with ';' and give --delimiter ';'")
        return cells
    cells = [c.strip() for c in (line.split(sep) if sep is not None else line.split())]
    return [c.replace(",", ".") if c.count(",") == 1 and "." not in c else c for c in cells]  # decimal commas


def _header_units(cells, line, where):
    """(strain unit or None, force unit or None) a header names; InputError for another header."""
    names = [c.lower() for c in cells]
    forces = {f"force_{u.lower()}": u for u in FORCE_UNITS_N}
    if len(names) != 2 or names[0] not in ("strain", "strain_percent") or names[1] not in forces:
        raise InputError(f"{where}: header must be 'strain,force_n' (or strain_percent; force_cn, force_mn, "
                         f"force_gf), got {line!r}")
    return ("percent" if names[0] == "strain_percent" else None), (None if names[1] == "force_n" else forces[names[1]])


def _is_number(text):
    try:
        float(text)
    except ValueError:
        return False
    return True


def default_yarn_curve():
    """The shipped inlay-yarn curve, identified from the paper (see data/inlay_yarn.csv)."""
    return YarnCurve.from_csv(Path(__file__).resolve().parent.parent / "data" / "inlay_yarn.csv")
