"""The Python module (docs/PYTHON.md) against the command line and the C++ loaders.

Run by ctest (tests/CMakeLists.txt) with the built module on PYTHONPATH, SLICECAST_BIN naming the
command-line tool and the validation layer on; every test ends by checking that the layer reported
no error.
"""
import json
import os
import subprocess
import threading
import time
import _thread

import numpy as np
import pytest

os.environ.setdefault("SLICECAST_VALIDATION", "1")
import slicecast  # noqa: E402

BIN = os.environ.get("SLICECAST_BIN", os.path.join(os.path.dirname(__file__), "../../build/slicecast"))

PHANTOM = {"phantom": "shepp-logan", "size": [24, 24, 24]}


def scene(method="raycast-gpu", mode="composite", size=(40, 32), phantom=True, **extra):
    """A small scene; phantom=False for a volume given as the argument."""
    s = {"render": {"method": method, "mode": mode, "step": 1}, "output": {"width": size[0], "height": size[1]}}
    if phantom:
        s["volume"] = dict(PHANTOM)
    for k, v in extra.items():
        s.setdefault(k, {}).update(v)
    return s


@pytest.fixture(scope="module")
def renderer():
    return slicecast.Renderer()


@pytest.fixture(autouse=True)
def no_validation_errors():
    before = slicecast._validation_errors()
    yield
    assert slicecast._validation_errors() == before, "the Vulkan validation layer reported an error"


def blobs(shape=(12, 14, 16)):
    """Integer values 0..200 that every dtype below holds exactly."""
    z, y, x = np.indices(shape)
    v = 200 * np.exp(-((x - 8) ** 2 + (y - 6) ** 2 + (z - 5) ** 2) / 18.0)
    return np.round(v).astype(np.int64)


def cli_render(tmp_path, s, name="cli"):
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(s))
    out = tmp_path / f"{name}.exr"
    subprocess.run([BIN, "render", str(path), "-o", str(out), "--no-preview"], check=True, capture_output=True)
    return slicecast.read_exr(str(out)), path


@pytest.mark.parametrize("method,mode", [("raycast-gpu", "composite"), ("raycast-cpu", "composite"),
                                         ("slices-va3d", "composite"), ("raycast-gpu", "xray"),
                                         ("shells", "mip")])
def test_frame_is_the_cli_exr_bit_for_bit(renderer, tmp_path, method, mode):
    s = scene(method, mode, camera={"azimuth_deg": 30, "elevation_deg": 20})
    want, path = cli_render(tmp_path, s)
    got = renderer.render(s)
    assert got.dtype == np.float32
    assert got.shape == (32, 40, 2 if mode == "xray" else 4)
    assert np.array_equal(got, want)
    assert np.array_equal(renderer.render(str(path)), want)  # the scene as a file


def test_a_lit_frame_is_the_cli_exr_and_differs_from_the_unlit(renderer, tmp_path):
    lit = scene("raycast-gpu", render={"shading": {"gradient_threshold": 1e-3}}, camera={"azimuth_deg": 30})
    want, _ = cli_render(tmp_path, lit)
    got = renderer.render(lit)
    assert np.array_equal(got, want)
    assert not np.array_equal(got, renderer.render(scene("raycast-gpu", camera={"azimuth_deg": 30})))


def test_poses_are_single_frames_and_the_cli_sequence(renderer, tmp_path):
    s = scene("raycast-gpu")
    poses = [{"azimuth_deg": a, "elevation_deg": e} for a, e in [(0, 0), (45, 10), (200, -30)]]
    frames = renderer.render_poses(s, poses)
    assert frames.shape == (3, 32, 40, 4)
    for f, p in zip(frames, poses):
        one = json.loads(json.dumps(s))
        one["camera"] = p
        assert np.array_equal(f, renderer.render(one))
    pose_file = tmp_path / "poses.json"
    pose_file.write_text(json.dumps([dict(p, name=f"p{i}") for i, p in enumerate(poses)]))
    scene_file = tmp_path / "s.json"
    scene_file.write_text(json.dumps(s))
    subprocess.run([BIN, "render", str(scene_file), "--poses", str(pose_file), "--out-dir", str(tmp_path / "seq")],
                   check=True, capture_output=True)
    for i in range(3):
        assert np.array_equal(frames[i], slicecast.read_exr(str(tmp_path / "seq" / f"p{i}.exr")))
    assert np.array_equal(renderer.render_poses(s, str(pose_file)), frames)
    table = np.array([(0, 0), (45, 10), (200, -30)], dtype=[("azimuth_deg", "f8"), ("elevation_deg", "f8")])
    assert np.array_equal(renderer.render_poses(s, table), frames)  # a structured array


def orbit_matrix(azimuth_deg, elevation_deg, distance, fov_deg, w, h):
    """P = K [R | -R eye] of the orbit camera (docs/CONVENTIONS.md): focal length in pixels
    h / (2 tan(fov / 2)), principal point the image centre, R's rows right, down, forward."""
    a, e = np.radians(azimuth_deg), np.radians(elevation_deg)
    offset = np.array([np.sin(a) * np.cos(e), -np.cos(a) * np.cos(e), np.sin(e)])
    eye, forward = distance * offset, -offset
    right = np.cross(forward, [0, 0, 1.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    f = h / (2 * np.tan(np.radians(fov_deg) / 2))
    K = np.array([[f, 0, w / 2], [0, f, h / 2], [0, 0, 1]])
    R = np.stack([right, down, forward])
    return K @ np.hstack([R, -(R @ eye)[:, None]])


def test_projection_matrices_are_poses(renderer, tmp_path):
    """An (N, 3, 4) array is N matrix cameras: each frame is that matrix's single render and the
    CLI's pose file of the same rows; and each is its orbit view (within float rounding of rays)."""
    s = scene("raycast-gpu", mode="xray", camera={"azimuth_deg": 0, "distance_mm": 500})
    views = [(0, 0), (45, 10), (200, -30)]
    P = np.stack([orbit_matrix(a, e, 500, 30, 40, 32) for a, e in views])
    frames = renderer.render_poses(s, P)
    assert frames.shape == (3, 32, 40, 2)
    for f, m, (a, e) in zip(frames, P, views):
        one = json.loads(json.dumps(s))
        one["camera"] = {"projection": "matrix", "matrix": m.tolist()}
        assert np.array_equal(f, renderer.render(one))
        orbit = renderer.render(scene("raycast-gpu", mode="xray", camera={"azimuth_deg": a, "elevation_deg": e, "distance_mm": 500}))
        # The float lens vectors differ from the orbit's by a few float roundings (1e-7 relative):
        # samples move by about 1e-7 of 500 mm, L by far less than 1e-4 of its largest value.
        assert orbit[..., 0].max() > 0.1
        assert np.abs(f - orbit).max() <= 1e-4 * orbit[..., 0].max()
    rows = "name,matrix\n" + "".join(f"m{i}," + " ".join(repr(x) for x in m.ravel()) + "\n" for i, m in enumerate(P))
    (tmp_path / "poses.csv").write_text(rows)
    (tmp_path / "s.json").write_text(json.dumps(s))
    subprocess.run([BIN, "render", str(tmp_path / "s.json"), "--poses", str(tmp_path / "poses.csv"), "--out-dir", str(tmp_path / "seq")],
                   check=True, capture_output=True)
    for i in range(3):
        assert np.array_equal(frames[i], slicecast.read_exr(str(tmp_path / "seq" / f"m{i}.exr")))
    # From a C-arm scene, whose detector's pixels set the image size, matrices keep that size.
    carm = scene("raycast-gpu", mode="xray", size=(40, 32), camera={
        "projection": "detector", "source_to_detector_mm": 750, "source_to_isocenter_mm": 500,
        "detector": {"pixels": [40, 32], "spacing_mm": [8, 8]}})
    del carm["output"]
    assert np.array_equal(renderer.render_poses(carm, P), frames)


def test_batches_render_the_frames_of_single_poses(renderer):
    poses = [{"azimuth_deg": a} for a in range(0, 350, 50)]  # 7: a batch of 4 and one of 3
    one = renderer.render_poses(scene("raycast-gpu", mode="xray"), poses)
    four = renderer.render_poses(scene("raycast-gpu", mode="xray", render={"batch": 4}), poses)
    assert np.array_equal(one, four)
    assert not np.array_equal(four[0], four[1])


def test_every_dtype_renders_the_same_values(renderer):
    values = blobs()
    s = scene("raycast-cpu", phantom=False, transfer_function={"points": [[0, 0, 0, 0, 0], [200, 1, 0.8, 0.6, 0.5]]})
    images = {}
    for dtype in [np.uint8, np.int8, np.uint16, np.int16, np.int32, np.uint32, np.float32, np.float64]:
        a = (values // 2 if dtype == np.int8 else values).astype(dtype)
        v = slicecast.Volume(a, spacing_mm=(0.5, 0.6, 0.7))
        assert v.shape == a.shape
        kept = np.dtype(dtype).name if np.dtype(dtype).itemsize <= 2 or dtype == np.float32 else "float32"
        assert v.dtype == kept
        assert np.array_equal(v.array, a.astype(kept))
        if dtype != np.int8:
            images[np.dtype(dtype).name] = renderer.render(s, volume=v)
    first = images["uint8"]
    assert first[..., 3].max() > 0.1  # something was rendered
    for name, img in images.items():
        assert np.array_equal(img, first), name


def test_arrays_are_shared_not_copied():
    a = blobs().astype(np.int16)
    v = slicecast.Volume(a)
    assert np.shares_memory(v.array, a)
    assert not v.array.flags.writeable
    assert not np.shares_memory(slicecast.Volume(a, copy=True).array, a)
    strided = a[:, :, ::2]  # not C order: copied into it
    w = slicecast.Volume(strided)
    assert not np.shares_memory(w.array, a) and np.array_equal(w.array, strided)
    big_endian = a.astype(">i2")
    assert np.array_equal(slicecast.Volume(big_endian).array, a)
    del a  # the volume keeps the array alive
    assert v.array.sum() == blobs().sum()


def test_array_and_file_render_alike(renderer, tmp_path):
    values = blobs().astype(np.uint16)
    nrrd = tmp_path / "v.nrrd"
    nz, ny, nx = values.shape
    header = (f"NRRD0004\ntype: uint16\ndimension: 3\nsizes: {nx} {ny} {nz}\nspacings: 0.5 0.6 0.7\n"
              "endian: little\nencoding: raw\n\n")
    nrrd.write_bytes(header.encode() + values.astype("<u2").tobytes())
    loaded = slicecast.load(str(nrrd))
    assert loaded.shape == values.shape and loaded.dtype == "uint16" and loaded.spacing_mm == (0.5, 0.6, 0.7)
    assert np.array_equal(loaded.array, values)
    tf = {"points": [[0, 0, 0, 0, 0], [200, 1, 0.8, 0.6, 0.5]]}
    s = scene("raycast-gpu", phantom=False, transfer_function=tf)
    from_array = renderer.render(s, volume=slicecast.Volume(values, spacing_mm=(0.5, 0.6, 0.7)))
    s_file = json.loads(json.dumps(s))
    s_file["volume"] = {"file": str(nrrd)}
    assert np.array_equal(from_array, renderer.render(s_file))
    assert np.array_equal(from_array, renderer.render(s, volume=loaded))


def test_patient_frame_from_origin_and_direction(renderer):
    # The same voxels stored with x and z swapped, and the direction saying so: in the patient
    # frame both lie at the same place, so the CPU reference renders the same frame.
    a = blobs().astype(np.float32)
    origin = (10.0, -20.0, 30.0)
    v = slicecast.Volume(a, spacing_mm=(0.5, 0.6, 0.7), origin_mm=origin)
    b = np.ascontiguousarray(a.transpose(2, 1, 0))
    swap = np.array([[0, 0, 1], [0, 1, 0], [1, 0, 0]], dtype=float)  # columns: b's x axis is world z
    w = slicecast.Volume(b, spacing_mm=(0.7, 0.6, 0.5), origin_mm=origin, direction=swap)
    assert v.origin_mm == origin and w.origin_mm == origin
    assert np.array_equal(w.direction, swap)
    s = scene("raycast-cpu", phantom=False, transfer_function={"points": [[0, 0, 0, 0, 0], [200, 1, 0.8, 0.6, 0.5]]},
              camera={"azimuth_deg": 40, "elevation_deg": 25}, volume={"frame": "patient"})
    one, other = renderer.render(s, volume=v), renderer.render(s, volume=w)
    assert one[..., 3].max() > 0.1
    # Float sums taken along the same rays in the same order: the CPU reference agrees exactly.
    assert np.array_equal(one, other)


@pytest.mark.parametrize("call,message", [
    (lambda r: slicecast.Volume(np.zeros((4, 4))), "array: must have 3 dimensions"),
    (lambda r: slicecast.Volume(np.zeros((2, 2, 2), dtype=bool)), "dtype bool is not a voxel type"),
    (lambda r: slicecast.Volume(np.zeros((2, 2, 2), dtype=np.int64)), "dtype int64 is not a voxel type"),
    (lambda r: slicecast.Volume(np.full((2, 2, 2), np.nan, dtype=np.float32)), "NaN or infinite"),
    (lambda r: slicecast.Volume(np.zeros((2, 2, 2)), spacing_mm=(1, 0, 1)), "spacing_mm: each must be positive"),
    (lambda r: slicecast.Volume(np.zeros((2, 2, 2)), spacing_mm=(1, 1)), "spacing_mm: needs 3 numbers"),
    (lambda r: slicecast.Volume(np.zeros((2, 2, 2)), direction=np.zeros((3, 3))), "direction"),
    (lambda r: slicecast.load("/nonexistent/ct.nrrd"), "/nonexistent/ct.nrrd"),
    (lambda r: r.render({"camera": {"fov_deg": -1}, "volume": PHANTOM}), "camera.fov_deg"),
    (lambda r: r.render({"volume": PHANTOM, "colour": 1}), "colour"),
    (lambda r: r.render("/nonexistent/scene.json"), "/nonexistent/scene.json"),
    (lambda r: r.render({"volume": PHANTOM}, volume=slicecast.Volume(np.zeros((2, 2, 2)))), "volume.phantom"),
    (lambda r: r.render_poses({"volume": PHANTOM}, [{"azimuth": 3}]), "poses: pose 0: azimuth: unknown key"),
    (lambda r: r.render_poses({"volume": PHANTOM}, []), "no poses"),
    (lambda r: r.render_poses({"volume": PHANTOM}, np.zeros((2, 3))), "shape (N, 3, 4)"),
    (lambda r: r.render_poses({"volume": PHANTOM}, np.zeros((2, 3, 4))), "poses: pose 0: camera.matrix: its left 3 x 3 block is singular"),
])
def test_bad_input_raises_value_error_with_the_line(renderer, call, message):
    with pytest.raises(ValueError) as e:
        call(renderer)
    assert message in str(e.value)
    assert "\n" not in str(e.value)


def test_the_renderer_still_works_after_an_error(renderer):
    with pytest.raises(ValueError):
        renderer.render({"volume": PHANTOM, "render": {"method": "nonesuch"}})
    assert renderer.render(scene()).shape == (32, 40, 4)


def resident_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def growth_over(method, size, settle, frames):
    """Resident bytes gained over `frames` orbit renders, after `settle` renders for the driver's
    caches, the allocator's pools (and, for raycast-gpu, lavapipe's hold) to reach their size."""
    r = slicecast.Renderer()
    s = scene(method, size=size)
    before = 0
    for i in range(settle + frames):
        if i == settle:
            before = resident_bytes()
        s["camera"] = {"azimuth_deg": i % 360}
        r.render(s)
    return resident_bytes() - before


# raycast-gpu has its own bound below: on lavapipe each dispatch holds memory until the pipeline
# is rebuilt (docs/PYTHON.md, "Memory"); the module's own path (scene, frame, array) is the same
# for every method.
@pytest.mark.parametrize("method", ["raycast-cpu", "slices-va3d"])
def test_no_memory_grows_over_1000_renders(method):
    grown = growth_over(method, (32, 32), 50, 1000)
    # A frame is 32 x 32 x 4 floats = 16 KiB: leaking one per render would add 16 MiB. 4 MiB
    # leaves room for the allocator's own growth and catches any leak of 4 KiB or more a render.
    assert grown < 4 << 20, f"resident memory grew by {grown / 2**20:.1f} MiB over 1000 renders"


def test_raycast_gpu_memory_stays_bounded():
    grown = growth_over("raycast-gpu", (64, 64), 600, 1200)
    # Leaking the 64 KiB frame would add 75 MiB over 1200 renders, and the driver's hold without
    # the rebuilds 0.33 MB a frame, 390 MiB; measured with them: about 12 MiB per 1000 frames
    # (docs/PYTHON.md). 32 MiB is between.
    assert grown < 32 << 20, f"resident memory grew by {grown / 2**20:.1f} MiB over 1200 raycast-gpu renders"


def test_keyboard_interrupt_stops_a_batch(renderer):
    s = scene("raycast-gpu", size=(64, 64))
    poses = [{"azimuth_deg": i} for i in range(400)]
    start = time.perf_counter()
    renderer.render_poses(s, poses[:20])
    per_frame = (time.perf_counter() - start) / 20
    timer = threading.Timer(20 * per_frame, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        renderer.render_poses(s, poses)
    stopped = time.perf_counter() - start
    timer.join()
    assert stopped < 200 * per_frame, "the batch ran on past the interrupt"
    assert renderer.render(s).shape == (64, 64, 4)  # and the renderer still renders


def test_the_gil_is_released_while_rendering(renderer):
    took = {}

    def work(s):
        t = time.perf_counter()
        renderer.render(s)
        took["s"] = time.perf_counter() - t

    # A frame long enough to see a stall in (at least 0.3 s), however fast the machine.
    for side in (256, 512, 1024, 2048):
        s = scene("raycast-cpu", size=(side, side), render={"step": 0.02})
        thread = threading.Thread(target=work, args=(s,))
        gaps, last = [], time.perf_counter()
        thread.start()
        while thread.is_alive():
            now = time.perf_counter()
            gaps.append(now - last)
            last = now
            time.sleep(0.001)
        thread.join()
        if took["s"] > 0.3:
            break
    assert took["s"] > 0.3, "no frame was long enough to tell"
    # Holding the GIL, the render would stop this loop for its whole length.
    assert max(gaps) < took["s"] / 4, f"the main thread stalled {max(gaps):.3f} s of a {took['s']:.3f} s render"


def test_threads_share_a_renderer(renderer):
    scenes = [scene("raycast-gpu", camera={"azimuth_deg": 20 * i}) for i in range(6)]
    want = [renderer.render(s) for s in scenes]
    got = [None] * len(scenes)

    def work(i):
        got[i] = renderer.render(scenes[i])

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(scenes))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for w, g in zip(want, got):
        assert np.array_equal(w, g)


def test_the_readme_example_runs(tmp_path, monkeypatch):
    readme = open(os.path.join(os.path.dirname(__file__), "../../README.md")).read()
    code = readme.split("```python\n", 1)[1].split("```", 1)[0]
    hu = (blobs((20, 24, 28)) * 8 - 1000).astype("<i2")  # air to bone, in HU
    nz, ny, nx = hu.shape
    header = f"NRRD0004\ntype: int16\ndimension: 3\nsizes: {nx} {ny} {nz}\nspacings: 1 1 1.5\nendian: little\nencoding: raw\n\n"
    (tmp_path / "ct.nrrd").write_bytes(header.encode() + hu.tobytes())
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")  # plt.show() draws nowhere
    names = {}
    exec(code, names)
    assert names["drr"].shape == (256, 256, 2) and names["drr"][..., 0].max() > 0
    assert names["frame"].shape == (256, 256, 4) and names["frame"][..., 3].max() > 0
    assert names["turntable"].shape == (12, 256, 256, 4)


def test_register_recovers_a_known_pose_like_the_cli(renderer, tmp_path):
    """renderer.register (docs/REGISTRATION.md) on a target rendered at a known pose: near it
    (the bound of cli.register: rotation entries within 1e-3, translation within 0.2 mm), with a
    band of invalid rows too; and the transform `slicecast register` gives for the same inputs,
    bit for bit (the same search on one device)."""
    s = {"volume": {"phantom": "shepp-logan", "size": [40, 40, 40]}, "xray": {"mu_scale": 0.02},
         "camera": {"projection": "detector", "source_to_isocenter_mm": 800, "source_to_detector_mm": 1000,
                    "detector": {"pixels": [48, 32], "spacing_mm": [8, 8]}, "primary_deg": -30},
         "render": {"method": "raycast-gpu", "mode": "xray", "step": 1}}
    c, si = np.cos(np.radians(3)), np.sin(np.radians(3))
    truth = np.array([[1, 0, 0, 4], [0, c, -si, -2], [0, si, c, 3], [0, 0, 0, 1.0]])
    moved = json.loads(json.dumps(s))
    moved["volume"]["transform"] = truth.tolist()
    levels = [(4, 1.0), (2, 1.0), (1, 1.0)]
    target, moved_path = cli_render(tmp_path, moved, "moved")
    got = renderer.register(s, target[:, :, 0], np.eye(4), levels=levels)
    masked = target[:, :, 0].copy()
    masked[:4, :] = np.nan  # a collimated edge
    got_masked = renderer.register(s, masked, np.eye(4), levels=levels)
    for r in (got, got_masked):
        assert np.abs(r["transform"][:3, :3] - truth[:3, :3]).max() < 1e-3
        assert np.abs(r["transform"][:3, 3] - truth[:3, 3]).max() < 0.2
        assert r["drrs"] == sum(level["evaluations"] for level in r["levels"])
        assert [level["width"] for level in r["levels"]] == [12, 24, 48]
    (tmp_path / "s.json").write_text(json.dumps(s))
    (tmp_path / "init.json").write_text(json.dumps(np.eye(4).tolist()))
    subprocess.run([BIN, "register", str(tmp_path / "s.json"), "--target", str(tmp_path / "moved.exr"), "--init",
                    str(tmp_path / "init.json"), "-o", str(tmp_path / "result.json"), "--levels", "4,2,1", "--steps", "1,1,1"],
                   check=True, capture_output=True)
    cli = json.loads((tmp_path / "result.json").read_text())
    assert np.array_equal(np.array(cli["transform"]), got["transform"])
    assert cli["drrs"] == got["drrs"]
    with pytest.raises(ValueError, match="init: transform: must be rigid"):
        renderer.register(s, target[:, :, 0], np.diag([1, 1, 2, 1.0]))
    with pytest.raises(ValueError, match="target: 47 x 32 pixels"):
        renderer.register(s, target[:, 1:, 0], np.eye(4))
    with pytest.raises(ValueError, match="target: no valid pixel"):
        renderer.register(s, np.full((32, 48), np.nan), np.eye(4))
