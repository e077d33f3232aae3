#!/usr/bin/env python3
"""Issue 14 ablation tables from eval folders (rbpsim eval) and regress.json files.

usage: tables.py EVAL_ROOT OUT_DIR
EVAL_ROOT holds <model>-<suite>/ eval folders (metrics.json, records.jsonl) and
<run>-vs-<baseline>-<suite>/regress.json (rbpsim regress --confidence 0.95).
Writes OUT_DIR/results.json, results.csv and prints the markdown tables.

Per class, NOCS APs on ~100 objects are too coarse for a paired test, so the
per-class comparison uses each object's pass/fail against its own ground truth
(the quantity regress's "objects lost / gained" counts): pass rates and their
paired differences with a 95 % bootstrap over frames (objects of a frame share
camera, noise and occluder; the same frames are drawn for both models).
"""
import csv
import json
import os
import random
import sys

MODELS = ["S1", "E5", "E6", "E7", "SHIP"]
SUITES = ["heldout", "meshes"]
METRICS = ["IoU50", "IoU75", "5deg2cm", "5deg5cm", "10deg2cm", "10deg5cm"]  # the paper's Tab. 3 columns + IoU50
CLASSES = ["bottle", "bowl", "camera", "can", "laptop", "mug"]
PAIRS = [("E6", "E5"), ("E7", "E6"), ("E7", "E5"), ("E5", "S1"), ("E6", "S1"), ("E7", "S1")]
DRAWS = 2000


def passes(rec, metric):
    """One object at a metric's thresholds (undetected or failed objects fail)."""
    e = rec.get("errors")
    if rec.get("failure") is not None or not e:
        return 0
    if metric == "IoU50":
        return int(e["iou_legacy"] >= 0.5)
    if metric == "10deg5cm":
        return int(e["rotation_deg"] <= 10 and e["translation_cm"] <= 5)
    if metric == "5deg5cm":
        return int(e["rotation_deg"] <= 5 and e["translation_cm"] <= 5)
    raise ValueError(metric)


def load_records(path):
    by_key = {}
    with open(path) as f:
        for line in f:
            r = json.loads(line)
            by_key[(r["frame"], r["instance"])] = r
    return by_key


def paired_class_diff(run, base, cls, metric, rng):
    keys = [k for k in base if base[k]["category"] == cls and k in run]
    frames = sorted({k[0] for k in keys})
    per_frame = {f: [0, 0, 0] for f in frames}  # run passes, base passes, objects
    for k in keys:
        p = per_frame[k[0]]
        p[0] += passes(run[k], metric)
        p[1] += passes(base[k], metric)
        p[2] += 1
    def diff(sample):
        a = sum(per_frame[f][0] for f in sample)
        b = sum(per_frame[f][1] for f in sample)
        n = sum(per_frame[f][2] for f in sample)
        return 100.0 * (a - b) / n if n else 0.0
    point = diff(frames)
    boots = sorted(diff([rng.choice(frames) for _ in frames]) for _ in range(DRAWS))
    return point, boots[int(0.025 * DRAWS)], boots[int(0.975 * DRAWS) - 1], len(keys)


def main():
    root, out = sys.argv[1], sys.argv[2]
    rng = random.Random(14)
    result = {"models": {}, "pairs": [], "per_class": []}
    for s in SUITES:
        for m in MODELS:
            d = os.path.join(root, f"{m}-{s}")
            if not os.path.exists(os.path.join(d, "metrics.json")):
                continue
            mj = json.load(open(os.path.join(d, "metrics.json")))
            o = mj["overall"]
            row = {k: o["percent"][k] for k in METRICS}
            row["median_rot_deg"] = o["errors"]["rotation_deg"]["median"]
            row["median_trans_cm"] = o["errors"]["translation_cm"]["median"]
            row["objects"] = o["counts"]["objects"]
            row["frames"] = mj["run"]["num_frames"]
            row["per_class"] = {c: {k: v["percent"][k] for k, v in [(c, mj["per_class"][c])]
                                    for k in METRICS} for c in CLASSES if c in mj["per_class"]}
            result["models"][f"{m}-{s}"] = row
        for run, base in PAIRS:
            p = os.path.join(root, f"{run}-vs-{base}-{s}", "regress.json")
            if not os.path.exists(p):
                continue
            rj = json.load(open(p))
            for mt in rj["metrics"]:
                if mt["name"] in METRICS:
                    result["pairs"].append({"suite": s, "run": run, "baseline": base,
                                            "metric": mt["name"], "difference": mt["difference"],
                                            "ci95": mt["ci"], "p_worse": mt["p_worse"],
                                            "p_better": mt["p_better"]})
        recs = {}
        for m in MODELS:
            p = os.path.join(root, f"{m}-{s}", "records.jsonl")
            if os.path.exists(p):
                recs[m] = load_records(p)
        for run, base in [("E6", "E5"), ("E7", "E6"), ("E7", "E5")]:
            if run not in recs or base not in recs:
                continue
            for c in CLASSES:
                for metric in ["IoU50", "10deg5cm"]:
                    d, lo, hi, n = paired_class_diff(recs[run], recs[base], c, metric, rng)
                    result["per_class"].append({"suite": s, "run": run, "baseline": base,
                                                "class": c, "metric": metric, "objects": n,
                                                "pass_rate_difference": d, "ci95": [lo, hi]})
    os.makedirs(out, exist_ok=True)
    json.dump(result, open(os.path.join(out, "results.json"), "w"), indent=1)
    with open(os.path.join(out, "results.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["suite", "model", "frames", "objects"] + METRICS +
                   ["median_rot_deg", "median_trans_cm"])
        for key, r in result["models"].items():
            m, s = key.split("-")
            w.writerow([s, m, r["frames"], r["objects"]] + [f"{r[k]:.1f}" for k in METRICS] +
                       [f"{r['median_rot_deg']:.2f}", f"{r['median_trans_cm']:.2f}"])
    for s in SUITES:
        print(f"\n{s}\n| model | " + " | ".join(METRICS) + " | median rot ° | median trans cm |")
        print("|---" * (len(METRICS) + 3) + "|")
        for m in MODELS:
            r = result["models"].get(f"{m}-{s}")
            if r:
                print(f"| {m} | " + " | ".join(f"{r[k]:.1f}" for k in METRICS) +
                      f" | {r['median_rot_deg']:.2f} | {r['median_trans_cm']:.2f} |")
        print("\n| run − baseline | " + " | ".join(METRICS) + " |")
        print("|---" * (len(METRICS) + 1) + "|")
        for run, base in PAIRS:
            cells = []
            for k in METRICS:
                p = [q for q in result["pairs"] if q["suite"] == s and q["run"] == run and
                     q["baseline"] == base and q["metric"] == k]
                cells.append(f"{p[0]['difference']:+.1f} [{p[0]['ci95'][0]:+.1f}, "
                             f"{p[0]['ci95'][1]:+.1f}]" if p else "")
            if any(cells):
                print(f"| {run} − {base} | " + " | ".join(cells) + " |")
        print("\n| class | metric | E6 − E5 | E7 − E6 | E7 − E5 |")
        print("|---|---|---|---|---|")
        for c in CLASSES:
            for metric in ["IoU50", "10deg5cm"]:
                cells = []
                for run, base in [("E6", "E5"), ("E7", "E6"), ("E7", "E5")]:
                    p = [q for q in result["per_class"] if q["suite"] == s and q["run"] == run
                         and q["baseline"] == base and q["class"] == c and q["metric"] == metric]
                    cells.append(f"{p[0]['pass_rate_difference']:+.1f} [{p[0]['ci95'][0]:+.1f}, "
                                 f"{p[0]['ci95'][1]:+.1f}]" if p else "")
                if any(cells):
                    print(f"| {c} | {metric} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
