"""Every script in examples/ runs (the slow one with its --small switch) and prints the right numbers;
what it writes goes under out/ of the folder it runs in."""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import compfem as cf

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SMALL_SWITCH = {"05_explicit_slide.py": ["--small"]}


def run_example(name, cwd):
    argv = [sys.executable, str(EXAMPLES / name), *SMALL_SWITCH.get(name, [])]
    done = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


def numbers(pattern, text):
    return [float(v) for v in re.findall(pattern, text)]


def test_every_example_is_checked():
    assert {p.name for p in EXAMPLES.glob("*.py")} == set(CHECKS)


def check_ankle_pressure(out, _):
    for perimeter in cf.PAPER_PERIMETERS_MM["ankle"]:
        (p,) = numbers(rf"{perimeter:5.0f} mm: ([\d.]+) kPa", out)
        assert p == pytest.approx(cf.uniform_state(cf.Fabric.paper("ankle"), perimeter).pressure_kpa, abs=1e-3)


def check_custom_fabric(out, _):
    (fe,) = numbers(r"FE band mean ([\d.]+) kPa", out)
    (exact,) = numbers(r"exact hoop balance ([\d.]+) kPa", out)
    assert fe == pytest.approx(exact, rel=1e-3)
    assert "end nodes" not in out  # the sector has no yarn ends to speak of


def check_sweep(out, cwd):
    for perimeter in (150.0, 230.0, 280.0):
        (p,) = numbers(rf"{perimeter:5.0f} mm  ([\d.]+) kPa", out)
        assert p == pytest.approx(cf.uniform_state(cf.Fabric.paper("ankle"), perimeter).pressure_kpa, abs=1e-3)
    assert (cwd / "out/examples/ankle_sweep.png").is_file() and (cwd / "out/examples/ankle_sweep.csv").is_file()


def check_inflation(out, _):
    rows = re.findall(r"stretch +([\d.]+) +pressure ([\d.]+) kPa +\(exact ([\d.]+)\)", out)
    assert len(rows) > 10
    for _, p, exact in rows:
        assert float(p) == pytest.approx(float(exact), abs=2e-5)
    assert "limit point" in out and "bifurcation" in out


def check_slide(out, cwd):
    (static,) = numbers(r"static +([\d.]+) kPa", out)
    (explicit,) = numbers(r"explicit +([\d.]+) kPa", out)
    assert explicit == pytest.approx(static, rel=0.02)
    assert (cwd / "out/examples/slide.png").is_file()


def check_model_choice(out, _):
    kinds = dict(re.findall(r"^(\w+) +(sector|full) ", out, flags=re.M))
    assert kinds == {"default": "sector", "free_z": "full", "forced": "full"}
    pressures = dict((k, float(v)) for k, v in re.findall(r"^(\w+) .*? ([\d.]+) kPa", out, flags=re.M))
    assert pressures["default"] == pytest.approx(pressures["forced"], rel=2e-3)


def check_makehuman(out, cwd):
    """Round each section the FE follows N kappa (to 3 % of the band's largest pressure), and the maps exist."""
    for zone in ("ankle", "calf"):
        section = out.split(f"{zone} zone")[1].split("wrote")[0]
        pairs = np.array(re.findall(r"\n\s+\d+\s+([\d.]+)\s+([\d.]+)", section), float)
        assert len(pairs) == 12 and np.all(np.abs(pairs[:, 0] - pairs[:, 1]) <= 0.03 * pairs.max())
        assert (cwd / "out" / "examples" / zone / "pressure_section.png").is_file()
    (ankle, calf) = numbers(r"band mean ([\d.]+) kPa", out)
    assert 1.5 < ankle < 2.2 and 1.0 < calf < 1.6  # B's girth is below the paper size's range: less than 2.29


def check_soft_leg(out, _):
    """Softer tissue takes more off the pressure and is pressed in further; the stiffest (E 100 kPa, small strain)
    about as the linear r-z FE of the researcher's case (0.83 mm at 2.2 kPa and E 20 kPa, nu 0.49: issue 31) scales,
    the softer ones less (the neo-Hookean law stiffens at large strain)."""
    rows = np.array(re.findall(r"E\s+([\d.]+) kPa: ([\d.]+) kPa \(rigid ([\d.]+)\), skin pressed in ([\d.]+) mm, axisymmetric", out),
                    float)
    E, p, rigid, indentation = rows.T
    assert len(rows) == 3 and np.all(np.diff(p) > 0) and np.all(p < rigid) and np.ptp(rigid) == 0
    linear = 0.83 * (p / 2.2) * (20.0 / E)  # her linear FE's indentation, scaled to each row's pressure and modulus
    assert indentation[-1] == pytest.approx(linear[-1], rel=0.05) and np.all(np.diff(indentation / linear) > 0)
    ((soft, hard),) = [tuple(map(float, m)) for m in re.findall(r"ellipse 1.3, E 20 kPa: ([\d.]+) kPa \(rigid ([\d.]+)\)", out)]
    assert soft < hard and "plane-strain model" in out


def check_parts_of_your_own(out, _):
    """The user's own leg kind gives p = N kappa within 2 % round its section, their own item its closed form
    within 0.5 %, each from Python and from a scene file."""
    (deviation,) = numbers(r"largest deviation of p from N kappa ([\d.]+) %", out)
    assert deviation < 2.0
    (leg_mean,) = numbers(r"superellipse leg: band mean ([\d.]+) kPa", out)
    assert numbers(r"superellipse from a scene file: band mean ([\d.]+) kPa", out) == [leg_mean]
    (effect,) = numbers(r"effect ([\d.]+) kPa", out)
    (closed_form,) = numbers(r"closed form ([\d.]+) kPa", out)
    assert effect == pytest.approx(closed_form, rel=5e-3)
    (sprung,) = numbers(r"-> ([\d.]+) kPa", out)
    assert numbers(r"foundation from a scene file: band mean ([\d.]+) kPa", out) == [sprung]


CHECKS = {"01_ankle_pressure.py": check_ankle_pressure, "02_custom_fabric.py": check_custom_fabric,
          "03_perimeter_sweep.py": check_sweep, "04_arclength_inflation.py": check_inflation,
          "05_explicit_slide.py": check_slide, "06_model_choice.py": check_model_choice,
          "07_makehuman_leg.py": check_makehuman, "08_soft_leg.py": check_soft_leg,
          "09_parts_of_your_own.py": check_parts_of_your_own}
SLOW = {"05_explicit_slide.py", "06_model_choice.py", "07_makehuman_leg.py", "08_soft_leg.py"}  # 5, 5, 90, 10 s: make test-slow


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n for n in sorted(CHECKS)])
def test_example(name, tmp_path):
    CHECKS[name](run_example(name, tmp_path), tmp_path)
