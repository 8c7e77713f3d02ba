"""VTK's volume mappers on slicecast's own scenes, interleaved with slicecast (tools/peers/vtk).

For each scene: the same voxels (read from the scene's NRRD), transfer function, orthographic
camera, image size and sample distance, set up as ../shared/docs/peers.md describes; VTK's
FixedPoint (CPU) and GPU (OpenGL through EGL on llvmpipe) mappers and `slicecast bench` are timed
in interleaved rounds, and every image is compared with slicecast's raycast-gpu image and with a
converged render (raycast-cpu at a sixteenth of the step): RMSE of RGB composited over black,
8-bit and float alike in [0, 1]. `--synthetic` adds the synthetic case of issue 12: a 256^3
uint16 volume of blobs in a shell, written as NRRD with its scene under out/peers/.
"""
import gzip, json, math, os, re, subprocess, sys, time
import numpy as np

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
import vtk  # noqa: E402
from vtk.util import numpy_support  # noqa: E402
import OpenEXR  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SLICECAST = os.path.join(ROOT, "build", "slicecast")


def read_nrrd(path):
    """The NRRDs this tool is given: uint8/int16/uint16/float, raw or gzip, attached or detached."""
    with open(path, "rb") as f:
        data = f.read()
    head, _, rest = data.partition(b"\n\n")
    fields = {}
    for line in head.decode().splitlines()[1:]:
        if ":" in line and not line.startswith("#"):
            k, v = line.split(":", 1)
            fields[k.strip()] = v.strip()
    sizes = [int(x) for x in fields["sizes"].split()]
    if "space directions" in fields:
        vecs = re.findall(r"\(([^)]*)\)", fields["space directions"])
        spacing = [math.sqrt(sum(float(c) ** 2 for c in v.split(","))) for v in vecs]
    else:
        spacing = [float(x) for x in fields.get("spacings", "1 1 1").split()]
    dtype = {"uint8": np.uint8, "unsigned char": np.uint8, "short": np.int16, "int16": np.int16,
             "ushort": np.uint16, "uint16": np.uint16, "float": np.float32}[fields["type"]]
    if "data file" in fields:
        with open(os.path.join(os.path.dirname(path), fields["data file"]), "rb") as f:
            rest = f.read()
    if fields.get("encoding") in ("gzip", "gz"):
        rest = gzip.decompress(rest)
    vol = np.frombuffer(rest, dtype=dtype)[: sizes[0] * sizes[1] * sizes[2]]
    return vol.reshape(sizes[2], sizes[1], sizes[0]), spacing


def write_synthetic(folder):
    """A 256^3 uint16 volume, 1 mm voxels: a spherical shell (radius 100 to 108 mm, value 1200)
    round eight Gaussian blobs (peaks 1500 to 3000), over a background of 100 with noise of +-40;
    the transfer function is transparent below 500, so that most 4^3 bricks are empty. Seeded: the
    same file every time. Returns the scene's path."""
    n = 256
    rng = np.random.default_rng(12)
    c = (np.arange(n) - (n - 1) / 2).astype(np.float32)
    z, y, x = np.meshgrid(c, c, c, indexing="ij")
    r = np.sqrt(x * x + y * y + z * z)
    vol = 100 + rng.uniform(-40, 40, size=(n, n, n)).astype(np.float32)
    vol[(r >= 100) & (r <= 108)] = 1200
    for _ in range(8):
        centre = rng.uniform(-60, 60, size=3)
        sigma, peak = rng.uniform(6, 14), rng.uniform(1500, 3000)
        d2 = (x - centre[0]) ** 2 + (y - centre[1]) ** 2 + (z - centre[2]) ** 2
        vol = np.maximum(vol, peak * np.exp(-d2 / (2 * sigma * sigma)))
    vol = np.clip(np.rint(vol), 0, 65535).astype("<u2")
    os.makedirs(folder, exist_ok=True)
    nrrd = os.path.join(folder, "synthetic-256.nrrd")
    with open(nrrd, "wb") as f:
        f.write(b"NRRD0004\ntype: uint16\ndimension: 3\nsizes: 256 256 256\nspacings: 1 1 1\n"
                b"encoding: raw\nendian: little\n\n")
        f.write(vol.tobytes())
    scene = {"volume": {"file": "synthetic-256.nrrd"},
             "transfer_function": {"points": [[0, 0, 0, 0, 0], [500, 0, 0, 0, 0], [1200, 0.9, 0.6, 0.4, 0.02],
                                              [2000, 1, 0.9, 0.7, 0.5], [3000, 1, 1, 1, 0.9]]},
             "camera": {"projection": "orthographic", "azimuth_deg": 30, "elevation_deg": 20},
             "render": {"method": "raycast-gpu", "mode": "composite", "step": 0.5, "early_termination": True},
             "output": {"width": 512, "height": 512}}
    path = os.path.join(folder, "synthetic-256.json")
    with open(path, "w") as f:
        json.dump(scene, f, indent=1)
    return path


def resolved(scene_path, overrides=()):
    """What the scene resolves to, from slicecast itself (`slicecast info SCENE.json`): presets
    expanded, the camera frame, the sample distance in mm, voxel (0, 0, 0)'s position."""
    cmd = [SLICECAST, "info", scene_path]
    for o in overrides:
        cmd += ["--set", o]
    return json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)


class VtkRenderer:
    """One of VTK's mappers set up for a resolved slicecast scene (composite or MIP)."""

    def __init__(self, info, mapper_kind, vol):
        nz, ny, nx = vol.shape
        img = vtk.vtkImageData()
        img.SetDimensions(nx, ny, nz)
        img.SetSpacing(*info["volume"]["spacing_mm"])
        img.SetOrigin(*info["volume"]["origin_mm"])
        arr = numpy_support.numpy_to_vtk(np.ascontiguousarray(vol).ravel(), deep=True)
        img.GetPointData().SetScalars(arr)
        self.image = img
        tf = info["transfer_function"]
        colour, opacity = vtk.vtkColorTransferFunction(), vtk.vtkPiecewiseFunction()
        for v, r, g, b, a in tf["points"]:
            colour.AddRGBPoint(v, r, g, b)
            opacity.AddPoint(v, a)
        prop = vtk.vtkVolumeProperty()
        prop.SetColor(colour)
        prop.SetScalarOpacity(opacity)
        prop.SetScalarOpacityUnitDistance(tf["opacity_unit_mm"])
        prop.SetInterpolationTypeToLinear()
        render = info["render"]
        # render.shading: VTK's own Blinn-Phong with the same coefficients and its default light,
        # a head light (the renderer makes one when it has none). Its normals and light are VTK's:
        # the images are alike, not equal (docs/PEERS.md).
        shading = render.get("shading") if render["mode"] == "composite" else None
        if shading:
            prop.ShadeOn()
            prop.SetAmbient(shading["ambient"])
            prop.SetDiffuse(shading["diffuse"])
            prop.SetSpecular(shading["specular"])
            prop.SetSpecularPower(shading["shininess"])
        else:
            prop.ShadeOff()
        if mapper_kind == "fixedpoint":
            m = vtk.vtkFixedPointVolumeRayCastMapper()
            m.SetNumberOfThreads(2)
        else:
            m = vtk.vtkOpenGLGPUVolumeRayCastMapper()
            m.SetUseJittering(0)
            m.LockSampleDistanceToInputSpacingOff()
        if render["mode"] == "mip":
            m.SetBlendModeToMaximumIntensity()
        elif render["mode"] != "composite":
            raise ValueError(f"VTK peer: mode {render['mode']} has no VTK counterpart here")
        m.SetInputData(img)
        m.SetSampleDistance(render["step_mm"])
        m.AutoAdjustSampleDistancesOff()
        if hasattr(m, "SetImageSampleDistance"):
            m.SetImageSampleDistance(1.0)
            m.SetMinimumImageSampleDistance(1.0)
            m.SetMaximumImageSampleDistance(1.0)
        volume = vtk.vtkVolume()
        volume.SetMapper(m)
        volume.SetProperty(prop)
        self.ren = vtk.vtkRenderer()
        self.ren.AddVolume(volume)
        self.ren.SetBackground(0, 0, 0)
        self.ren.SetBackgroundAlpha(0)
        w, h = info["output"]["width"], info["output"]["height"]
        self.win = vtk.vtkRenderWindow()
        self.win.SetOffScreenRendering(1)
        self.win.SetAlphaBitPlanes(1)
        self.win.SetSize(w, h)
        self.win.AddRenderer(self.ren)
        cam, c = info["camera"], self.ren.GetActiveCamera()
        eye = np.array(cam["eye_mm"])
        c.SetPosition(*eye)
        c.SetFocalPoint(*(eye + np.array(cam["forward"])))
        c.SetViewUp(*cam["up"])
        if cam["perspective"]:
            if "fov_deg" not in cam:
                raise ValueError("VTK peer: only the orbit camera's perspective (a vertical field of view) maps to VTK")
            c.ParallelProjectionOff()
            c.SetViewAngle(cam["fov_deg"])  # vertical, as slicecast's
        else:
            c.ParallelProjectionOn()
            c.SetParallelScale(cam["half_height_mm"])
        self.ren.ResetCameraClippingRange()
        self.flip = 1

    def frame(self):
        """One re-rendered frame: the camera turned by +-0.05 degrees so that nothing is cached."""
        c = self.ren.GetActiveCamera()
        c.Azimuth(0.05 * self.flip)
        self.flip = -self.flip
        t0 = time.perf_counter()
        self.win.Render()
        self.win.WaitForCompletion()
        return (time.perf_counter() - t0) * 1e3

    def rgba(self):
        """The frame as premultiplied RGBA in [0, 1], rows from the top (slicecast's output), of
        the scene's own view: after an odd number of frames the camera stands turned by 0.05
        degrees about a focal point 1 mm before the eye, which moves the image at the volume by
        about a pixel; it is turned back and rendered first."""
        if self.flip < 0:
            self.frame()
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(self.win)
        grab.SetInputBufferTypeToRGBA()
        grab.ReadFrontBufferOff()
        grab.Update()
        out = grab.GetOutput()
        w, h, _ = out.GetDimensions()
        a = numpy_support.vtk_to_numpy(out.GetPointData().GetScalars()).reshape(h, w, 4)
        return a[::-1].astype(np.float64) / 255.0  # VTK's rows start at the bottom

    def rgb(self):
        return self.rgba()[..., :3]


def write_exr_rgba(path, rgba):
    px = np.ascontiguousarray(rgba.astype(np.float32))
    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                 {"R": px[..., 0].copy(), "G": px[..., 1].copy(), "B": px[..., 2].copy(), "A": px[..., 3].copy()}).write(path)


def exr_rgb(path):
    f = OpenEXR.File(path)
    ch = f.channels()
    if "RGBA" in ch:
        px = ch["RGBA"].pixels
        return px[..., :3].astype(np.float64)
    return np.stack([ch[c].pixels for c in "RGB"], axis=-1).astype(np.float64)


def slicecast_bench(scene_path, method, frames):
    out = subprocess.run([SLICECAST, "bench", scene_path, "--frames", str(frames), "--set", "render.method=" + method],
                         capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        if line.startswith(method) or line.startswith("raycast") or line.startswith("slices"):
            cols = line.split()
            return float(cols[2])
    raise RuntimeError("no bench line in:\n" + out)


def median(v):
    v = sorted(v)
    return v[len(v) // 2] if len(v) % 2 else 0.5 * (v[len(v) // 2 - 1] + v[len(v) // 2])


def diff(image, reference):
    """`slicecast diff`'s figures: the sweep's RMSE, max abs, PSNR and SSIM (cpu/metrics.h)."""
    out = subprocess.run([SLICECAST, "diff", image, reference], capture_output=True, text=True).stdout
    get = lambda key: float(re.search(rf"^{key}\s+(\S+)", out, re.M).group(1))
    return {"rmse": get("rmse"), "max_abs": get("max abs"), "psnr": get("psnr"), "ssim": get("ssim")}


PEER_LABELS = {"fixedpoint": "VTK FixedPoint", "gpu": "VTK GPU mapper"}


def sweep_points(results_path, out_path, scene_names):
    """VTK's points for the sweep's charts (tools/results): for each named scene of the sweep's
    results, each step its raycast-gpu points tried, both mappers timed as the sweep times (2
    warm-up frames, the median of the sweep's frame count) and compared with the very reference
    image the sweep compared slicecast with. Scenes VTK cannot render here are reported and left."""
    with open(results_path) as f:
        results = json.load(f)
    frames = results["frames"]
    os.makedirs(os.path.join(ROOT, "out", "peers"), exist_ok=True)
    points = []
    for name in scene_names:
        ours = [p for p in results["points"] if p["scene"] == name and p["method"] == "raycast-gpu"
                and set(p["params"]) == {"render.step"}]
        if not ours:
            print(f"{name}: no raycast-gpu points in {results_path}; skipped")
            continue
        volumes = {}
        for p in sorted(ours, key=lambda q: -q["params"]["render.step"]):
            info = resolved(p["scene_file"], p["overrides"])
            vol_path = info["volume"]["file"]
            if not vol_path.endswith((".nrrd", ".nhdr")):
                print(f"{name}: {vol_path}: only NRRD volumes are read by this tool; skipped")
                break
            if vol_path not in volumes:
                volumes[vol_path] = read_nrrd(vol_path)[0]
            for kind in ("fixedpoint", "gpu"):
                r = VtkRenderer(info, kind, volumes[vol_path])
                r.frame()  # the first frame (set-up, shader compilation), apart as in the sweep
                r.frame(), r.frame()  # the sweep's 2 warm-up frames
                ms = [r.frame() for _ in range(frames)]
                exr = os.path.join(ROOT, "out", "peers", f"sweep-{name.replace(' ', '-')}-{kind}-step{p['params']['render.step']}.exr")
                write_exr_rgba(exr, r.rgba())
                e = diff(exr, p["reference_file"])
                points.append({"scene": name, "method": PEER_LABELS[kind], "params": p["params"], "peer": True,
                               "device": "VTK " + vtk.vtkVersion.GetVTKVersion() + (" (CPU, 2 threads)" if kind == "fixedpoint" else " (llvmpipe)"),
                               "median_ms": median(ms), "min_ms": min(ms), "max_ms": max(ms), **e,
                               "raycast_gpu_ms": p["median_ms"], "raycast_gpu_rmse": p["rmse"]})
                print(f"{name} / {PEER_LABELS[kind]} step {p['params']['render.step']}: {median(ms):.1f} ms, RMSE {e['rmse']:.3g}"
                      f" (raycast-gpu {p['median_ms']:.1f} ms, {p['rmse']:.3g})")
                del r
    with open(out_path, "w") as f:
        json.dump({"results": results_path, "frames": frames, "points": points}, f, indent=1)


def main():
    args = sys.argv[1:]
    if args[:1] == ["--sweep-points"]:
        # tools/peers/vtk --sweep-points RESULTS.json OUT.json SCENE_NAME...
        return sweep_points(args[1], args[2], args[3:])
    rounds, frames = 3, 5
    if "--rounds" in args:
        i = args.index("--rounds"); rounds = int(args[i + 1]); del args[i:i + 2]
    synthetic = "--synthetic" in args
    if synthetic:
        args.remove("--synthetic")
    scenes = args or [os.path.join(ROOT, "scenes", s) for s in ("lidc2-dvr.json", "lidc2-bone.json")]
    if synthetic:
        scenes.append(write_synthetic(os.path.join(ROOT, "out", "peers")))
    methods = ["raycast-gpu", "raycast-cpu"]
    print(f"VTK {vtk.vtkVersion.GetVTKVersion()}, {rounds} interleaved rounds of {frames} frames; medians of the rounds' medians")
    for scene_path in scenes:
        with open(scene_path) as f:
            scene = json.load(f)
        vol_path = os.path.normpath(os.path.join(os.path.dirname(scene_path), scene["volume"]["file"]))
        if not os.path.exists(vol_path):
            print(f"{scene_path}: skipped, {vol_path} is absent")
            continue
        vol, _ = read_nrrd(vol_path)
        info = resolved(scene_path)
        peers = {k: VtkRenderer(info, k, vol) for k in ("fixedpoint", "gpu")}
        for p in peers.values():
            p.frame(), p.frame()  # first frames: set-up and shader compilation
        times = {k: [] for k in list(peers) + methods}
        for _ in range(rounds):
            for k, p in peers.items():
                times[k].append(median([p.frame() for _ in range(frames)]))
            for m in methods:
                times[m].append(slicecast_bench(scene_path, m, frames))
        stem = os.path.join(ROOT, "out", "peers", os.path.basename(scene_path).replace(".json", ""))
        images = {}
        for m in methods:
            subprocess.run([SLICECAST, "render", scene_path, "-o", f"{stem}.{m}.exr", "--no-preview", "--set", "render.method=" + m],
                           check=True, capture_output=True)
            images[m] = np.clip(exr_rgb(f"{stem}.{m}.exr"), 0, 1)
        # The converged render: the CPU reference at a sixteenth of the step, every sample taken.
        fine = scene["render"].get("step", 0.5) / 16
        subprocess.run([SLICECAST, "render", scene_path, "-o", f"{stem}.converged.exr", "--no-preview", "--set",
                        "render.method=raycast-cpu", "--set", f"render.step={fine}", "--set", "render.skip_empty=false"],
                       check=True, capture_output=True)
        converged = np.clip(exr_rgb(f"{stem}.converged.exr"), 0, 1)
        ref = images["raycast-gpu"]
        base = median(times["raycast-gpu"])
        print(f"\n{os.path.basename(scene_path)} ({vol.shape[2]}x{vol.shape[1]}x{vol.shape[0]} {vol.dtype}, "
              f"{scene['output']['width']}x{scene['output']['height']}, step {scene['render'].get('step', 0.5)})")
        print(f"{'renderer':28s} {'median ms':>10s} {'rounds':>24s} {'x raycast-gpu':>14s} {'RMSE vs raycast-gpu':>20s}"
              f" {'RMSE vs converged':>18s}")
        rmse = lambda a, b: math.sqrt(np.mean((a - b) ** 2))
        for k in list(peers) + methods:
            label = {"fixedpoint": "VTK FixedPoint (CPU, 2 thr)", "gpu": "VTK GPU mapper (llvmpipe)"}.get(k, "slicecast " + k)
            img = np.clip(peers[k].rgb(), 0, 1) if k in peers else images[k]
            vs_gpu = "" if k == "raycast-gpu" else f"{rmse(img, ref):.4f}"
            rs = "/".join(f"{t:.0f}" for t in times[k])
            print(f"{label:28s} {median(times[k]):10.1f} {rs:>24s} {median(times[k]) / base:14.2f} {vs_gpu:>20s}"
                  f" {rmse(img, converged):18.4f}")


if __name__ == "__main__":
    main()
