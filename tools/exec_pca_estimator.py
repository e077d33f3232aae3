#!/usr/bin/env python3
"""rbpsim exec: estimator example: a box from the centroid and PCA of the points."""
import json, sys
import numpy as np

for line in sys.stdin:  # one request per object, one answer per request
    req = json.loads(line)
    p = np.asarray(req["points"], dtype=np.float64)  # N x 3, metres, camera frame
    if len(p) < 10:
        print(json.dumps({"id": req["id"], "failure": f"too few points ({len(p)})"}), flush=True)
        continue
    c = p.mean(axis=0)
    _, axes = np.linalg.eigh(np.cov((p - c).T))  # columns, ascending variance
    R = axes[:, [1, 2, 0]]  # object y (NOCS up) along the longest axis
    if np.linalg.det(R) < 0:
        R[:, 0] = -R[:, 0]  # a rotation, not a reflection
    q = (p - c) @ R  # the points in the box frame
    lo, hi = q.min(axis=0), q.max(axis=0)
    t = c + R @ ((lo + hi) / 2)  # the box centre, back in the camera frame
    print(json.dumps({"id": req["id"], "R": R.tolist(), "t": t.tolist(),
                      "s": (hi - lo).tolist(), "score": 1.0}), flush=True)
