"""tools/bench measure: stereoweighd measure on a 1.6 MP (1456x1088) scene, time per stage.

The scene is the catalogue's lab pile rendered at the IMX296's size (cached
in build/bench). Each run is the whole command in a fresh process (PNG
decoding, rectification maps, matching, volume). First one run with
--fresh-tare: the tare pair is matched too and its map stored beside it
(tare/stored_disparity.pfm). Then N runs that reuse the stored tare, as the
box does every cycle: their median is the figure against the 400 ms target,
with the stages of the median run.
"""

from __future__ import annotations

import argparse
import json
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
    def run(*extra):
        p = subprocess.run([str(DAEMON), "measure", str(d), "--json", "--threads", str(a.threads), *extra],
                           capture_output=True, text=True, check=True)
        return json.loads(p.stdout)

    first = run("--fresh-tare")
    runs = [run() for _ in range(a.runs)]
    assert all(m["tare"] == "reused" for m in runs), [m["tare"] for m in runs]
    runs.sort(key=lambda m: m["timing_ms"]["total"])
    med = runs[len(runs) // 2]
    print(f"\nstereoweighd measure, 1456x1088, {a.threads} threads, a fresh process each run")
    print(f"- with the tare matched and stored (--fresh-tare): {first['timing_ms']['total']:.0f} ms")
    print(f"- with the stored tare, median of {a.runs} runs: {med['timing_ms']['total']:.0f} ms (target 400 ms)")
    print("\nstages of the median run:\n| stage | ms |\n|---|---|")
    for k, v in med["timing_ms"].items():
        print(f"| {k} | {v:.1f} |")
    print(f"\nvolume {med['volume_m3'] * 1000:.3f} L, truth {truth['volume_m3'] * 1000:.3f} L "
          f"({100 * (med['volume_m3'] / truth['volume_m3'] - 1):+.2f} %); the fresh-tare run gave the same: "
          f"{first['volume_m3'] == med['volume_m3']}")
    print("all runs with the stored tare (ms): " + ", ".join(f"{m['timing_ms']['total']:.0f}" for m in runs))

if __name__ == "__main__":
    main()
