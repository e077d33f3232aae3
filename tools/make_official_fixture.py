#!/usr/bin/python3
"""Makes a checkpoint with the official RBP-Pose state_dict layout plus the
outputs of the official forward pass on fixed inputs, for tests/pose.

The forward pass below is rbpsim's own re-implementation, written from the
layer-by-layer description of the official code (lolrudy/RBP_Pose,
network/fs_net_repo/{gcn3d,pcl_encoder,PoseR,PoseTs,FaceRecon,PoseNet9D}.py,
tools/{rot_utils,shape_prior_utils}.py; see docs in
/work/shared/design/rbp_pose_reference.md) in plain torch functions over a
state_dict, so that the C++ port is checked against an independent
formulation. Pooling uses the deterministic strided subset (0, 4, 8, ...).

Usage (python3 with torch, e.g. Debian's python3-torch):
  tools/make_official_fixture.py --size small --out tests/pose/data/official_small
  tools/make_official_fixture.py --size paper --out /tmp/rbp_paper_fixture
The C++ test tests/pose/official_fixture_test reads the small one; CTest
pose/paper_fixture_setup builds the paper one in the build folder and
pose/official_fixture_paper checks the full paper network on it (or set
RBPSIM_PAPER_FIXTURE=/tmp/rbp_paper_fixture and run pose_official_fixture_test).
tools/compare_official_posenet.py runs the official code itself on a paper fixture.
"""
import argparse
import collections
import json
import math
import os

import numpy as np
import torch

SIZES = {
    # Official widths (config/config.py defaults, PoseNet9D.py).
    "paper": dict(num_points=1028, prior_points=1024, encoder=[128, 128, 256, 256, 512],
                  head=[1024, 256, 256], face_block=[512, 512, 256], face_hidden=128,
                  face_decoder=[512, 256], prior_hidden=[512, 256]),
    # Reduced widths, same key layout, small enough to commit.
    "small": dict(num_points=256, prior_points=128, encoder=[16, 16, 32, 32, 64],
                  head=[48, 32, 32], face_block=[32, 32, 32], face_hidden=16,
                  face_decoder=[32, 32], prior_hidden=[32, 16]),
}
SUPPORT, NEIGHBOURS, RATE, POOL_NN, SEMAN, NCAT = 7, 10, 4, 4, 32, 6
# REAL275 mean sizes (m), official order bottle, bowl, camera, can, laptop, mug.
MEAN_SIZE = np.array([[87, 220, 89], [165, 80, 165], [88, 128, 156], [68, 146, 72],
                      [346, 200, 335], [146, 83, 114]], dtype=np.float32) / 1000.0
Y_SYMMETRIC = [True, True, False, True, False, False]


# ----------------------------------------------------------------------------- weights
def make_state_dict(cfg, gen):
    """Random weights with the official key names and shapes. Scales are chosen
    so activations stay O(1) (the official init, N(0, 0.001), gives near-constant
    outputs that would test little); batch-norm statistics are random too, so
    that eval-mode BN is really exercised."""
    sd = collections.OrderedDict()
    e = cfg["encoder"]
    feat = sum(e) + NCAT
    glob = e[4]
    fuse = feat + glob + SEMAN

    def uni(shape, fan_in):
        b = 1.0 / math.sqrt(fan_in)
        return (torch.rand(shape, generator=gen) * 2 - 1) * b

    def conv(prefix, cin, cout):
        sd[prefix + ".weight"] = uni((cout, cin, 1), cin) * 1.7
        sd[prefix + ".bias"] = uni((cout,), cin)

    def bn(prefix, c):
        sd[prefix + ".weight"] = 0.6 + 0.8 * torch.rand(c, generator=gen)
        sd[prefix + ".bias"] = 0.1 * torch.randn(c, generator=gen)
        sd[prefix + ".running_mean"] = 0.2 * torch.randn(c, generator=gen)
        sd[prefix + ".running_var"] = 0.5 + torch.rand(c, generator=gen)
        sd[prefix + ".num_batches_tracked"] = torch.tensor(1000, dtype=torch.long)

    def head(prefix, cin, cout):
        h = cfg["head"]
        conv(prefix + ".conv1", cin, h[0])
        conv(prefix + ".conv2", h[0], h[1])
        conv(prefix + ".conv3", h[1], h[2])
        conv(prefix + ".conv4", h[2], cout)
        bn(prefix + ".bn1", h[0])
        bn(prefix + ".bn2", h[1])
        bn(prefix + ".bn3", h[2])

    p = "posenet."
    head(p + "rot_green", fuse, 4)
    head(p + "rot_red", fuse, 4)
    fb, fd, fh = cfg["face_block"], cfg["face_decoder"], cfg["face_hidden"]
    f = p + "face_recon."
    for i, (cin, cout) in enumerate([(feat + SEMAN, fb[0]), (fb[0], fb[1]), (fb[1], fb[2])]):
        conv(f + "conv1d_block.%d" % (3 * i), cin, cout)
        bn(f + "conv1d_block.%d" % (3 * i + 1), cout)
    conv(f + "recon_head.0", fb[2], fh)
    bn(f + "recon_head.1", fh)
    conv(f + "recon_head.3", fh, 3)
    conv(f + "face_decoder.0", glob + fb[2] + 3, fd[0])
    bn(f + "face_decoder.1", fd[0])
    conv(f + "face_decoder.3", fd[0], fd[1])
    bn(f + "face_decoder.4", fd[1])
    for i in range(1, 7):
        conv(f + "vote_head_%d.layer.0" % i, fd[1] + 3, fh)
        bn(f + "vote_head_%d.layer.1" % i, fh)
        conv(f + "vote_head_%d.layer.3" % i, fh, 4)
    conv(f + "mask_head.0", fd[1], fh)
    bn(f + "mask_head.1", fh)
    conv(f + "mask_head.3", fh, 1)
    head(p + "ts", fuse + 3, 6)
    sd[p + "ts.conv4.weight"] *= 0.05
    sd[p + "ts.conv4.bias"] *= 0.05
    enc = p + "pcl_encoder_obs."
    sd[enc + "conv_0.directions"] = uni((3, SUPPORT * e[0]), 3)
    for i in range(1, 5):
        cin, cout = e[i - 1], e[i]
        sd[enc + "conv_%d.weights" % i] = uni((cin, (SUPPORT + 1) * cout), cin) * 1.7
        sd[enc + "conv_%d.bias" % i] = uni(((SUPPORT + 1) * cout,), cin)
        sd[enc + "conv_%d.directions" % i] = uni((3, SUPPORT * cout), 3)
    bn(enc + "bn1", e[1])
    bn(enc + "bn2", e[2])
    bn(enc + "bn3", e[3])
    prior_in = feat + 2 * glob + SEMAN
    ph = cfg["prior_hidden"]
    for name, out in [("assignment", NCAT * cfg["prior_points"]), ("deformation", NCAT * 3)]:
        conv(p + name + ".0", prior_in, ph[0])
        conv(p + name + ".2", ph[0], ph[1])
        conv(p + name + ".4", ph[1], out)
    sd[p + "deformation.4.weight"] *= 0.05  # keep deformations small, as a trained net's are
    # A few keys of the unused RGB encoder, which a loader must skip.
    sd["seman_encoder.feats.conv1.weight"] = torch.randn(8, 3, 3, 3, generator=gen)
    sd["seman_encoder.final.bias"] = torch.randn(32, generator=gen)
    # A real state_dict carries _metadata (pickled through BUILD); mimic it.
    sd._metadata = collections.OrderedDict([("", {"version": 1}), ("posenet", {"version": 1})])
    return sd


# ----------------------------------------------------------------------------- forward
def knn(v, k):
    """k nearest neighbours, self (the smallest distance) dropped. [B,V,k]"""
    sq = (v ** 2).sum(2)
    d = torch.bmm(v, v.transpose(1, 2)) * (-2) + sq.unsqueeze(1) + sq.unsqueeze(2)
    return d.topk(k + 1, dim=-1, largest=False)[1][:, :, 1:]


def nearest(target, source):
    d = (source ** 2).sum(2).unsqueeze(1) + (target ** 2).sum(2).unsqueeze(2) - 2 * torch.bmm(
        target, source.transpose(1, 2))
    return d.topk(1, dim=-1, largest=False)[1][:, :, 0]


def gather(x, idx):
    """x [B,V,C], idx [B,...] → [B,...,C]"""
    b = torch.arange(x.shape[0]).view(-1, *([1] * (idx.dim() - 1)))
    return x[b, idx]


def unit(x, dim):
    return x / x.norm(dim=dim, keepdim=True).clamp_min(1e-12)


def cos_weights(v, nbr, directions):
    """ReLU of the cosine between neighbour offsets and the support directions. [B,V,K,S*C]"""
    off = unit(gather(v, nbr) - v.unsqueeze(2), -1)
    return torch.relu(off @ unit(directions, 0))


def gcn_surface(v, nbr, directions, c):
    th = cos_weights(v, nbr, directions)
    B, V, K, _ = th.shape
    return th.view(B, V, K, SUPPORT, c).max(2)[0].sum(2)


def gcn_layer(v, nbr, x, w, bias, directions):
    c = directions.shape[1] // SUPPORT
    th = cos_weights(v, nbr, directions)
    lin = x @ w + bias
    sup = gather(lin[:, :, c:], nbr) * th
    B, V, K, _ = th.shape
    return lin[:, :, :c] + sup.view(B, V, K, SUPPORT, c).max(2)[0].sum(2)


# When set to a torch.Generator, batchnorm() first sets each layer's running
# statistics near the statistics of its actual input (a perturbed "calibration"),
# so activations stay O(1) and the confidences do not saturate.
CALIBRATE = None


def batchnorm(x, sd, prefix, dim):
    """Eval-mode BN over channel `dim`."""
    shape = [1] * x.dim()
    shape[dim] = -1
    if CALIBRATE is not None:
        dims = [d for d in range(x.dim()) if d != dim]
        m, v = x.mean(dim=dims), x.var(dim=dims, unbiased=False) + 1e-3
        if x.dim() == 2:  # after the max over points: too few samples for a variance
            m, v = 0.5 * m, x.pow(2).mean(0) + 1e-2
        sd[prefix + ".running_mean"] = m + 0.1 * v.sqrt() * torch.randn(m.shape, generator=CALIBRATE)
        sd[prefix + ".running_var"] = v * (0.8 + 0.45 * torch.rand(v.shape, generator=CALIBRATE))
    g = lambda k: sd[prefix + "." + k].view(shape)
    return (x - g("running_mean")) / torch.sqrt(g("running_var") + 1e-5) * g("weight") + g("bias")


def strided(n):
    return torch.arange(0, n, RATE)[: n // RATE]


def pool(v, x):
    pooled = gather(x, knn(v, POOL_NN)).max(2)[0]
    keep = strided(v.shape[1])
    return v[:, keep], pooled[:, keep]


def encoder(sd, v, cat):
    p = "posenet.pcl_encoder_obs."
    e0 = sd[p + "conv_0.directions"].shape[1] // SUPPORT
    lay = lambda i, vv, nb, x: gcn_layer(vv, nb, x, sd[p + "conv_%d.weights" % i],
                                         sd[p + "conv_%d.bias" % i], sd[p + "conv_%d.directions" % i])
    nb = knn(v, NEIGHBOURS)
    fm0 = torch.relu(gcn_surface(v, nb, sd[p + "conv_0.directions"], e0))
    fm1 = torch.relu(batchnorm(lay(1, v, nb, fm0), sd, p + "bn1", 2))
    v1, x1 = pool(v, fm1)
    nb1 = knn(v1, min(NEIGHBOURS, v1.shape[1] // 8))
    fm2 = torch.relu(batchnorm(lay(2, v1, nb1, x1), sd, p + "bn2", 2))
    fm3 = torch.relu(batchnorm(lay(3, v1, nb1, fm2), sd, p + "bn3", 2))
    v2, x2 = pool(v1, fm3)
    nb2 = knn(v2, min(NEIGHBOURS, v2.shape[1] // 8))
    fm4 = lay(4, v2, nb2, x2)
    n1, n2 = nearest(v, v1), nearest(v, v2)
    onehot = torch.nn.functional.one_hot(cat, NCAT).float().unsqueeze(1).expand(-1, v.shape[1], -1)
    feat = torch.cat([fm0, fm1, gather(fm2, n1), gather(fm3, n1), gather(fm4, n2), onehot], 2)
    return feat, fm4.max(1)[0]


def pconv(x, sd, prefix):
    """Conv1d(k=1) on [B,N,C]."""
    return x @ sd[prefix + ".weight"][:, :, 0].t() + sd[prefix + ".bias"]


def pose_head(sd, prefix, x):
    x = torch.relu(batchnorm(pconv(x, sd, prefix + ".conv1"), sd, prefix + ".bn1", 2))
    x = torch.relu(batchnorm(pconv(x, sd, prefix + ".conv2"), sd, prefix + ".bn2", 2))
    x = x.max(1)[0]
    x = torch.relu(batchnorm(pconv(x, sd, prefix + ".conv3"), sd, prefix + ".bn3", 1))
    return pconv(x, sd, prefix + ".conv4")  # dropout is identity in eval mode


def seq_bn(sd, prefix, x, n_blocks, final):
    """Conv-BN-ReLU blocks at indices 0/1, 3/4, ... then an optional last Conv."""
    for i in range(n_blocks):
        x = torch.relu(batchnorm(pconv(x, sd, "%s.%d" % (prefix, 3 * i)), sd, "%s.%d" % (prefix, 3 * i + 1), 2))
    if final:
        x = pconv(x, sd, "%s.%d" % (prefix, 3 * n_blocks))
    return x


def mlp3(sd, prefix, x):
    x = torch.relu(pconv(x, sd, prefix + ".0"))
    x = torch.relu(pconv(x, sd, prefix + ".2"))
    return pconv(x, sd, prefix + ".4")


def forward(sd, points, cat, mean_shape, prior):
    p = "posenet."
    B, N, _ = points.shape
    M = prior.shape[1]
    mean = points.mean(1, keepdim=True)
    c = points - mean
    feat, glob = encoder(sd, c, cat)
    seman = torch.zeros(B, N, SEMAN)
    fuse = torch.cat([feat, glob.unsqueeze(1).expand(-1, N, -1), seman], 2)
    ts = pose_head(sd, p + "ts", torch.cat([fuse, c], 2))
    g = pose_head(sd, p + "rot_green", fuse)
    r = pose_head(sd, p + "rot_red", fuse)
    out = collections.OrderedDict()
    out["p_green_R"] = g[:, 1:] / (g[:, 1:].norm(dim=1, keepdim=True) + 1e-6)
    out["p_red_R"] = r[:, 1:] / (r[:, 1:].norm(dim=1, keepdim=True) + 1e-6)
    out["f_green_R"] = torch.sigmoid(g[:, 0])
    out["f_red_R"] = torch.sigmoid(r[:, 0])
    out["Pred_T"] = ts[:, :3] + mean[:, 0]
    out["Pred_s"] = ts[:, 3:6] + mean_shape
    # Shape-prior branch (training / eval_coord in the official code).
    feat_p, glob_p = encoder(sd, prior, cat)
    sel = cat + torch.arange(B) * NCAT
    a = mlp3(sd, p + "assignment", torch.cat([fuse, glob_p.unsqueeze(1).expand(-1, N, -1)], 2))  # [B,N,6M]
    a = a.transpose(1, 2).reshape(B * NCAT, M, N)[sel].transpose(1, 2)
    d_in = torch.cat([feat_p, glob_p.unsqueeze(1).expand(-1, M, -1), torch.zeros(B, M, SEMAN),
                      glob.unsqueeze(1).expand(-1, M, -1)], 2)
    d = mlp3(sd, p + "deformation", d_in).transpose(1, 2).reshape(B * NCAT, 3, M)[sel].transpose(1, 2)
    out["assign_mat"] = a
    out["deform_field"] = d
    out["nocs_pred"] = torch.bmm(torch.softmax(a, 2), prior + d)
    # SPRV face branch.
    s = mean_shape
    diag = s.norm(dim=1).view(B, 1)
    sn = s / diag
    nc = out["nocs_pred"]
    dist = torch.stack([(sn[:, 1:2] / 2 - nc[:, :, 1]) * diag, (sn[:, 0:1] / 2 - nc[:, :, 0]) * diag,
                        (sn[:, 2:3] / 2 - nc[:, :, 2]) * diag, (sn[:, 0:1] / 2 + nc[:, :, 0]) * diag,
                        (sn[:, 2:3] / 2 + nc[:, :, 2]) * diag, (sn[:, 1:2] / 2 + nc[:, :, 1]) * diag], 2)
    y, x = out["p_green_R"], out["p_red_R"]
    z = torch.cross(x, y, dim=1)
    axes = [y, x, z, x, z, y]
    signs = [1, 1, 1, -1, -1, -1]
    shift_prior = torch.cat([signs[i] * dist[:, :, i:i + 1] * axes[i].unsqueeze(1) for i in range(6)], 2)
    f = p + "face_recon."
    blk = seq_bn(sd, f + "conv1d_block", torch.cat([feat, seman], 2), 3, False)
    recon = seq_bn(sd, f + "recon_head", blk, 1, True)
    dec = seq_bn(sd, f + "face_decoder", torch.cat([glob.unsqueeze(1).expand(-1, N, -1), blk, c], 2), 2, False)
    mask = torch.sigmoid(seq_bn(sd, f + "mask_head", dec, 1, True))[:, :, 0]
    delta = torch.cat([seq_bn(sd, f + "vote_head_%d.layer" % (i + 1),
                              torch.cat([dec, shift_prior[:, :, 3 * i:3 * i + 3]], 2), 1, True)[:, :, :3]
                       for i in range(6)], 2)
    out["recon"] = recon + mean
    out["face_shift"] = delta + shift_prior
    out["point_mask_conf"] = mask
    return out


def rotation(g, r, fg, fr, sym):
    """Confidence-weighted orthogonalisation, then the y-first rotation (float64)."""
    c1, c2 = fg, (0.0 if sym else fr)
    axis = np.cross(g, r)
    axis = axis / (np.linalg.norm(axis) + 1e-8)
    th = math.acos(float(np.clip(np.dot(g, r), -1, 1))) - math.pi / 2

    def rot(v, a):
        return v * math.cos(a) + np.cross(axis, v) * math.sin(a) + axis * np.dot(axis, v) * (1 - math.cos(a))

    y = rot(g, c2 / (c1 + c2) * th)
    x = rot(r, -c1 / (c1 + c2) * th)
    y = y / np.linalg.norm(y)
    z = np.cross(x, y)
    z = z / np.linalg.norm(z)
    return np.stack([np.cross(y, z), y, z], axis=1)


# ----------------------------------------------------------------------------- inputs
def observed_points(gen, n, size, R, t):
    """Points on the camera-facing half of a box surface, plus noise."""
    pts = []
    while len(pts) < n:
        u = (torch.rand(3, generator=gen).numpy() - 0.5) * size
        axis = int(torch.randint(0, 3, (1,), generator=gen))
        u[axis] = math.copysign(size[axis] / 2, u[axis])
        p = R @ u + t
        normal = R[:, axis] * math.copysign(1, u[axis])
        if np.dot(normal, p) < 0:  # faces the camera
            pts.append(p + 0.002 * torch.randn(3, generator=gen).numpy())
    return np.asarray(pts, dtype=np.float32)


def save_npy(path, a):
    np.save(path, np.ascontiguousarray(a, dtype=np.float32))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", choices=sorted(SIZES), default="small")
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=6)
    args = ap.parse_args()
    cfg = dict(SIZES[args.size])
    torch.set_num_threads(2)
    gen = torch.Generator().manual_seed(args.seed)
    sd = make_state_dict(cfg, gen)
    cats = [5, 0]  # mug (not symmetric) and bottle (y-symmetric)
    pts, priors = [], []
    for b, cat in enumerate(cats):
        ang = torch.rand(3, generator=gen).numpy() * 2 * math.pi
        Rx = np.array([[1, 0, 0], [0, math.cos(ang[0]), -math.sin(ang[0])], [0, math.sin(ang[0]), math.cos(ang[0])]])
        Ry = np.array([[math.cos(ang[1]), 0, math.sin(ang[1])], [0, 1, 0], [-math.sin(ang[1]), 0, math.cos(ang[1])]])
        t = np.array([0.05 * (b - 0.5), -0.03, 0.7 + 0.1 * b])
        pts.append(observed_points(gen, cfg["num_points"], MEAN_SIZE[cat], Rx @ Ry, t))
        priors.append(((torch.rand(cfg["prior_points"], 3, generator=gen) - 0.5) * 0.8).numpy())
    points = torch.from_numpy(np.stack(pts))
    prior = torch.from_numpy(np.stack(priors).astype(np.float32))
    cat = torch.tensor(cats)
    mean_shape = torch.from_numpy(MEAN_SIZE[cats])
    global CALIBRATE
    with torch.no_grad():
        CALIBRATE = gen
        forward(sd, points, cat, mean_shape, prior)
        CALIBRATE = None
        out = forward(sd, points, cat, mean_shape, prior)

    os.makedirs(args.out, exist_ok=True)
    torch.save(sd, os.path.join(args.out, "weights.pth"))
    for b in range(len(cats)):
        save_npy(os.path.join(args.out, "points_%d.npy" % b), pts[b])
        save_npy(os.path.join(args.out, "prior_%d.npy" % b), priors[b])
    net = dict(preset="custom" if args.size != "paper" else "paper", num_points=cfg["num_points"],
               prior_points=cfg["prior_points"], support_num=SUPPORT, neighbor_num=NEIGHBOURS,
               pool_rate=RATE, pool_neighbors=POOL_NN, encoder=cfg["encoder"], seman_channels=SEMAN,
               head=cfg["head"], face_block=cfg["face_block"], face_hidden=cfg["face_hidden"],
               face_decoder=cfg["face_decoder"], prior_hidden=cfg["prior_hidden"])
    expected = collections.OrderedDict()
    expected["config"] = net
    expected["categories"] = cats
    expected["mean_shape"] = mean_shape.tolist()
    expected["pool"] = "strided"
    expected["outputs"] = collections.OrderedDict()
    big = {"deform_field", "nocs_pred", "recon", "face_shift", "point_mask_conf"}
    for k, v in out.items():
        if k == "assign_mat":
            continue  # large; nocs_pred = softmax(assign_mat) (prior + deform) checks it
        if k in big:  # large per-point tensors: store as .npy, flattened [B, ...]
            save_npy(os.path.join(args.out, k + ".npy"), v.reshape(v.shape[0], -1).numpy())
        else:
            expected["outputs"][k] = v.tolist()
    expected["R"] = [rotation(out["p_green_R"][b].double().numpy(), out["p_red_R"][b].double().numpy(),
                              float(out["f_green_R"][b]), float(out["f_red_R"][b]), Y_SYMMETRIC[c]).tolist()
                     for b, c in enumerate(cats)]
    with open(os.path.join(args.out, "expected.json"), "w") as fh:
        json.dump(expected, fh, indent=1)
    n_params = sum(v.numel() for k, v in sd.items() if k.startswith("posenet.") and "num_batches" not in k)
    print("wrote %s: %d posenet tensors, %d values" % (args.out, sum(k.startswith("posenet.") for k in sd), n_params))


if __name__ == "__main__":
    main()
