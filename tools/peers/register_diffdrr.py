"""DiffDRR's registration on the protocol of tools/registration-eval (run there with --peer, in
build/drr-venv; docs/REGISTRATION.md, "DiffDRR side by side").

  register_diffdrr.py WORK.npz OUT.npz

DiffDRR registers by gradient ascent of an image similarity through its differentiable renderer
(Gopalakrishnan and Golland, "Fast auto-differentiable digitally reconstructed radiographs for
solving inverse problems in intraoperative imaging", 2022): here its Siddon renderer and its
NormalizedCrossCorrelation2d or GradientNormalizedCrossCorrelation2d, Adam on the pose, the step
halved when the similarity stops rising (5 iterations), stopped when the step has been halved 6
times or after `max_iterations`. The pose is slicecast's (a rotation vector about the volume's
centre and a translation, applied to the volume: cpu/registration.h), so both searches move the
same six parameters from the same starts; the rays are WORK's projection P, moved into the
volume's frame, as drr_torch.py renders them.

WORK.npz: mu (x, y, z, per mm), affine (voxel index to the volume's frame, mm), P (3 x 4), width,
height, sdd, target (height x width L; NaN where invalid), inits (N x 4 x 4, world from volume),
centre (the volume's centre, its frame), measure ("ncc" or "gc"), max_iterations, lr_rotation
(radians), lr_translation (mm). OUT.npz: transforms (N x 4 x 4), seconds (N), iterations (N),
versions (DiffDRR's and torch's).
"""
import sys
import time

import numpy as np
import torch
import torchio

from drr_torch import rays

torch.set_num_threads(2)


def rotation(r):
    """Rodrigues' formula for a rotation vector r (radians), differentiable through r = 0."""
    theta = torch.sqrt((r * r).sum() + 1e-20)
    k = r / theta
    K = torch.zeros(3, 3, dtype=r.dtype)
    K[0, 1], K[0, 2], K[1, 0], K[1, 2], K[2, 0], K[2, 1] = -k[2], k[1], k[2], -k[0], -k[1], k[0]
    return torch.eye(3, dtype=r.dtype) + torch.sin(theta) * K + (1 - torch.cos(theta)) * (K @ K)


def main():
    work, out = sys.argv[1], sys.argv[2]
    w = np.load(work)
    from diffdrr.data import read
    from diffdrr.drr import DRR
    from diffdrr.metrics import GradientNormalizedCrossCorrelation2d, NormalizedCrossCorrelation2d
    image = torchio.ScalarImage(tensor=torch.from_numpy(np.ascontiguousarray(w["mu"]))[None], affine=w["affine"])
    subject = read(image, orientation=None, center_volume=False)
    subject.density = image  # mu itself (../shared/docs/peers.md)
    width, height, sdd = int(w["width"]), int(w["height"]), float(w["sdd"])
    drr = DRR(subject, sdd=sdd, height=height, width=width, delx=1.0, renderer="siddon")
    source, targets, *_ = rays(w["P"], width, height, sdd)
    source = torch.tensor(source, dtype=torch.float64)
    targets = torch.tensor(targets, dtype=torch.float64)
    target = np.array(w["target"], dtype=np.float64)
    target[~np.isfinite(target)] = np.nanmedian(target)  # DiffDRR's metrics take no mask; invalid pixels are rare here
    target = torch.tensor(target, dtype=torch.float32)[None, None]
    metric = NormalizedCrossCorrelation2d() if str(w["measure"]) == "ncc" else GradientNormalizedCrossCorrelation2d()
    centre = torch.tensor(w["centre"], dtype=torch.float64)
    transforms, seconds, iterations = [], [], []
    for init in w["inits"]:
        t0 = time.perf_counter()
        T0 = torch.tensor(init, dtype=torch.float64)
        T0_inv = torch.linalg.inv(T0)
        cw = T0[:3, :3] @ centre + T0[:3, 3]
        r = torch.zeros(3, dtype=torch.float64, requires_grad=True)
        t = torch.zeros(3, dtype=torch.float64, requires_grad=True)
        opt = torch.optim.Adam([{"params": [r], "lr": float(w["lr_rotation"])}, {"params": [t], "lr": float(w["lr_translation"])}])
        sched = torch.optim.lr_scheduler.ReduceLROnPlateau(opt, mode="max", factor=0.5, patience=5)
        lr0 = opt.param_groups[0]["lr"]
        n = 0
        best, best_rt = -2.0, (r.detach().clone(), t.detach().clone())
        while n < int(w["max_iterations"]) and opt.param_groups[0]["lr"] > lr0 / 64:
            opt.zero_grad()
            R = rotation(r)
            # The camera in the volume's frame: x_vol = T0^-1 Tr(cw) R^T Tr(-cw - t) x_world.
            def to_volume(x):
                y = (x - cw - t) @ R + cw  # R^T applied to rows
                return y @ T0_inv[:3, :3].T + T0_inv[:3, 3]
            s = to_volume(source[None])[None].float()
            g = to_volume(targets)[None].float()
            img = drr.render(drr.density, s, g).reshape(1, 1, height, width)
            score = metric(img, target).mean()
            value = float(score.detach())
            if value > best:  # the pose this score was rendered at, before the step moves it
                best, best_rt = value, (r.detach().clone(), t.detach().clone())
            (-score).backward()
            opt.step()
            sched.step(value)
            n += 1
        rb, tb = best_rt
        R = rotation(rb).detach()
        M = torch.eye(4, dtype=torch.float64)
        M[:3, :3], M[:3, 3] = R, cw + tb - R @ cw
        transforms.append((M @ T0).numpy())
        seconds.append(time.perf_counter() - t0)
        iterations.append(n)
        print(f"diffdrr {len(transforms)}/{len(w['inits'])}: {n} iterations, {seconds[-1]:.1f} s, similarity {best:.5f}", flush=True)
    import diffdrr
    versions = f"DiffDRR {getattr(diffdrr, '__version__', '?')}, torch {torch.__version__}"
    np.savez(out, transforms=np.array(transforms), seconds=np.array(seconds), iterations=np.array(iterations), versions=versions)


if __name__ == "__main__":
    main()
