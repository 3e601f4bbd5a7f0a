"""OpenCV StereoSGBM as the peer: the matcher a user would otherwise pick.

Run as its own process so its peak memory is measured like ours. Prints one
JSON line: compute times (s), resident memory before the first compute and
at the end (KB), and writes the last disparity as PFM (+inf = invalid).
"""

import json
import resource
import sys
import time

import cv2
import numpy as np

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[2] / "host" / "src"))
from stereoweigh.stereo.pfm import write_pfm  # noqa: E402

MODES = {"3WAY": cv2.STEREO_SGBM_MODE_SGBM_3WAY, "HH4": cv2.STEREO_SGBM_MODE_HH4,
         "SGBM": cv2.STEREO_SGBM_MODE_SGBM, "HH": cv2.STEREO_SGBM_MODE_HH}


def main():
    left, right, out, mode, ndisp, threads, runs = sys.argv[1:8]
    cv2.setNumThreads(int(threads))
    l = cv2.imread(left, cv2.IMREAD_GRAYSCALE)
    r = cv2.imread(right, cv2.IMREAD_GRAYSCALE)
    b, cn = 5, 1
    # The peer's settings (OpenCV's suggested P1 and P2 for a block of b):
    # P1 = 8 cn b^2, P2 = 32 cn b^2, b = 5, uniqueness 10, speckle 100/2.
    m = cv2.StereoSGBM_create(minDisparity=0, numDisparities=int(ndisp), blockSize=b, P1=8 * cn * b * b,
                              P2=32 * cn * b * b, uniquenessRatio=10, speckleWindowSize=100, speckleRange=2,
                              mode=MODES[mode])
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    times = []
    d = None
    for _ in range(int(runs)):
        t = time.perf_counter()
        d = m.compute(l, r)
        times.append(time.perf_counter() - t)
    disp = d.astype(np.float32) / 16.0
    disp[d < 0] = np.inf
    write_pfm(out, disp)
    print(json.dumps({"times": times, "rss_before_kb": rss0,
                      "rss_peak_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))


if __name__ == "__main__":
    main()
