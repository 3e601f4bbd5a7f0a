"""tools/bench disparity: stereoweigh's matcher against OpenCV StereoSGBM, same machine, same run.

Middlebury pairs (tests/data/middlebury) and a 1.6 MP synthetic pair
(1456x1088, the IMX296 sensor size) of a textured heap-and-valley surface
with exactly known disparity, rendered by stereoweigh.sim. Same range and
threads for every matcher; median wall time of the compute over N runs;
peak RSS of the process; bad-1, bad-2, MAE and density on non-occluded
pixels (missing counted as bad); MDE/s = W x H x D / time.

Then the hard pairs (stereoweigh.sim.hard_pairs: dark fills, steel walls,
rods, cloth, fog), seeds drawn at run time unless --hard-seeds gives them:
bad-2 of stereoweigh, of the reference census SGM over the full range
(the same matcher with one level, census 5x5, 8 paths) and of OpenCV 3WAY
with its holes counted as errors; the targets are at most 1.1 x the
reference and never above 3WAY.
"""

from __future__ import annotations

import argparse
import json
import math
import secrets

import cv2
import numpy as np

from common import OUT, ROOT, run_ours, run_opencv
from stereoweigh.sim.hard_pairs import KINDS, hard_pair
from stereoweigh.sim.stereo_pair import render_pair, terrain
from stereoweigh.stereo.metrics import score
from stereoweigh.stereo.pfm import read_pfm, write_pfm

MIDDLEBURY = ["cones", "teddy", "tsukuba", "venus"]
SYN_W, SYN_H = 1456, 1088


def synthetic_pair():
    d = OUT / "syn1456-24-120"
    d.mkdir(parents=True, exist_ok=True)
    if not (d / "gt.pfm").exists():
        print("rendering the 1.6 MP synthetic pair (once, cached in build/bench) ...", flush=True)
        left, right, gt = render_pair(SYN_W, SYN_H, terrain(SYN_W, SYN_H, 24.0, 120.0), seed=3, gain_right=1.03)
        cv2.imwrite(str(d / "left.png"), left)
        cv2.imwrite(str(d / "right.png"), right)
        write_pfm(d / "gt.pfm", gt)
    gt = read_pfm(d / "gt.pfm")
    visible = (np.arange(gt.shape[1])[None, :] - gt) >= 0  # seen by the right camera
    return d / "left.png", d / "right.png", gt, visible


FULL_RANGE_CENSUS_SGM = ("--levels", "1", "--census", "5x5", "--paths", "8")


def hard_pair_dir(kind, seed):
    d = OUT / "hard" / f"{kind}-{seed}"
    if not (d / "gt.pfm").exists():
        d.mkdir(parents=True, exist_ok=True)
        p = hard_pair(kind, seed)
        cv2.imwrite(str(d / "left.png"), p.left)
        cv2.imwrite(str(d / "right.png"), p.right)
        write_pfm(d / "gt.pfm", np.where(p.occluded, np.inf, p.gt).astype(np.float32))  # +inf: not evaluated
        (d / "ndisp").write_text(str(p.ndisp))
    return d, read_pfm(d / "gt.pfm"), int((d / "ndisp").read_text())


def hard_pairs(seeds, threads):
    """bad-2 of the three matchers on each hard pair; the verdicts of the targets."""
    rows = []
    for seed in seeds:
        for kind in KINDS:
            d, gt, nd = hard_pair_dir(kind, seed)
            bad2 = {}
            for name, extra in (("stereoweigh", ()), ("stereoweigh --recover", ("--recover",)),
                                ("census SGM full range", FULL_RANGE_CENSUS_SGM)):
                run_ours(d / "left.png", d / "right.png", d / "out.pfm", nd - 1, threads, 1, extra)
                bad2[name] = 100 * score(read_pfm(d / "out.pfm"), gt).bad2
            run_opencv(d / "left.png", d / "right.png", d / "out.pfm", "3WAY", nd, threads, 1)
            bad2["OpenCV 3WAY"] = 100 * score(read_pfm(d / "out.pfm"), gt).bad2
            rows.append((kind, seed, bad2))
    return rows


def print_hard_pairs(rows):
    print("\nhard pairs (640x480, bad-2 % on the pixels the right camera sees, holes counted as errors):\n")
    print("| pair | seed | stereoweigh | x reference | --recover | x reference | census SGM full range | OpenCV 3WAY |")
    print("|---|---|---|---|---|---|---|---|")
    met = {"stereoweigh": 0, "stereoweigh --recover": 0}
    for kind, seed, b in rows:
        ref, cv = b["census SGM full range"], b["OpenCV 3WAY"]
        cells = []
        for name in met:
            ok = b[name] <= 1.1 * ref and b[name] <= cv
            met[name] += ok
            cells.append(f"{b[name]:.2f} | {b[name] / max(ref, 1e-9):.2f}{'' if ok else ' MISSED'}")
        print(f"| {kind} | {seed} | {' | '.join(cells)} | {ref:.2f} | {cv:.2f} |")
    for name, n in met.items():
        print(f"{name}: targets met on {n} of {len(rows)} hard pairs (bad-2 <= 1.1 x the reference and <= 3WAY)")


def row(name, matcher, t, rss, sc, w, h, ndisp):
    return {"pair": name, "matcher": matcher, "time_s": t, "rss_mb": rss / 1024, "mde_s": w * h * ndisp / t / 1e6,
            **sc.as_dict()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="Middlebury only")
    ap.add_argument("--hard-seeds", type=int, nargs="*", default=None,
                    help="seeds of the hard pairs (default: two drawn at run time)")
    ap.add_argument("--hard-only", action="store_true", help="only the hard pairs")
    ap.add_argument("--rounds", type=int, default=3,
                    help="1.6 MP pair: rounds of stereoweigh then 3WAY, for the ratio's spread")
    a = ap.parse_args()
    seeds = a.hard_seeds if a.hard_seeds is not None else [secrets.randbelow(2**31) for _ in range(2)]
    print(f"hard pair seeds: --hard-seeds {' '.join(map(str, seeds))}", flush=True)
    hard = hard_pairs(seeds, a.threads)
    if a.hard_only:
        print_hard_pairs(hard)
        return
    results = []
    pairs = []
    for s in MIDDLEBURY:
        d = ROOT / "tests" / "data" / "middlebury" / s
        nd = json.loads((d / "meta.json").read_text())["ndisp"]
        n16 = int(math.ceil(nd / 16) * 16)  # OpenCV wants a multiple of 16; the same range for all
        gt = read_pfm(d / "gt.pfm")
        mask = cv2.imread(str(d / "nonocc.png"), cv2.IMREAD_GRAYSCALE) == 255
        pairs.append((s, d / "left.png", d / "right.png", gt, mask, n16))
    if not a.quick:
        l, r, gt, vis = synthetic_pair()
        pairs.append(("syn1456 D=256", l, r, gt, vis, 256))
    for name, l, r, gt, mask, nd in pairs:
        h, w = gt.shape
        out = OUT / "ours.pfm"
        t, rss, stages = run_ours(l, r, out, nd - 1, a.threads, a.runs)
        results.append(row(name, "stereoweigh", t, rss, score(read_pfm(out), gt, mask), w, h, nd))
        results[-1]["stages"] = stages
        for mode in ["3WAY", "HH4"]:
            out = OUT / f"cv_{mode}.pfm"
            t, rss, _ = run_opencv(l, r, out, mode, nd, a.threads, a.runs)
            results.append(row(name, f"OpenCV {mode}", t, rss, score(read_pfm(out), gt, mask), w, h, nd))
    if not a.quick:
        # The machine's speed drifts over minutes: alternate the two matchers
        # and report the ratio of each round, measured seconds apart.
        l, r, gt, vis = synthetic_pair()
        ratios = []
        for _ in range(a.rounds):
            t_ours, _, _ = run_ours(l, r, OUT / "ours.pfm", 255, a.threads, a.runs)
            t_cv, _, _ = run_opencv(l, r, OUT / "cv_3WAY.pfm", "3WAY", 256, a.threads, a.runs)
            ratios.append((t_ours, t_cv))
        # Growth with the range, alternating D=128 and D=512 for the same
        # reason; the table shows the first round.
        growth = []
        for i in range(a.rounds):
            times = {}
            for nd in (128, 512):
                out = OUT / "ours.pfm"
                t, rss, _ = run_ours(l, r, out, nd - 1, a.threads, a.runs)
                times[nd] = t
                if i == 0:
                    results.append(row(f"syn1456 D={nd}", "stereoweigh", t, rss, score(read_pfm(out), gt, vis),
                                       SYN_W, SYN_H, nd))
            growth.append(times[512] / times[128])

    print(f"\nstereoweigh vs OpenCV StereoSGBM, {a.threads} threads each, median of {a.runs} runs "
          f"(time of the compute only; RSS = peak of the whole process)\n")
    hdr = "| pair | matcher | time ms | x OpenCV 3WAY | peak RSS MB | MDE/s | bad-1 % | bad-2 % | MAE px | density % |"
    print(hdr)
    print("|" + "---|" * hdr.count("|")[:-1] if False else "|---|---|---|---|---|---|---|---|---|---|")
    ref = {x["pair"]: x["time_s"] for x in results if x["matcher"] == "OpenCV 3WAY"}
    for x in results:
        speed = f"{ref[x['pair']] / x['time_s']:.2f}" if x["pair"] in ref else "-"
        print(f"| {x['pair']} | {x['matcher']} | {1000 * x['time_s']:.1f} | {speed} | {x['rss_mb']:.0f} | "
              f"{x['mde_s']:.0f} | {x['bad1_pct']:.2f} | {x['bad2_pct']:.2f} | {x['mae_px']:.3f} | {x['density_pct']:.1f} |")
    if not a.quick:
        gs = sorted(growth)
        print(f"\ngrowth 1.6 MP: time(D=512) / time(D=128), {a.rounds} alternating rounds: "
              + ", ".join(f"{g:.2f}" for g in growth) + f"; median {gs[len(gs) // 2]:.2f} (at most 1.3)")
    if not a.quick:
        print(f"\n1.6 MP, D=256, {a.rounds} more rounds of stereoweigh then OpenCV 3WAY (median of {a.runs} each):")
        for t_ours, t_cv in ratios:
            print(f"  stereoweigh {1000 * t_ours:.1f} ms, 3WAY {1000 * t_cv:.1f} ms: {t_cv / t_ours:.2f}x")
        rs = sorted(t_cv / t_ours for t_ours, t_cv in ratios)
        print(f"  ratio: median {rs[len(rs) // 2]:.2f}x, range {rs[0]:.2f}-{rs[-1]:.2f}x (target 5x)")
    ours = next((x for x in results if x["pair"] == "syn1456 D=256" and x["matcher"] == "stereoweigh"), None)
    if ours:
        print("stages of the last stereoweigh run at 1.6 MP, D=256 (ms): " +
              ", ".join(f"{k} {v}" for k, v in ours["stages"]))
    print_hard_pairs(hard)
    (OUT / "disparity.json").write_text(json.dumps({"pairs": results, "hard": hard}, indent=1))
    print(f"\nresults: {OUT / 'disparity.json'}")


if __name__ == "__main__":
    main()
