"""CPU of writing the two-panel array's figures, measured on one stored run.

The array is solved once here; each repeat then loads that result in a fresh Python process
and writes the outputs twice, without plots (CSV and JSON) and with them, so the figures' CPU
is the difference inside one process, with the matplotlib import it needs, and without the
solve's run-to-run noise. The load average is printed beside it (the machine may be shared).

    python benchmarks/figures_cpu.py [--elements 8] [--end-time 3.2] [--repeats 5]
"""

import argparse
import json
import os
import pickle
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

CHILD = r"""
import json, pickle, sys, time
from flexexu.mechanisms.solar_panel import write_outputs
with open(sys.argv[1], "rb") as fh:
    result = pickle.load(fh)
if "matplotlib" in sys.modules:
    sys.exit("matplotlib was imported before the figures")
t0 = time.process_time()
write_outputs(result, sys.argv[2], plots=False)
t1 = time.process_time()
import matplotlib.backends.backend_agg, matplotlib.figure  # noqa: E401 (its share, on its own)
t2 = time.process_time()
files = write_outputs(result, sys.argv[2], plots=True)
t3 = time.process_time()
print(json.dumps({"figures_cpu_s": (t3 - t2) - (t1 - t0) + (t2 - t1),
                  "matplotlib_import_cpu_s": t2 - t1,
                  "pngs": sum(p.suffix == ".png" for p in files)}))
"""


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--elements", type=int, default=8, help="elements per link (default 8)")
    p.add_argument("--end-time", type=float, default=3.2, help="simulated time [s] (default 3.2)")
    p.add_argument("--repeats", type=int, default=5, help="fresh processes (default 5)")
    args = p.parse_args()
    from flexexu.mechanisms.solar_panel import run

    result = run("flexible", args.elements, args.end_time)
    with tempfile.TemporaryDirectory() as tmp:
        stored = Path(tmp) / "result.pickle"
        stored.write_bytes(pickle.dumps(result))
        rows = []
        for _ in range(args.repeats):
            out = subprocess.run([sys.executable, "-c", CHILD, str(stored), str(Path(tmp) / "out")],
                                 capture_output=True, text=True, check=True)
            rows.append(json.loads(out.stdout))
    fig = [r["figures_cpu_s"] for r in rows]
    imp = [r["matplotlib_import_cpu_s"] for r in rows]
    print(f"array, {args.elements} el./link, {args.end_time:g} s: {rows[0]['pngs']} figures "
          f"{statistics.median(fig):.3f} s CPU (median of {len(fig)}, min {min(fig):.3f}), of "
          f"which the matplotlib import {statistics.median(imp):.3f} s; load average "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()))


if __name__ == "__main__":
    main()
