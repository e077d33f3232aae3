#!/usr/bin/env python3
"""Within-class check of the pooled trend: per class, pass rate of the objects farther than the
class's median CD minus that of the nearer half; the n-weighted mean over classes, 95 % cluster
bootstrap over frames (1000 resamples, seed 7). Removes the between-class confound of the pooled slope."""
import json, random, statistics, sys
d = json.load(open(sys.argv[1]))
objs = []  # (category, frame, cd, pass)
for e in d['accuracy']['entries']:
    if e['aug'] != 'nonlinear' or e['category'] == 'all': continue
    p = e['per_object']
    for cd, fr, ok in zip(p['chamfer'], p['frame'], p['pass']):
        objs.append((e['category'], fr, cd, ok))
def stat(sample):
    cats = {}
    for c, fr, cd, ok in sample: cats.setdefault(c, []).append((cd, ok))
    num = den = 0.0; per = {}
    for c, v in cats.items():
        m = statistics.median(x for x, _ in v)
        near = [ok for x, ok in v if x <= m]; far = [ok for x, ok in v if x > m]
        if not near or not far: continue
        diff = sum(far) / len(far) - sum(near) / len(near)
        per[c] = (diff, len(near), len(far)); num += diff * len(v); den += len(v)
    return num / den, per
est, per = stat(objs)
frames = sorted({fr for _, fr, _, _ in objs}); by = {}
for o in objs: by.setdefault(o[1], []).append(o)
rng = random.Random(7); bs = []; bsc = {c: [] for c in per}
for _ in range(1000):
    s = [o for fr in (rng.choice(frames) for _ in frames) for o in by[fr]]
    v, pc = stat(s); bs.append(v)
    for c in pc: bsc[c].append(pc[c][0])
bs.sort(); q = lambda a: (a[int(0.025 * len(a))], a[int(0.975 * len(a)) - 1])
print(f'within-class far-minus-near pass rate (points): {100*est:.1f} [{100*q(bs)[0]:.1f}, {100*q(bs)[1]:.1f}], share < 0: {sum(x < 0 for x in bs)/len(bs):.3f}')
for c, (diff, nn, nf) in sorted(per.items()):
    b = sorted(bsc[c]); lo, hi = q(b)
    print(f'  {c:7s} near {nn:2d} far {nf:2d}: {100*diff:+.1f} [{100*lo:+.1f}, {100*hi:+.1f}]')
