"""Build compfem's wheel, install only that wheel in a fresh virtual environment, and reproduce the
paper's tables from there (outside the source tree). Exits non-zero if any step fails.

Run:  make wheel-check   (or python tools/wheel_check.py)
"""

import subprocess
import sys
import tempfile
import venv
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE_DATA = ("compfem/data/inlay_yarn.csv", "compfem/data/legs/makehuman_left_leg.ply",
                "compfem/data/legs/README.md")


def run(argv, **kwargs):
    print("+", " ".join(map(str, argv)), flush=True)
    return subprocess.run(argv, check=True, **kwargs)


def main():
    with tempfile.TemporaryDirectory(prefix="compfem-wheel-") as tmp:
        tmp = Path(tmp)
        run([sys.executable, "-m", "build", "--wheel", "--outdir", tmp / "dist", ROOT])
        wheel = next((tmp / "dist").glob("compfem-*.whl"))
        names = set(zipfile.ZipFile(wheel).namelist())
        missing = [name for name in PACKAGE_DATA if name not in names]
        if missing:
            sys.exit(f"wheel {wheel.name} lacks its package data: {missing}")
        venv.create(tmp / "venv", with_pip=True)
        python = tmp / "venv" / "bin" / "python"
        run([python, "-m", "pip", "install", "--quiet", wheel])
        work = tmp / "work"
        work.mkdir()
        out = run([tmp / "venv" / "bin" / "compfem", "paper", "--out", "tables", "--quiet"], cwd=work,
                  capture_output=True, text=True).stdout
        print(out)
        if "Table 3" not in out or not (work / "tables" / "paper_tables.json").is_file():
            sys.exit("compfem paper from the installed wheel did not write its tables")
        print(f"wheel check passed: {wheel.name} ({wheel.stat().st_size / 1e3:.0f} kB) installs alone and runs "
              "`compfem paper`")


if __name__ == "__main__":
    main()
