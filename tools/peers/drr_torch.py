"""DiffDRR and nanodrr on the DRR peers' work (run by tools/peers/drr in build/drr-venv).

  drr_torch.py WORK.npz TOOL VIEWS OUT.npz

WORK.npz holds the mu volume (`mu`, indexed x, y, z, per mm), `affine` (voxel index to world mm,
4 x 4) and `P` (one 3 x 4 projection matrix per view, world mm to pixel coordinates with the
top-left pixel's centre at (1/2, 1/2): docs/CONVENTIONS.md, "Projection geometry"), `sdd` and the
image size. TOOL is one of `diffdrr-siddon`, `diffdrr-trilinear` (500 points per ray),
`nanodrr` (500 samples per ray). Each view's rays are what P says: the source is P's null space
and pixel (i, j)'s ray runs through its centre. Writes view 0's image (L, per pixel) and the
seconds of each of VIEWS views rendered one by one after one warm-up view (set-up apart), on 2
threads, as a registration loop calls them.
"""
import sys
import time

import numpy as np
import scipy.linalg
import torch
import torchio

torch.set_num_threads(2)


def camera_of(P):
    """P = K [R | t] with K upper triangular and positive on its diagonal, R a rotation."""
    K, R = scipy.linalg.rq(P[:, :3])
    S = np.diag(np.sign(np.diag(K)))
    K, R = K @ S, S @ R
    t = np.linalg.solve(K, P[:, 3])
    if np.linalg.det(R) < 0:  # P and -P are one camera; keep w > 0 in front of the source
        R, t = -R, -t
    return K / K[2, 2], R, t


def rays(P, width, height, sdd):
    """The source and each pixel's point at distance sdd along the principal axis, in world mm."""
    K, R, t = camera_of(P)
    source = -R.T @ t
    v, u = np.mgrid[0:height, 0:width]
    pix = np.stack([u.ravel() + 0.5, v.ravel() + 0.5, np.ones(u.size)])
    cam = sdd * np.linalg.solve(K, pix)  # camera frame: z along the principal axis
    return source, (R.T @ cam).T + source, K, R, t


def main():
    work, tool, views, out = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
    w = np.load(work)
    mu, affine, Ps = w["mu"], w["affine"], w["P"]
    width, height, sdd = int(w["width"]), int(w["height"]), float(w["sdd"])
    image = torchio.ScalarImage(tensor=torch.from_numpy(np.ascontiguousarray(mu))[None], affine=affine)
    if tool.startswith("diffdrr"):
        from diffdrr.data import read
        from diffdrr.drr import DRR
        subject = read(image, orientation=None, center_volume=False)
        subject.density = image  # mu itself, not DiffDRR's [0, 1] rescaling of HU (../shared/docs/peers.md)
        drr = DRR(subject, sdd=sdd, height=height, width=width, delx=1.0,
                  renderer="siddon" if tool == "diffdrr-siddon" else "trilinear")
        kwargs = {} if tool == "diffdrr-siddon" else {"n_points": 500}

        def render(P):
            # DiffDRR's own renderer on these rays; its detector would place the same ones from a pose.
            source, target, *_ = rays(P, width, height, sdd)
            s = torch.tensor(source, dtype=torch.float32)[None, None]
            g = torch.tensor(target, dtype=torch.float32)[None]
            with torch.no_grad():
                return drr.render(drr.density, s, g, **kwargs).reshape(height, width).numpy()
    elif tool == "nanodrr":
        from nanodrr.data import Subject
        from nanodrr.drr import DRR
        subject = Subject.from_images(image, convert_to_mu=False)
        K0 = camera_of(Ps[0])[0]
        drr = DRR(torch.tensor(np.linalg.inv(K0), dtype=torch.float32)[None], torch.tensor([sdd]), height, width)

        def render(P):
            K, R, t = camera_of(P)
            if not np.allclose(K, K0, rtol=1e-6, atol=1e-6):
                sys.exit("drr_torch.py: the views' detectors differ; one nanodrr DRR serves one detector")
            rt_inv = np.eye(4)
            rt_inv[:3, :3], rt_inv[:3, 3] = R.T, -R.T @ t  # camera (x right, y down, z forward) to world
            with torch.no_grad():
                return drr(subject, torch.tensor(rt_inv, dtype=torch.float32)[None], n_samples=500,
                           backend="torch").reshape(height, width).numpy()
    else:
        sys.exit(f"drr_torch.py: unknown tool {tool}")
    first = render(Ps[0])
    seconds = []
    for k in range(views):
        t0 = time.perf_counter()
        render(Ps[(k + 1) % len(Ps)])
        seconds.append(time.perf_counter() - t0)
    np.savez(out, view0=first, seconds=np.array(seconds))


if __name__ == "__main__":
    main()
