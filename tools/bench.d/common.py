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
    """Median 'match' time (s, without file I/O) over `runs` processes, peak RSS (KB), stage times of the median run."""
    times, rss, stages = [], [], []
    for _ in range(runs):
        p = subprocess.run(["/usr/bin/time", "-f", "%M", str(DAEMON), "disparity", str(left), str(right), str(out),
                            "--max-disp", str(max_disp), "--threads", str(threads), *extra],
                           capture_output=True, text=True, check=True)
        t = float(re.search(r"^timing_ms match ([0-9.]+)", p.stdout, re.M).group(1)) / 1000
        times.append(t)
        rss.append(int(p.stderr.strip().splitlines()[-1]))
        stages.append(re.findall(r"^timing_ms (\S+) ([0-9.]+)", p.stdout, re.M))
    order = sorted(range(runs), key=lambda i: times[i])
    return statistics.median(times), max(rss), stages[order[runs // 2]]


def run_opencv(left, right, out, mode, ndisp, threads=2, runs=5):
    p = subprocess.run([sys.executable, str(ROOT / "tools" / "bench.d" / "opencv_sgbm.py"), str(left), str(right),
                        str(out), mode, str(ndisp), str(threads), str(runs)], capture_output=True, text=True, check=True)
    r = json.loads(p.stdout.strip().splitlines()[-1])
    return statistics.median(r["times"]), r["rss_peak_kb"], r["rss_before_kb"]
