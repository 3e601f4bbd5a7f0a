"""Shared pieces of the benchmarks: running stereoweighd and reading its figures."""

from __future__ import annotations

import json
import pathlib
import re
import statistics
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host" / "src"))
DAEMON = ROOT / "build" / "host" / "firmware" / "app" / "stereoweighd"
OUT = ROOT / "build" / "bench"


def run_ours(left, right, out, max_disp, threads=2, runs=5, extra=()):
    """Median compute time (s) over `runs` matches in one process (as OpenCV's compute() is timed,
    and as the appliance matches every cycle), peak RSS of that process (KB), stage times of the last run."""
    p = subprocess.run(["/usr/bin/time", "-f", "%M", str(DAEMON), "disparity", str(left), str(right), str(out),
                        "--max-disp", str(max_disp), "--threads", str(threads), "--repeat", str(runs), *extra],
                       capture_output=True, text=True, check=True)
    times = [float(t) / 1000 for t in re.findall(r"^timing_ms run ([0-9.]+)", p.stdout, re.M)]
    if not times:  # --repeat 1 prints no per-run line
        times = [float(re.search(r"^timing_ms match ([0-9.]+)", p.stdout, re.M).group(1)) / 1000]
    stages = re.findall(r"^timing_ms (\S+) ([0-9.]+)", p.stdout, re.M)
    stages = [(k, v) for k, v in stages if k not in ("run", "load", "save", "total")]
    return statistics.median(times), int(p.stderr.strip().splitlines()[-1]), stages


def run_opencv(left, right, out, mode, ndisp, threads=2, runs=5):
    p = subprocess.run([sys.executable, str(ROOT / "tools" / "bench.d" / "opencv_sgbm.py"), str(left), str(right),
                        str(out), mode, str(ndisp), str(threads), str(runs)], capture_output=True, text=True, check=True)
    r = json.loads(p.stdout.strip().splitlines()[-1])
    return statistics.median(r["times"]), r["rss_peak_kb"], r["rss_before_kb"]
