#!/usr/bin/python3
"""rbpsim's NOCS metrics against the official RBP-Pose evaluation.

Draws random ground truth and predictions (numpy, seeded), runs the official
compute_degree_cm_mAP of a copy of lolrudy/RBP_Pose that the user fetched
(evaluation/eval_utils_cass.py; nothing of it is in this repository), writes
both into a fixture in the format of tests/eval/data/official_agreement.json
and, with --test, runs rbpsim's Summarize on it through
eval/official_agreement_test (RBPSIM_AGREEMENT_FIXTURE=<fixture>), which
compares every per-class and mean number and prints the largest difference.

    git clone https://github.com/lolrudy/RBP_Pose /tmp/RBP_Pose   # adf0741 was used
    /usr/bin/python3 tools/official_agreement.py --official /tmp/RBP_Pose \
        --frames 2000 --seed 2026 --out /tmp/agreement.json \
        --test build/tests/eval/eval_official_agreement_test

Without the official copy it prints SKIP and exits 77 (CTest's skip code).
Needs only numpy: the official file's imports of cv2, matplotlib, scipy, skimage
and tqdm are stubbed (none of them is used by compute_degree_cm_mAP's numbers).

What is drawn (per image, 1-5 objects of random classes; mugs with and without
a visible handle): ground truth R (uniform), t (x, y in +-0.3 m, z 0.5-1.3 m),
metric size (a per-class base size times exp(N(0, 0.15)) per axis), given to
the official code as sRT with NOCS scales (size / |size|) as in its data;
predictions as RT + metric sizes with a noise level per object from {0.3, 1, 3}:
rotation by |N(0, 6 deg x level)| about a random axis, translation N(0, 1.2 cm
x level) per axis, size x exp(N(0, 0.06 x level)) per axis, score U(0, 1);
6 % of objects get no prediction, and same-class predictions in an image are
swapped 30 % of the time so that matching must cross objects. All numbers are
rounded to 1e-7 before either side sees them.

"official_legacy" is the official code as published. "official_true" is the
official matching and AP code run again with compute_3d_iou_new's box overlap
replaced by an exact oriented-box IoU written here in numpy (independent of
rbpsim's C++ one); rbpsim's IoU*_true must reproduce it.
"""

import argparse
import importlib.util
import json
import math
import os
import re
import subprocess
import sys
import types

import numpy as np

SYNSET = ['BG', 'bottle', 'bowl', 'camera', 'can', 'laptop', 'mug']
# eval_precise grids of RBP-Pose evaluation/evaluate.py.
DEGREES = list(range(0, 61, 1))
SHIFTS = [i / 2 for i in range(21)]
IOUS = [i / 100 for i in range(101)]
# Rough metric sizes (m) per class, x y z, NOCS frame (y up).
BASE_SIZE = {1: (0.08, 0.22, 0.08), 2: (0.17, 0.08, 0.17), 3: (0.12, 0.09, 0.10),
             4: (0.07, 0.12, 0.07), 5: (0.35, 0.20, 0.27), 6: (0.13, 0.10, 0.09)}
SKIP = 77


# ---- the official code, imported with its unused imports stubbed -------------

class _Anything:
    """Stands in for cv2, matplotlib.pyplot, ...: every attribute and call is itself."""

    def __getattr__(self, name):
        return self

    def __call__(self, *args, **kwargs):
        return self


def load_official(root):
    path = os.path.join(root, 'evaluation', 'eval_utils_cass.py')
    for name in ['cv2', 'matplotlib', 'matplotlib.pyplot', 'scipy', 'scipy.misc', 'skimage',
                 'skimage.color']:
        if name not in sys.modules:
            sys.modules[name] = _Anything()
    if 'tqdm' not in sys.modules:
        tqdm = types.ModuleType('tqdm')
        tqdm.tqdm = lambda iterable, *args, **kwargs: iterable
        sys.modules['tqdm'] = tqdm
    spec = importlib.util.spec_from_file_location('eval_utils_cass', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# ---- random objects -----------------------------------------------------------

def random_rotation(rng):
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def axis_angle(axis, angle):
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def r7(a):
    return np.round(np.asarray(a, dtype=np.float64), 7)


def draw_objects(frames, seed):
    rng = np.random.default_rng(seed)
    objects = []
    for frame in range(frames):
        image = []
        for instance in range(1, int(rng.integers(1, 6)) + 1):
            class_id = int(rng.integers(1, 7))
            handle = int(rng.random() < 0.6) if class_id == 6 else 1
            size = np.array(BASE_SIZE[class_id]) * np.exp(rng.normal(0, 0.15, 3))
            t = np.array([rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(0.5, 1.3)])
            R = random_rotation(rng)
            pred = None
            if rng.random() >= 0.06:
                level = float(rng.choice([0.3, 1.0, 3.0]))
                angle = abs(rng.normal(0, math.radians(6 * level)))
                pR = axis_angle(rng.normal(size=3), angle) @ R
                pred = {'R': pR, 't': t + rng.normal(0, 0.012 * level, 3),
                        's': size * np.exp(rng.normal(0, 0.06 * level, 3)),
                        'score': float(rng.random())}
            image.append({'frame': frame, 'instance': instance, 'class_id': class_id,
                          'handle': handle, 'gt_R': R, 'gt_t': t, 'gt_s': size, 'pred': pred})
        # Swap same-class predictions so matching must cross objects.
        for a in range(len(image)):
            for b in range(a + 1, len(image)):
                if (image[a]['class_id'] == image[b]['class_id'] and image[a]['pred'] and
                        image[b]['pred'] and rng.random() < 0.3):
                    image[a]['pred'], image[b]['pred'] = image[b]['pred'], image[a]['pred']
        objects += image
    for o in objects:  # what both sides see
        o['gt_R'], o['gt_t'], o['gt_s'] = r7(o['gt_R']), r7(o['gt_t']), r7(o['gt_s'])
        if o['pred']:
            p = o['pred']
            p['R'], p['t'], p['s'], p['score'] = r7(p['R']), r7(p['t']), r7(p['s']), \
                float(r7(p['score']))
    return objects


def official_input(objects):
    """The per-image dicts compute_degree_cm_mAP reads."""
    results = []
    for frame in sorted({o['frame'] for o in objects}):
        image = [o for o in objects if o['frame'] == frame]
        preds = [o['pred'] | {'class_id': o['class_id']} for o in image if o['pred']]
        gt_RTs, gt_scales = [], []
        for o in image:
            scale = np.linalg.norm(o['gt_s'])
            RT = np.eye(4)
            RT[:3, :3] = scale * o['gt_R']
            RT[:3, 3] = o['gt_t']
            gt_RTs.append(RT)
            gt_scales.append(o['gt_s'] / scale)
        pred_RTs = []
        for p in preds:
            RT = np.eye(4)
            RT[:3, :3], RT[:3, 3] = p['R'], p['t']
            pred_RTs.append(RT)
        results.append({
            'gt_class_ids': np.array([o['class_id'] for o in image], dtype=np.int32),
            'gt_RTs': np.array(gt_RTs), 'gt_scales': np.array(gt_scales),
            'gt_handle_visibility': np.array([o['handle'] for o in image]),
            'pred_bboxes': np.ones((len(preds), 4)),  # trim_zeros drops all-zero rows
            'pred_class_ids': np.array([p['class_id'] for p in preds], dtype=np.int32),
            'pred_scales': np.array([p['s'] for p in preds]).reshape(-1, 3),
            'pred_scores': np.array([p['score'] for p in preds]),
            'pred_RTs': np.array(pred_RTs).reshape(-1, 4, 4)})
    return results


# ---- exact oriented-box IoU (for "official_true") -----------------------------

def _box(RT, scales):
    """Linear part M (unit cube [-1/2, 1/2]^3 -> box) and centre."""
    return RT[:3, :3] @ np.diag(scales), RT[:3, 3]


def _faces(M, c):
    """The 6 faces of a box as quads, counter-clockwise seen from outside."""
    faces = []
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3
        for sign in (1, -1):
            quad = []
            for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                u = np.zeros(3)
                u[k], u[i], u[j] = 0.5 * sign, 0.5 * a, 0.5 * b * sign
                quad.append(M @ u + c)
            faces.append(quad)
    return faces


def _planes(M, c):
    """Half-spaces n . x <= d of a box (|n| = 1), in the order of _faces."""
    inv = np.linalg.inv(M)
    planes = []
    for k in range(3):
        for sign in (1, -1):
            n = sign * inv[k]
            length = np.linalg.norm(n)
            planes.append((n / length, (0.5 + n @ c) / length))
    return planes


def _clip(polygon, n, d):
    out = []
    for a, b in zip(polygon, polygon[1:] + polygon[:1]):
        da, db = n @ a - d, n @ b - d
        if da <= 0:
            out.append(a)
        if (da < 0 < db) or (db < 0 < da):
            out.append(a + (b - a) * (da / (da - db)))
    return out


def intersection_volume(RT_1, scales_1, RT_2, scales_2):
    """Divergence theorem over the boundary of A n B: A's faces clipped by B, B's by A."""
    A, B = _box(RT_1, scales_1), _box(RT_2, scales_2)
    planes_a, planes_b = _planes(*A), _planes(*B)
    origin = B[1]
    volume = 0.0
    for faces, planes, own in ((_faces(*A), planes_b, None), (_faces(*B), planes_a, planes_b)):
        for f, polygon in enumerate(faces):
            # A face of B in the plane of a face of A with the same outward normal
            # bounds the same part of A n B as that face: count it once.
            if own and any(np.abs(own[f][0] - n).max() < 1e-12 and abs(own[f][1] - d) < 1e-12
                           for n, d in planes):
                continue
            for n, d in planes:
                polygon = _clip(polygon, n, d)
                if len(polygon) < 3:
                    break
            if len(polygon) < 3:
                continue
            p = [q - origin for q in polygon]
            for a, b in zip(p[1:-1], p[2:]):
                volume += p[0] @ np.cross(a, b) / 6.0
    return max(volume, 0.0)


def exact_iou(RT_1, RT_2, scales_1, scales_2):
    inter = intersection_volume(RT_1, scales_1, RT_2, scales_2)
    v1 = abs(np.linalg.det(_box(RT_1, scales_1)[0]))
    v2 = abs(np.linalg.det(_box(RT_2, scales_2)[0]))
    return inter / (v1 + v2 - inter)


def compute_3d_iou_exact(RT_1, RT_2, scales_1, scales_2, handle_visibility, class_name_1,
                         class_name_2):
    """compute_3d_iou_new with its symmetry search, exact overlap instead of the amax quirk."""
    if RT_1 is None or RT_2 is None:
        return -1
    if (class_name_1 in ['bottle', 'bowl', 'can'] and class_name_1 == class_name_2) or \
            (class_name_1 == 'mug' and class_name_1 == class_name_2 and handle_visibility == 0):
        best = 0
        for i in range(20):
            theta = 2 * math.pi * i / 20.0
            ry = np.array([[math.cos(theta), 0, math.sin(theta), 0], [0, 1, 0, 0],
                           [-math.sin(theta), 0, math.cos(theta), 0], [0, 0, 0, 1]])
            best = max(best, exact_iou(RT_1 @ ry, RT_2, scales_1, scales_2))
        return best
    return exact_iou(RT_1, RT_2, scales_1, scales_2)


# ---- running both ---------------------------------------------------------------

def run_official(module, results, log_dir):
    iou_aps, pose_aps = module.compute_degree_cm_mAP(
        results, SYNSET, log_dir, DEGREES, SHIFTS, IOUS, iou_pose_thres=0.1,
        use_matches_for_pose=True, plot_figure=False)
    out = {}
    for row, name in list(enumerate(SYNSET))[1:] + [(-1, 'mean')]:
        deg, shift = DEGREES.index, SHIFTS.index
        out[name] = {
            'reported': {
                'iou25': 100 * iou_aps[row, IOUS.index(0.25)],
                'iou50': 100 * iou_aps[row, IOUS.index(0.5)],
                'iou75': 100 * iou_aps[row, IOUS.index(0.75)],
                'deg5_cm2': 100 * pose_aps[row, deg(5), shift(2)],
                'deg5_cm5': 100 * pose_aps[row, deg(5), shift(5)],
                'deg10_cm2': 100 * pose_aps[row, deg(10), shift(2)],
                'deg10_cm5': 100 * pose_aps[row, deg(10), shift(5)],
                'deg10_cm10': 100 * pose_aps[row, deg(10), shift(10)]},
            'ap_iou': iou_aps[row, :].tolist(),
            'ap_degree': pose_aps[row, :, -1].tolist(),  # at 100 cm, degrees + [360]
            'ap_shift': pose_aps[row, -1, :].tolist()}  # at 360 deg, shifts + [100]
    return out


def fixture_objects(objects):
    def plain(o):
        p = o['pred']
        return {'frame': o['frame'], 'instance': o['instance'], 'class_id': o['class_id'],
                'handle': o['handle'], 'gt_R': o['gt_R'].tolist(), 'gt_t': o['gt_t'].tolist(),
                'gt_s': o['gt_s'].tolist(),
                'pred': None if p is None else {'R': p['R'].tolist(), 't': p['t'].tolist(),
                                                's': p['s'].tolist(), 'score': p['score']}}
    return [plain(o) for o in objects]


def official_commit(root):
    """The commit of the official copy when it is a git checkout of its own, else ''."""
    def git(*args):
        try:
            run = subprocess.run(['git', '-C', root] + list(args), capture_output=True, text=True)
        except OSError:
            return ''
        return run.stdout.strip() if run.returncode == 0 else ''
    top = git('rev-parse', '--show-toplevel')
    if not top or os.path.realpath(top) != os.path.realpath(root):
        return ''
    return git('rev-parse', '--short', 'HEAD')


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--official', default=os.environ.get('RBPSIM_OFFICIAL_RBP_POSE', ''),
                        help='a copy of lolrudy/RBP_Pose (default: $RBPSIM_OFFICIAL_RBP_POSE)')
    parser.add_argument('--frames', type=int, default=2000, help='images to draw')
    parser.add_argument('--seed', type=int, default=2026)
    parser.add_argument('--out', required=True, help='fixture JSON to write')
    parser.add_argument('--test', help='eval_official_agreement_test binary to run on it')
    args = parser.parse_args()
    source = os.path.join(args.official, 'evaluation', 'eval_utils_cass.py')
    if not args.official or not os.path.isfile(source):
        print(f'official_agreement: SKIP: no official RBP_Pose copy ({source or "--official"} '
              'not found); fetch github.com/lolrudy/RBP_Pose and pass --official PATH')
        return SKIP
    commit = official_commit(args.official)
    module = load_official(args.official)
    objects = draw_objects(args.frames, args.seed)
    results = official_input(objects)
    log_dir = os.path.dirname(os.path.abspath(args.out))
    legacy = run_official(module, results, log_dir)
    module.compute_3d_iou_new = compute_3d_iou_exact
    true = run_official(module, results, log_dir)
    predictions = sum(o['pred'] is not None for o in objects)
    generator = (f'tools/official_agreement.py --frames {args.frames} --seed {args.seed} '
                 f'(official lolrudy/RBP_Pose {commit or "unknown commit"})')
    doc = {
        'about': 'Random 9-DoF predictions (objects) and the metrics the official RBP-Pose '
                 'evaluation (evaluation/eval_utils_cass.py compute_degree_cm_mAP, eval_precise '
                 'grids, iou_pose_thres=0.1, use_matches_for_pose=True) computes on them: '
                 'official_legacy as published; official_true with compute_3d_iou_new\'s box '
                 'overlap replaced by an exact oriented-box IoU (numpy). Numbers only; written '
                 'by ' + generator + '.',
        'generator': generator,
        'objects': fixture_objects(objects),
        'official_legacy': legacy,
        'official_true': true}
    with open(args.out, 'w') as f:
        json.dump(doc, f)
    print(f'official_agreement: {len(objects)} objects, {predictions} predictions in '
          f'{args.frames} images (seed {args.seed}) -> {args.out}')
    if not args.test:
        return 0
    env = dict(os.environ, RBPSIM_AGREEMENT_FIXTURE=os.path.abspath(args.out))
    run = subprocess.run([args.test], env=env, capture_output=True, text=True)
    diffs = [float(x) for x in re.findall(r'largest difference ([0-9.eE+-]+) points', run.stdout)]
    counts = [int(x) for x in re.findall(r'(\d+) values compared', run.stdout)]
    if run.returncode != 0 or not diffs:
        print(run.stdout[-4000:] + run.stderr[-2000:])
        print(f'official_agreement: FAILED: {args.test} exited {run.returncode}')
        return 1
    print(f'official_agreement: rbpsim matches the official evaluation on {sum(counts)} '
          f'numbers (per class and mean: reported metrics, IoU legacy/true, degree and shift '
          f'curves); largest difference {max(diffs):.3g} points')
    return 0


if __name__ == '__main__':
    sys.exit(main())
