"""OpenCV baseline for monocap-track's detection bench: the same 720x576 RGB frame, thresholded
on the per-pixel maximum channel and labelled with connectedComponentsWithStats (8-connected).

usage: python3 opencv_baseline.py FRAME.rgb WIDTH HEIGHT
"""
import sys
import time

import cv2
import numpy as np


def main():
    path, w, h = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    rgb = np.fromfile(path, dtype=np.uint8).reshape(h, w, 3)
    cv2.setNumThreads(1)

    def once():
        r, g, b = cv2.split(rgb)
        m = cv2.max(cv2.max(r, g), b)  # at least one channel above the threshold
        _, mask = cv2.threshold(m, 128, 255, cv2.THRESH_BINARY)
        return cv2.connectedComponentsWithStats(mask, connectivity=8)

    n = once()[0] - 1
    reps = 2000
    t0 = time.perf_counter()
    for _ in range(reps):
        once()
    dt = (time.perf_counter() - t0) / reps
    # Threshold + labelling only (the max-channel reduction done once outside the loop).
    r, g, b = cv2.split(rgb)
    m = cv2.max(cv2.max(r, g), b)
    t0 = time.perf_counter()
    for _ in range(reps):
        _, mask = cv2.threshold(m, 128, 255, cv2.THRESH_BINARY)
        cv2.connectedComponentsWithStats(mask, connectivity=8)
    dt2 = (time.perf_counter() - t0) / reps
    print(f"opencv {cv2.__version__} (1 thread): {n} blobs; max-channel + threshold + "
          f"connectedComponentsWithStats {1.0 / dt:.0f} frames/s; threshold + components only "
          f"{1.0 / dt2:.0f} frames/s")


if __name__ == "__main__":
    main()
