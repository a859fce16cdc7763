"""The marker tracker a competent user would write instead of monocap, in Python with OpenCV.

cv2.VideoCapture -> per-pixel max channel -> fixed threshold -> connectedComponentsWithStats
-> greedy nearest-neighbour matching of this frame's blobs to the previous frame's marker
positions. Colour is not used (the usual first script thresholds brightness only).

Initialisation: the markers' positions in frame 0 are taken from the renderer's ground truth
(gt_tracks.csv, frame 0 rows), each snapped to its nearest blob. This is the most generous
start the baseline can get (a real user would click the markers once), so every error the
baseline makes afterwards is its tracking's, not its labelling's.

Writes a tracks CSV in monocap's tracks.csv layout (frame,time_s,marker,x,y,state) with the
states tracked / predicted (not matched for up to PREDICT_FRAMES frames, position held) / lost.
Prints one JSON line: frames, seconds (decode + track + write, without the Python start-up),
frames_per_second, opencv version, threads.

usage: python3 benches/opencv_pipeline.py VIDEO --truth gt_tracks.csv --out tracks.csv [--threads N]
"""
import argparse
import csv
import json
import sys
import time

import cv2
import numpy as np

# Markers are near-saturated colours in a dim room (the body is well under 100): half-way.
THRESHOLD = 128
# Blobs smaller than this (pixels) are noise speckles, not markers.
MIN_AREA = 4
# A blob further than this from a marker's previous position is not that marker (pixels);
# generous, since the fastest scene moves ~250 px in one frame at its peak.
GATE_PX = 120.0
# A marker not matched for this many frames in a row is reported lost.
PREDICT_FRAMES = 10


def read_init(path):
    """Marker names in file order and their frame-0 positions from gt_tracks.csv."""
    names, pos = [], []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if int(row["frame"]) != 0:
                break
            names.append(row["marker"])
            pos.append((float(row["x"]), float(row["y"])))
    if not names:
        sys.exit(f"{path}: no frame-0 rows")
    return names, np.array(pos, dtype=np.float64)


def blobs(frame_bgr):
    """Centroids of the bright connected components (8-connected) of one frame."""
    b, g, r = cv2.split(frame_bgr)
    m = cv2.max(cv2.max(b, g), r)  # a marker is bright in at least one channel
    _, mask = cv2.threshold(m, THRESHOLD, 255, cv2.THRESH_BINARY)
    n, _, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    keep = stats[1:n, cv2.CC_STAT_AREA] >= MIN_AREA
    return centroids[1:n][keep]


def greedy_match(prev, cents, gate):
    """Assigns blobs to markers, nearest pair first; returns blob index per marker or -1."""
    out = np.full(len(prev), -1, dtype=np.int64)
    if len(cents) == 0:
        return out
    d = np.hypot(prev[:, None, 0] - cents[None, :, 0], prev[:, None, 1] - cents[None, :, 1])
    order = np.argsort(d, axis=None)
    used_m = np.zeros(len(prev), dtype=bool)
    used_b = np.zeros(len(cents), dtype=bool)
    for flat in order:
        mi, bi = divmod(int(flat), len(cents))
        if d[mi, bi] > gate:
            break
        if used_m[mi] or used_b[bi]:
            continue
        used_m[mi] = used_b[bi] = True
        out[mi] = bi
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("video")
    ap.add_argument("--truth", required=True, help="gt_tracks.csv (frame 0 initialises)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args()
    cv2.setNumThreads(a.threads)
    names, pos = read_init(a.truth)

    t0 = time.perf_counter()
    cap = cv2.VideoCapture(a.video)
    if not cap.isOpened():
        sys.exit(f"{a.video}: cannot open")
    fps = cap.get(cv2.CAP_PROP_FPS) or 25.0
    misses = np.zeros(len(names), dtype=np.int64)
    rows = ["frame,time_s,marker,x,y,state\n"]
    frame = 0
    while True:
        ok, img = cap.read()
        if not ok:
            break
        cents = blobs(img)
        # Frame 0: snap the given positions to the nearest blobs (any distance).
        match = greedy_match(pos, cents, GATE_PX if frame > 0 else 1e9)
        t = frame / fps
        for k, name in enumerate(names):
            if match[k] >= 0:
                pos[k] = cents[match[k]]
                misses[k] = 0
                state = "tracked"
            else:
                misses[k] += 1
                state = "predicted" if misses[k] <= PREDICT_FRAMES else "lost"
            rows.append(f"{frame},{t:.6f},{name},{pos[k, 0]:.4f},{pos[k, 1]:.4f},{state}\n")
        frame += 1
    cap.release()
    with open(a.out, "w") as f:
        f.writelines(rows)
    secs = time.perf_counter() - t0
    print(json.dumps({
        "frames": frame,
        "seconds": secs,
        "frames_per_second": frame / secs if secs > 0 else 0.0,
        "opencv": cv2.__version__,
        "threads": a.threads,
    }))


if __name__ == "__main__":
    main()
