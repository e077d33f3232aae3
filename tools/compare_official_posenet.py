#!/usr/bin/python3
"""Runs the official RBP-Pose network code on a paper-size fixture and compares
its outputs with the fixture's (tools/make_official_fixture.py) and, given
--rbpsim, with what `rbpsim pose-net` prints for each object.

The official code is not part of rbpsim: fetch it yourself, e.g.
  git clone https://github.com/lolrudy/RBP_Pose /tmp/RBP_Pose   # checked at adf0741
and pass its path. Nothing of it is copied; it is imported from that path.

Usage (Debian's /usr/bin/python3 with python3-torch):
  /usr/bin/python3 tools/make_official_fixture.py --size paper --out /tmp/rbp_paper_fixture
  /usr/bin/python3 tools/compare_official_posenet.py --official /tmp/RBP_Pose \\
      --fixture /tmp/rbp_paper_fixture [--rbpsim build/src/app/rbpsim]

How the official code is run:
  * stubs for modules that are not installed: absl.flags (DEFINE_* record only
    the default, so `import config.config` gives FLAGS the official defaults),
    absl.app, mmcv.cnn.normal_init / constant_init (their init is overwritten by
    the load), nnutils.layer_utils (needs detectron2; used only by
    Pose_Ts_global, off with use_global_feat_for_ts=0);
  * PoseNet9D() gets the fixture's posenet.* tensors with load_state_dict(strict=True);
  * gcn3d.Pool_layer's torch.randperm(n) is replaced, while the network runs, by a
    permutation starting with arange(0, n, 4)[:n // 4] (the strided subset the
    fixture and rbpsim use); the script checks it is called 4 times per forward;
  * net.eval(), torch.no_grad(); FLAGS.train=1 adds the prior and face branches
    (Tensor.cuda is made a no-op for them), FLAGS.train=0 is the evaluation path;
  * R from the official tools/geom_utils.generate_RT(mode="vec") with sym
    [0,1,0,0] for the mug and [1,1,0,1] for y-symmetric categories.
Both objects run batched (as the fixture) and each alone (as pose-net, batch 1).

Prints one table of max |difference| and exits 1 when one exceeds its tolerance
(--tol for the six pose outputs, --tol-branches for the prior and face branch
outputs, relative to max(1, max |value|), --tol-r for R),
77 when the official checkout, the fixture or torch is absent (CTest: skipped).
CTest pose/official_code_agreement runs it on the paper fixture with --rbpsim when
RBPSIM_OFFICIAL_RBP_POSE names the checkout.
"""
import argparse
import json
import os
import subprocess
import sys
import types

SKIP = 77
POSE_OUTPUTS = ["p_green_R", "p_red_R", "f_green_R", "f_red_R", "Pred_T", "Pred_s"]
BRANCH_OUTPUTS = ["deform_field", "nocs_pred", "recon", "face_shift", "point_mask_conf"]
Y_SYMMETRIC = [True, True, False, True, False, False]  # bottle, bowl, camera, can, laptop, mug


def install_stubs():
    """Modules the official network imports but does not need for a forward pass."""
    class Flags:
        pass

    flags_mod = types.ModuleType("absl.flags")
    flags_mod.FLAGS = Flags()

    def define(name, default, *args, **kwargs):
        setattr(flags_mod.FLAGS, name, default)

    for kind in ["string", "integer", "float", "bool", "boolean", "enum", "list"]:
        setattr(flags_mod, "DEFINE_" + kind, define)
    app_mod = types.ModuleType("absl.app")
    app_mod.run = lambda main, argv=None: main(argv or sys.argv)
    absl = types.ModuleType("absl")
    absl.flags, absl.app = flags_mod, app_mod
    mmcv = types.ModuleType("mmcv")
    cnn = types.ModuleType("mmcv.cnn")
    cnn.normal_init = lambda *a, **k: None
    cnn.constant_init = lambda *a, **k: None
    mmcv.cnn = cnn
    layer_utils = types.ModuleType("nnutils.layer_utils")

    def unavailable(*a, **k):
        raise RuntimeError("nnutils.layer_utils is stubbed (Pose_Ts_global is not used)")

    layer_utils.get_norm = layer_utils.get_nn_act_func = unavailable
    sys.modules.update({"absl": absl, "absl.flags": flags_mod, "absl.app": app_mod,
                        "mmcv": mmcv, "mmcv.cnn": cnn, "nnutils.layer_utils": layer_utils})
    return flags_mod.FLAGS


def max_diff(a, b, relative=False):
    import numpy as np
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.shape != b.shape:
        return float("inf")
    d = float(np.abs(a - b).max())
    return d / max(1.0, float(np.abs(b).max())) if relative else d


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--official", default=os.environ.get("RBPSIM_OFFICIAL_RBP_POSE", ""),
                    help="path of a checkout of lolrudy/RBP_Pose (default: $RBPSIM_OFFICIAL_RBP_POSE)")
    ap.add_argument("--fixture", required=True, help="folder from make_official_fixture.py --size paper")
    ap.add_argument("--rbpsim", help="rbpsim binary: also compare `rbpsim pose-net` (fast and --reference)")
    # Defaults: the bounds pose/official_fixture_paper checks (measured 2026-12-17:
    # outputs 1.9e-6, branches 2.2e-6, R 2.6e-6).
    ap.add_argument("--tol", type=float, default=2.5e-6, help="max |diff| of the pose outputs")
    ap.add_argument("--tol-branches", type=float, default=3e-6,
                    help="max |diff| of the prior / face branch outputs, relative to max(1, max |value|)")
    ap.add_argument("--tol-r", type=float, default=3.9e-6, help="max |diff| of R")
    ap.add_argument("--out", help="write the official outputs as JSON here")
    args = ap.parse_args()

    entry = os.path.join(args.official, "network", "fs_net_repo", "PoseNet9D.py")
    if not args.official or not os.path.isfile(entry):
        print(f"skipped: {entry} not found (fetch lolrudy/RBP_Pose and pass its path)")
        return SKIP
    if not os.path.isfile(os.path.join(args.fixture, "expected.json")):
        print(f"skipped: {args.fixture}/expected.json not found (make_official_fixture.py --size paper)")
        return SKIP
    try:
        import numpy as np
        import torch
    except ImportError as e:
        print(f"skipped: {e} (install python3-torch)")
        return SKIP

    FLAGS = install_stubs()
    sys.path.insert(0, os.path.abspath(args.official))
    import config.config  # noqa: F401  (defines the official FLAGS defaults)
    import network.fs_net_repo.gcn3d as gcn3d
    from network.fs_net_repo.PoseNet9D import PoseNet9D
    from tools.geom_utils import generate_RT

    expected = json.load(open(os.path.join(args.fixture, "expected.json")))
    cats = expected["categories"]
    B = len(cats)
    points = torch.stack([torch.from_numpy(np.load(f"{args.fixture}/points_{b}.npy")) for b in range(B)])
    prior = torch.stack([torch.from_numpy(np.load(f"{args.fixture}/prior_{b}.npy")) for b in range(B)])
    mean_shape = torch.tensor(expected["mean_shape"], dtype=torch.float32)

    state = torch.load(os.path.join(args.fixture, "weights.pth"), map_location="cpu")
    posenet = {k[len("posenet."):]: v for k, v in state.items() if k.startswith("posenet.")}
    torch.Tensor.cuda = lambda self, *a, **k: self
    net = PoseNet9D()
    net.load_state_dict(posenet, strict=True)
    net.eval()

    randperm = torch.randperm
    pool_sizes = []

    def strided_randperm(n, *a, **k):
        pool_sizes.append(n)
        head = torch.arange(0, n, 4)[: n // 4]
        rest = torch.tensor([i for i in range(n) if i % 4 or i // 4 >= n // 4], dtype=torch.long)
        return torch.cat([head, rest])

    def run(idx, train):
        FLAGS.train = train
        pool_sizes.clear()
        gcn3d.torch.randperm = strided_randperm
        try:
            with torch.no_grad():
                out = net(points[idx], torch.tensor([cats[b] for b in idx]), prior[idx],
                          torch.zeros(len(idx), points.shape[1], FLAGS.feat_seman), mean_shape[idx])
        finally:
            gcn3d.torch.randperm = randperm
        n, m = points.shape[1], prior.shape[1]
        if pool_sizes != [n, n // 4, m, m // 4]:
            raise SystemExit(f"pooling not patched as expected: randperm sizes {pool_sizes}")
        (recon, face_shift, _, _, _, g, r, fg, fr, T, s, _, _, deform_field, nocs_pred, mask) = out
        res = dict(p_green_R=g, p_red_R=r, f_green_R=fg, f_red_R=fr, Pred_T=T, Pred_s=s)
        if train:
            res.update(deform_field=deform_field, nocs_pred=nocs_pred, recon=recon,
                       face_shift=face_shift, point_mask_conf=mask)
        sym = torch.tensor([[1, 1, 0, 1] if Y_SYMMETRIC[cats[b]] else [0, 1, 0, 0] for b in idx])
        res["R"] = generate_RT([g, r], [fg, fr], T, mode="vec", sym=sym)[:, :3, :3]
        return {k: v.numpy() for k, v in res.items()}

    batched = run(list(range(B)), train=1)
    batched_eval = run(list(range(B)), train=0)
    alone = [run([b], train=0) for b in range(B)]

    rows = []  # (what, object, output, diff, tolerance)

    def check(what, b, name, got, want, tol, relative=False):
        rows.append((what, b, name, max_diff(got, want, relative), tol))

    for b in range(B):
        for name in POSE_OUTPUTS:
            want = np.load(f"{args.fixture}/{name}.npy")[b] if name not in expected["outputs"] else \
                expected["outputs"][name][b]
            check("fixture script vs official (batch 2)", b, name, want, batched[name][b], args.tol)
            check("official train=0 vs train=1 (batch 2)", b, name, batched_eval[name][b], batched[name][b],
                  args.tol)
            check("official batch 1 vs batch 2", b, name, alone[b][name][0], batched[name][b], args.tol)
        check("fixture script vs official (batch 2)", b, "R", expected["R"][b], batched["R"][b], args.tol_r)
        for name in BRANCH_OUTPUTS:
            want = np.load(f"{args.fixture}/{name}.npy")
            if want.shape[0] == B:
                # The fixture stores each object's output flattened.
                check("fixture script vs official (batch 2)", b, name, want[b],
                      batched[name][b].reshape(-1), args.tol_branches, relative=True)
    if args.rbpsim:
        for path in ["fast", "reference"]:
            for b in range(B):
                cmd = [args.rbpsim, "--threads", "2", "pose-net", "--config", f"{args.fixture}/expected.json",
                       "--weights", f"{args.fixture}/weights.pth", "--points", f"{args.fixture}/points_{b}.npy",
                       "--category", str(cats[b])] + (["--reference"] if path == "reference" else [])
                env = dict(os.environ, OMP_WAIT_POLICY="PASSIVE")
                got = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True, env=env).stdout)
                for name in POSE_OUTPUTS + ["R"]:
                    check(f"rbpsim pose-net ({path}) vs official (batch 1)", b, name, got[name], alone[b][name][0],
                          args.tol_r if name == "R" else args.tol)

    failed = 0
    print(f"{'comparison':<48} {'obj':>3} {'output':<16} {'max |diff|':>10}  tolerance")
    for what, b, name, d, tol in rows:
        bad = not d <= tol
        failed += bad
        print(f"{what:<48} {b:>3} {name:<16} {d:10.3g}  {tol:.1g}{'  FAIL' if bad else ''}")
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"batch2": {k: v.tolist() for k, v in batched.items()},
                       "batch1": [{k: v.tolist() for k, v in a.items()} for a in alone]}, f)
    print(f"{len(rows) - failed} of {len(rows)} comparisons within tolerance")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
