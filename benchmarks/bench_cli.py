"""How snappy the command line is: wall time of a whole `compfem solve` of the paper ankle at 230 mm
and of `import compfem`, best of 5 fresh processes each, beside the yardstick of importing the stack
alone (numpy, scipy.sparse, numba, scikit-fem) and the cost of numba's first dispatch of a cached
kernel; then the largest entries of `python -X importtime -c "import compfem"`.
Writes validation/out/bench_cli.txt.

Run alone:  python benchmarks/bench_cli.py
"""

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from compfem.atomic import atomic_write
from compfem.paper import machine_label

OUT = Path(__file__).resolve().parent.parent / "validation" / "out" / "bench_cli.txt"
TARGETS_S = {"solve": 0.7, "import": 0.55}
NUMBA_FIRST_CALL = """
import time
from numba import njit
import numpy as np
@njit(cache=True)
def total(a):
    s = 0.0
    for v in a:
        s += v
    return s
t = time.perf_counter(); total(np.ones(3)); print(time.perf_counter() - t)
"""


def best_wall_s(argv, repeats=5, cwd=None):
    """Best-of wall time (s) of running argv in a fresh process."""
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, cwd=cwd)
        best = min(best, time.perf_counter() - t)
    return best


def main():
    python = sys.executable
    compfem = str(Path(python).with_name("compfem"))
    subprocess.run([compfem, "solve", "--zone", "ankle", "--perimeter", "230", "--json"], check=True,
                   stdout=subprocess.DEVNULL)  # compile the kernels into numba's cache if this is the first run
    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / "first_call.py"
        script.write_text(NUMBA_FIRST_CALL)
        subprocess.run([python, str(script)], check=True, stdout=subprocess.DEVNULL, cwd=tmp)  # fill its cache
        numba_first = min(float(subprocess.run([python, str(script)], check=True, capture_output=True, text=True,
                                                cwd=tmp).stdout) for _ in range(5))
    stack = best_wall_s([python, "-c", "import numpy, scipy.sparse, numba, skfem"])
    imported = best_wall_s([python, "-c", "import compfem"])
    solve = best_wall_s([compfem, "solve", "--zone", "ankle", "--perimeter", "230", "--json"])
    profile = subprocess.run([python, "-X", "importtime", "-c", "import compfem"], check=True, capture_output=True,
                             text=True).stderr.splitlines()
    entries = []
    for line in profile[1:]:  # "import time: self [us] | cumulative | imported package"
        _, cumulative_us, name = line.removeprefix("import time:").split("|")
        entries.append((int(cumulative_us), name.rstrip()))
    entries.sort(reverse=True)

    def verdict(value, target):
        return f"target <= {target:g} s: {'met' if value <= target else 'MISSED'}"

    lines = [
        f"machine: {machine_label()}",
        "best of 5 fresh processes each",
        f"yardstick: import numpy, scipy.sparse, numba, skfem  {stack:.2f} s",
        f"numba's first call of a cached trivial kernel in a fresh process  {numba_first:.2f} s",
        f"import compfem  {imported:.2f} s = {imported / stack:.2f} x the yardstick "
        f"({verdict(imported, TARGETS_S['import'])}; numba is imported when a Model is built)",
        f"compfem solve --zone ankle --perimeter 230 --json  {solve:.2f} s = {solve / stack:.2f} x the yardstick "
        f"({verdict(solve, TARGETS_S['solve'])})",
        "",
        "python -X importtime -c 'import compfem': largest cumulative entries (microseconds)",
        *(f"  {us:8d}  {name}" for us, name in entries[:15]),
    ]
    print("\n".join(lines))
    atomic_write(OUT, "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
