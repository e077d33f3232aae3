#!/usr/bin/env python3
"""Builds reports/coverage/summary.json and tables.md from the cov19 coverage.json outputs
(same structure as the committed ones: breaking-point axes as in coverage.json, with the
per-round list reduced to its count and each axis's seconds added; accuracy entries of --aug nonlinear)."""
import json, sys, os
if len(sys.argv) != 3: sys.exit('usage: make_summary.py OUT_DIR REPORT_DIR  (OUT_DIR holds rbp_bp, icp_bp, lid, acc[, *640])')
O, R = sys.argv[1], sys.argv[2]

def bp(run, extra=None):
    d = json.load(open(f'{O}/{run}/coverage.json'))
    b = d['breaking_points']
    axes = []
    for a in b['axes']:
        a = dict(a)
        a['rounds'] = len(a['rounds']) if isinstance(a['rounds'], list) else a['rounds']
        a['seconds'] = d['timing_s']['breaking_points'][a['label']]
        axes.append(a)
    out = {'estimator': b['estimator'], 'test_suite': d['test_suite'], 'seed': d['seed'],
           'total_s': d['timing_s']['total'], 'axes': axes}
    if extra: out = {**{k: out[k] for k in ('estimator',)}, **extra, **{k: out[k] for k in out if k != 'estimator'}}
    return out

S = {'breaking_points': {}, 'breaking_points_640': {}}
for top, sfx in (('breaking_points', ''), ('breaking_points_640', '640')):
    for key, run, extra in (('rbp', 'rbp_bp', None), ('icp', 'icp_bp', None), ('rbp_lid_iou50', 'lid', {'metric': 'IoU50'})):
        if os.path.exists(f'{O}/{run}{sfx}/coverage.json'):
            S[top][key] = bp(run + sfx, extra)
if not S['breaking_points_640']: del S['breaking_points_640']
if os.path.exists(f'{O}/acc/coverage.json'):
    d = json.load(open(f'{O}/acc/coverage.json'))
    acc = d['accuracy']
    import math, statistics
    ent = []
    for e in acc['entries']:
        if e['aug'] != 'nonlinear': continue
        t_ = e['trend']; cd = e['per_object']['chamfer']
        f = lambda x: 1 / (1 + math.exp(-(t_['intercept'] + t_['slope'] * x)))
        ent.append({'aug': e['aug'], 'category': e['category'], 'undetected': e['undetected'], 'n': t_['n'],
                    'passes': t_['passes'], 'clusters': t_['clusters'], 'intercept': t_['intercept'],
                    'slope': t_['slope'], 'slope_interval': t_['slope_interval'],
                    'share_slope_negative': t_['share_slope_negative'], 'bins': t_['bins'],
                    'cd_range': [min(cd), max(cd)], 'median_cd': statistics.median(cd),
                    'fitted_min_cd': f(min(cd)), 'fitted_max_cd': f(max(cd))})
    t = dict(d['timing_s']); t['accuracy'] = acc.get('timing_s', t.get('accuracy'))
    S['accuracy'] = {'estimator': acc['estimator'], 'metric': acc['metric'], 'test_suite': d['test_suite'],
                     'references': d['references'], 'trend_method': acc['trend_method'],
                     'timing_s': {k: v for k, v in t.items() if k != 'breaking_points'}, 'entries': ent}
json.dump(S, open(f'{R}/summary.json', 'w'), indent=1, sort_keys=False)
open(f'{R}/summary.json', 'a').write('\n')

def g(x): return 'beyond end' if x is None else f'{x:#.3g}'.rstrip('.')
def ap(m): return f"{m['metric']:.1f} [{m['lo']:.1f}, {m['hi']:.1f}]"
L = []
def bptable(key, title, top='breaking_points'):
    s = S.get(top, {}).get(key)
    if not s: return
    L.append(f'\n### {title}\n')
    met = s['axes'][0]['metric']
    L.append(f'| axis | baseline at | baseline {met} AP [95%] | target | breaking point | 95% interval | drop at end [95%] | frames | rounds | stopped | s |')
    L.append('|---|---|---|---|---|---|---|---|---|---|---|')
    for a in s['axes']:
        if a['categorical']:
            v = a['values']; at = v[0]
            brk = f"{v[1]} breaks" if a['found'] else f"{v[1]} does not break"; iv = ''
        else:
            at = f"{a['inside']:g}"
            brk = g(a['estimate']) if a['found'] else f"none up to {a['end']:g}"
            iv = f"[{g(a['interval'][0])}, {g(a['interval'][1])}]"
        de = a['drop_at_end_interval']
        L.append(f"| {a['label']} | {at} | {ap(a['baseline'])} | {a['target']:.1f} | {brk} | {iv} | "
                 f"{a['drop_at_end']:.1f} [{de[0]:.1f}, {de[1]:.1f}] | {a['frames']} | {a['rounds']} | {a['stop']} | {a['seconds']:.0f} |")
bptable('rbp', 'rbp:assets/models/rbp_cpu/model.ckpt (stage 2, step 1,100), --max-frames 192')
bptable('icp', 'icp, --max-frames 192')
if 'accuracy' in S:
    a = S['accuracy']
    L.append(f"\n### Accuracy against coverage ({a['estimator']}, {a['test_suite']}, K = {a['references']}, aug nonlinear)\n")
    L.append(f"| class | objects | pass {a['metric']} | median CD | slope per 0.01 CD [95%] | P(slope<0) | fitted at min CD | at max CD |")
    L.append('|---|---|---|---|---|---|---|---|')
    for e in a['entries']:
        si = e['slope_interval']
        L.append(f"| {e['category']} | {e['n']} | {100*e['passes']/e['n']:.1f}% | {e['median_cd']:.4f} | "
                 f"{e['slope']*0.01:.2f} [{si[0]*0.01:.2f}, {si[1]*0.01:.2f}] | {e['share_slope_negative']:.3f} | "
                 f"{100*e['fitted_min_cd']:.1f}% (CD {e['cd_range'][0]:.4f}) | {100*e['fitted_max_cd']:.1f}% (CD {e['cd_range'][1]:.4f}) |")
if 'rbp_lid_iou50' in S['breaking_points']:
    bptable('rbp_lid_iou50', 'rbp, lid angle with IoU50 (category laptop), --max-frames 192')
bptable('rbp', 'rbp, --max-frames 640', 'breaking_points_640')
bptable('icp', 'icp, --max-frames 640', 'breaking_points_640')
bptable('rbp_lid_iou50', 'rbp, lid angle with IoU50 (category laptop), --max-frames 640', 'breaking_points_640')
open(f'{R}/tables.md', 'w').write('\n'.join(L).lstrip('\n') + '\n')
