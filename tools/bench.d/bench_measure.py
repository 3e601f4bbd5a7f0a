"""tools/bench measure: stereoweighd measure on a 1.6 MP (1456x1088) scene, time per stage.

The scene is the catalogue's lab pile rendered at the IMX296's size (cached
in build/bench). Median of N runs of the whole command (each run matches
the tare and the load pair), and the stages of the median run.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
from dataclasses import replace

from common import DAEMON, OUT
from stereoweigh.sim import catalog
from stereoweigh.sim.scene import generate


def scene():
    spec = catalog.scenes()["lab-8l"]
    r = spec.rig
    rig = catalog.fractional_height(replace(r, width=1456, height=1088, f_px=r.f_px * 1456 / r.width))
    d = OUT / "measure-1456x1088-lab-8l"
    if not (d / "truth.json").exists():
        print("rendering the 1.6 MP scene (once, cached in build/bench) ...", flush=True)
        generate(replace(spec, rig=rig), d)
    return d


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    d = scene()
    truth = json.loads((d / "truth.json").read_text())
    runs = []
    for _ in range(a.runs):
        p = subprocess.run([str(DAEMON), "measure", str(d), "--json", "--threads", str(a.threads)],
                           capture_output=True, text=True, check=True)
        runs.append(json.loads(p.stdout))
    runs.sort(key=lambda m: m["timing_ms"]["total"])
    med = runs[len(runs) // 2]
    print(f"\nstereoweighd measure, 1456x1088, {a.threads} threads, median of {a.runs} runs: "
          f"{med['timing_ms']['total']:.0f} ms (target 400 ms)")
    print("| stage | ms |\n|---|---|")
    for k, v in med["timing_ms"].items():
        print(f"| {k} | {v:.1f} |")
    print(f"\nvolume {med['volume_m3'] * 1000:.3f} L, truth {truth['volume_m3'] * 1000:.3f} L "
          f"({100 * (med['volume_m3'] / truth['volume_m3'] - 1):+.2f} %)")
    print("all runs (ms): " + ", ".join(f"{m['timing_ms']['total']:.0f}" for m in runs))


if __name__ == "__main__":
    main()
