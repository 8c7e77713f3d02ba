#!/usr/bin/python3
"""Charts and docs/RESULTS.md from a results.json of `slicecast bench --sweep` (docs/RESULTS.md
is written by this script; do not edit it by hand). Usage:
tools/charts.py OUT_DIR DOC.md RESULTS.json... [--peers PEERS.json...]: a peer's points (tools/peers/vtk
--sweep-points) join their scene's chart and tables, compared with the same reference images."""
import json
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")  # headless
matplotlib.rcParams["svg.hashsalt"] = "slicecast"  # the same results give the same files
import matplotlib.pyplot as plt  # noqa: E402


SHORT = {"render.fli.position_filter": "pos", "render.fli.direction_filter": "dir", "build.overlap_fraction": "overlap"}


def label(point):
    params = ", ".join(f"{SHORT.get(k, k.split('.')[-1])} {v}" for k, v in point["params"].items() if k != "camera.azimuth_deg")
    return point["method"] + (f" ({params})" if params else "")


def fli_charts(scene, points, out_dir):
    """Database memory and precomputation time against error, one series per block size."""
    names = []
    for key, xlabel, scale in (("bytes", "database MiB", 1 / 2**20), ("build_s", "precomputation seconds", 1)):
        fig, ax = plt.subplots(figsize=(7, 4.5))
        by_block = defaultdict(list)
        for p in points:
            by_block[p["fli"]["build"].get("block")].append(p)
        for block, ps in sorted(by_block.items()):
            ax.scatter([q["fli"][key] * scale for q in ps], [q["rmse"] for q in ps], label=f"block {block}", s=14)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("RMSE against the exact image")
        ax.set_title(f"{scene}: fragmented-line database")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
        names.append(save(fig, out_dir, f"fli-{key}-" + scene.replace(" ", "-")))
    return names


def direction_series(points):
    """Points that differ only in the angular resolution, grouped by everything else about them."""
    series = defaultdict(list)
    for p in points:
        b = p["fli"]["build"]
        if "res" not in b:
            continue
        others = {k: v for k, v in b.items() if k != "res"}
        others.setdefault("directions", "theta-phi")
        key = json.dumps({"build": others, "render": {k: v for k, v in p["params"].items() if not k.startswith("build.")}}, sort_keys=True)
        series[key].append(p)
    return {k: sorted(v, key=lambda q: q["fli"]["build"]["res"]) for k, v in series.items() if len(v) > 1}


def fli_direction_chart(scene, points, out_dir):
    """Error against the angular resolution, one line per direction grid and the rest of the build."""
    series = direction_series(points)
    if not series:
        return None, []
    fig, ax = plt.subplots(figsize=(7, 4.5))
    rows = []
    for key, ps in sorted(series.items()):
        k = json.loads(key)
        name = f"{k['build']['directions']}, block {k['build'].get('block')}, " + ", ".join(
            f"{SHORT.get(n, n)} {v}" for n, v in k["render"].items())
        ax.plot([q["fli"]["build"]["res"] for q in ps], [q["rmse"] for q in ps], "o-" if k["build"]["directions"] == "octahedral" else "s--",
                label=name, ms=4)
        rows += [(k, q) for q in ps]
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("angular resolution N (N x N directions over the hemisphere)")
    ax.set_ylabel("RMSE against the reference")
    ax.set_title(f"{scene}: direction grids")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6)
    return save(fig, out_dir, "fli-directions-" + scene.replace(" ", "-")), rows


def direction_table(rows):
    """RMSE of the two grids side by side, per build and resolution."""
    table = defaultdict(dict)
    for k, q in rows:
        others = {"block": k["build"].get("block"), **k["render"]}
        table[(json.dumps(others, sort_keys=True), q["fli"]["build"]["res"])][k["build"]["directions"]] = q
    lines = ["| build and filters | N | theta-phi RMSE | octahedral RMSE | octahedral / theta-phi |", "|---|---|---|---|---|"]
    for (others, res), grids in sorted(table.items(), key=lambda t: (t[0][0], t[0][1])):
        if len(grids) < 2:
            continue
        o = json.loads(others)
        name = ", ".join(f"{SHORT.get(n, n.split('.')[-1])} {v}" for n, v in o.items())
        tp, oc = grids["theta-phi"]["rmse"], grids["octahedral"]["rmse"]
        lines.append(f"| {name} | {res} | {tp:.4g} | {oc:.4g} | {oc / tp:.3f} |")
    return lines if len(lines) > 2 else []


def save(fig, out_dir, name):
    for ext in ("png", "svg"):
        meta = {"Date": None} if ext == "svg" else {"Software": None}
        fig.savefig(os.path.join(out_dir, f"{name}.{ext}"), dpi=100, bbox_inches="tight", metadata=meta)
    plt.close(fig)
    return name


def pareto(points):
    """Points no other point beats on both time and error."""
    front = []
    for p in sorted(points, key=lambda q: (q["median_ms"], q["rmse"])):
        if not front or p["rmse"] < front[-1]["rmse"]:
            front.append(p)
    return front


def series_label(point):
    """A point's method and settings without its refinement parameter: one line per such series,
    so that a method's filters or classifications are not joined into one zig-zag. Fragmented-line
    points stay one series: each has its own database, and their own charts separate them."""
    if point["method"] == "fli":
        return "fli"
    params = ", ".join(f"{SHORT.get(k, k.split('.')[-1])} {v}" for k, v in point["params"].items()
                       if k not in REFINE and k != "camera.azimuth_deg")
    return point["method"] + (f" ({params})" if params else "")


def speed_accuracy_chart(scene, points, out_dir):
    fig, ax = plt.subplots(figsize=(7, 4.5))
    by_method = defaultdict(list)
    for p in points:
        by_method[series_label(p)].append(p)
    for method, ps in sorted(by_method.items()):
        ps.sort(key=lambda q: q["median_ms"])
        peer = ps[0].get("peer", False)
        ax.plot([q["median_ms"] for q in ps], [max(q["rmse"], 1e-9) for q in ps], "s:" if peer else "o-",
                label=method + (" (peer)" if peer else ""), ms=7 if peer else 6, mfc="none" if peer else None)
    front = pareto(points)
    ax.plot([q["median_ms"] for q in front], [max(q["rmse"], 1e-9) for q in front], "k--", lw=1, label="Pareto front")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("median milliseconds per frame")
    ax.set_ylabel("RMSE against the converged reference")
    ax.set_title(scene)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return save(fig, out_dir, "speed-" + scene.replace(" ", "-"))


def stability_chart(scene, points, out_dir):
    fig, ax = plt.subplots(figsize=(7, 4))
    by_method = defaultdict(list)
    for p in points:
        by_method[label(p)].append(p)
    for method, ps in sorted(by_method.items()):
        ps.sort(key=lambda q: q["params"]["camera.azimuth_deg"])
        ax.plot([q["params"]["camera.azimuth_deg"] for q in ps], [q["rmse"] for q in ps], "o-", label=method)
    ax.set_xlabel("view azimuth (degrees)")
    ax.set_ylabel("RMSE against the reference")
    ax.set_title(scene)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return save(fig, out_dir, "stability-" + scene.replace(" ", "-"))


# Refinement parameters: a finer step, or more slices, must not make a point worse (issue 10).
REFINE = {"render.step": -1, "render.slices": +1}  # +1: larger is finer; -1: smaller is finer
# How much an error may grow at one refinement before the report calls it an anomaly: a 10% noise
# margin, as tests/renderer/test_convergence.cpp allows, plus the smallest error worth reporting.
GROWTH_MARGIN, GROWTH_FLOOR = 0.10, 1e-6
# Anomalies whose cause is measured and documented, by (method, refined key).
EXPLAINED = {
    ("slices-oa2d-trilinear", "render.slices"):
        "slice counts other than m (L - 1) + 1 leave the L voxel layers, so a larger count is no refinement of a "
        "smaller one (docs/SLICING.md, Accuracy: the maxima and narrow peaks sit on the layers)",
}


def anomalies(points):
    """Points whose error grew from the next coarser point of the same method and settings."""
    series = defaultdict(list)
    for p in points:
        keys = [k for k in REFINE if k in p["params"]]
        if len(keys) != 1:
            continue
        rest = tuple(sorted((k, json.dumps(v)) for k, v in p["params"].items() if k != keys[0]))
        series[(p["method"], keys[0], rest)].append(p)
    found = []
    for (method, key, _), ps in series.items():
        ps.sort(key=lambda q: REFINE[key] * q["params"][key])  # coarse to fine
        for coarse, fine in zip(ps, ps[1:]):
            if fine["rmse"] > coarse["rmse"] * (1 + GROWTH_MARGIN) + GROWTH_FLOOR:
                found.append((coarse, fine, key))
    return found


def anomaly_section(scenes):
    lines = ["## Anomalies: error that grows as the step is refined", "",
             f"A point is listed where its RMSE exceeds that of the next coarser point of the same method and "
             f"settings by more than {GROWTH_MARGIN:.0%} plus {GROWTH_FLOOR:g}.", ""]
    rows = [(scene, c, f, key) for scene, points in scenes.items() for c, f, key in anomalies(points)]
    if not rows:
        return lines + ["None.", ""]
    lines += ["| scene | point | coarser | RMSE coarser | RMSE finer | explained |", "|---|---|---|---|---|---|"]
    for scene, c, f, key in rows:
        why = EXPLAINED.get((f["method"], key), "**not explained**")
        lines.append(f"| {scene} | {label(f)} | {key.split('.')[-1]} {c['params'][key]} | {c['rmse']:.3g} | {f['rmse']:.3g} | {why} |")
    unexplained = sum((f["method"], key) not in EXPLAINED for _, _, f, key in rows)
    return lines + ["", f"{len(rows)} anomalies, {unexplained} not explained.", ""]


# An RMSE a display cannot show: under half a step of an 8-bit channel.
DISPLAY_RMSE = 0.5 / 255


def picks_section(scenes):
    """Which method to pick for which need, from every non-stability scene's points."""
    lines = ["## Which method for which need", "",
             f"Per scene, from the points below: the fastest point of all; the fastest whose RMSE is under half "
             f"an 8-bit step ({DISPLAY_RMSE:.2g}: frames to look at, where a display could not show the difference), "
             "or '—' where none is; and the most accurate.", "",
             "| scene | fastest | fastest under half an 8-bit step | most accurate |", "|---|---|---|---|"]
    on_front = defaultdict(int)
    fastest_good = defaultdict(int)
    n_scenes = 0
    for scene, points in scenes.items():
        if any("camera.azimuth_deg" in p["params"] for p in points):
            continue
        n_scenes += 1
        fast = min(points, key=lambda q: q["median_ms"])
        best = min(points, key=lambda q: q["rmse"])
        good = [p for p in points if p["rmse"] <= DISPLAY_RMSE]
        pick = min(good, key=lambda q: q["median_ms"]) if good else None
        cell = lambda q: f"{label(q)}: {q['median_ms']:.1f} ms, RMSE {q['rmse']:.2g}"
        lines.append(f"| {scene} | {cell(fast)} | {cell(pick) if pick else '—'} | {cell(best)} |")
        for m in {p["method"] for p in pareto(points)}:
            on_front[m] += 1
        if pick:
            fastest_good[pick["method"]] += 1
    lines += ["", "How often each method is on a scene's Pareto front (no other point is both faster and more "
              f"accurate), over {n_scenes} scenes: " + ", ".join(f"{m} {n}" for m, n in sorted(on_front.items(), key=lambda t: -t[1])) + "."]
    if fastest_good:
        lines.append("Fastest under half an 8-bit step: " +
                     ", ".join(f"{m} in {n} scene{'s' if n > 1 else ''}" for m, n in sorted(fastest_good.items(), key=lambda t: -t[1])) + ".")
    return lines + [""]


def main(out_dir, doc_path, *paths):
    results_paths = paths[:paths.index("--peers")] if "--peers" in paths else paths
    peer_paths = paths[len(results_paths) + 1:]
    results = {"sweep": ", ".join(results_paths), "frames": None, "points": [], "skipped": []}
    for path in results_paths:
        r = json.load(open(path))
        results["frames"] = r["frames"] if results["frames"] in (None, r["frames"]) else f"{results['frames']} or {r['frames']}"
        results["points"] += r["points"]
        results["skipped"] += r["skipped"]
    peer_points = [p for path in peer_paths for p in json.load(open(path))["points"]]
    os.makedirs(out_dir, exist_ok=True)
    # tools/results writes out/results-NAME.json for sweeps/NAME.json
    # (or its copy docs/results/results-NAME.json)
    sweeps = [os.path.join("sweeps", os.path.basename(p)[len("results-"):]) if os.path.basename(p).startswith("results-") else p
              for p in results_paths]
    command = "tools/results " + ("" if os.path.normpath(doc_path) == os.path.join("docs", "RESULTS.md") else f"--doc {doc_path} ") + " ".join(sweeps)
    scenes = defaultdict(list)
    for p in results["points"] + peer_points:
        scenes[p["scene"]].append(p)
    rel = os.path.relpath(out_dir, os.path.dirname(doc_path))
    lines = [
        "# Results: speed against accuracy",
        "",
        f"Generated by `{command}` ({results['frames']} frames a point, results in {results['sweep']}); "
        "do not edit by hand. Every number below comes from the sweeps' `results.json`.",
        "",
        "How the sweep measures: each point is a scene, a method and parameter values. It is timed by the",
        "protocol of `docs/BENCHMARKS.md` (first frame apart, 2 warm-up frames, the median with min and",
        "max, other processes' load checked, disturbed runs measured again), and its last frame is",
        "compared with a converged reference of the same scene: the exact line integrals for the",
        "Shepp-Logan X-ray scenes, otherwise the CPU reference in double precision at one eighth of the",
        "finest step the scene's points try, with the same filter and classification. References are",
        "cached in `out/cache` by a hash of the scene. Errors: RMSE, max abs and PSNR over all channels,",
        "SSIM on luminance. Fragmented-line points also record their database's size and precomputation",
        "time (databases are cached in `out/cache` too, with their build time).",
        "",
    ]
    if peer_points:
        peer_scenes = sorted({p["scene"] for p in peer_points})
        lines += [
            f"Peers on the charts ({', '.join(peer_scenes)}): VTK's FixedPoint (CPU, 2 threads) and GPU (OpenGL on",
            "llvmpipe) mappers, set up by `tools/peers/vtk --sweep-points` from what `slicecast info` says the",
            "scene resolves to (docs/PEERS.md), run right after the sweep at each step its raycast-gpu points",
            "tried, timed as the sweep times, and compared with the very reference image the sweep used: "
            f"{', '.join(peer_paths)}. Their",
            "images are 8-bit; VTK's early termination cannot be turned off. They are marked (peer).",
            "",
        ]
    devices = sorted({p["device"] for p in results["points"] + peer_points})
    lines += [f"Devices: {', '.join(devices)}. Disturbed points: {sum(p['disturbed'] for p in results['points'])}; "
              f"skipped points: {len(results['skipped'])}.", ""]
    skipped = defaultdict(int)
    for s in results["skipped"]:
        skipped[(s["scene"], s["method"], s["why"])] += 1
    for (scene, method, why), n in sorted(skipped.items()):
        lines.append(f"- skipped {scene} / {method}, {n} point{'s' if n > 1 else ''}: {why}")
    if results["skipped"]:
        lines.append("")
    lines += picks_section(scenes)
    lines += anomaly_section(scenes)
    for scene, points in scenes.items():
        stability = any("camera.azimuth_deg" in p["params"] for p in points)
        lines += [f"## {scene}", ""]
        if stability:
            name = stability_chart(scene, points, out_dir)
            lines += [f"![{scene}]({rel}/{name}.png)", ""]
            for m, ps in sorted(defaultdict(list, {k: [p for p in points if label(p) == k] for k in {label(p) for p in points}}).items()):
                worst = max(ps, key=lambda q: q["rmse"])
                best = min(ps, key=lambda q: q["rmse"])
                lines.append(f"- {m}: RMSE from {best['rmse']:.3g} (azimuth {best['params']['camera.azimuth_deg']}) "
                             f"to {worst['rmse']:.3g} (azimuth {worst['params']['camera.azimuth_deg']}).")
            lines.append("")
            continue
        name = speed_accuracy_chart(scene, points, out_dir)
        fli = [p for p in points if "fli" in p]
        if fli:
            for n in fli_charts(scene, fli, out_dir):
                lines += [f"![{n}]({rel}/{n}.png)", ""]
            n, rows = fli_direction_chart(scene, fli, out_dir)
            if n:
                lines += [f"![{n}]({rel}/{n}.png)", ""] + direction_table(rows) + [""]
            best_fli = min(fli, key=lambda q: q["rmse"])
            small = min(fli, key=lambda q: q["fli"]["bytes"])
            lines += [f"Fragmented-line databases: {len(fli)} points. Most accurate: {label(best_fli)}, RMSE "
                      f"{best_fli['rmse']:.3g}, {best_fli['fli']['bytes'] / 2**20:.1f} MiB, built in {best_fli['fli']['build_s']:.1f} s. "
                      f"Smallest: {label(small)}, {small['fli']['bytes'] / 2**20:.2f} MiB, RMSE {small['rmse']:.3g}.", ""]
        front = pareto(points)
        best = min(points, key=lambda q: q["rmse"])
        good = [p for p in points if p["rmse"] <= 1.1 * best["rmse"]]
        pick = min(good, key=lambda q: q["median_ms"])
        lines += [f"![{scene}]({rel}/{name}.png)", "",
                  f"Most accurate: {label(best)}, RMSE {best['rmse']:.3g} in {best['median_ms']:.1f} ms. "
                  f"Fastest within 10% of that error: {label(pick)}, {pick['median_ms']:.1f} ms. "
                  f"Pareto front, fast to accurate: " + "; ".join(f"{label(p)} ({p['median_ms']:.1f} ms, {p['rmse']:.3g})" for p in front) + ".",
                  "", "| method | ms (min–max) | RMSE | max abs | PSNR | SSIM | M work/s | MiB | build s |", "|---|---|---|---|---|---|---|---|---|"]
        for p in sorted(points, key=lambda q: (q["method"], q["median_ms"])):
            db = p.get("fli")
            if p.get("peer"):  # a peer's work and memory are not measured in the sweep's terms
                work, extra = "—", "— | —"
            else:
                work = f"{p['work_per_s'] / 1e6:.1f}"
                extra = f"{db['bytes'] / 2**20:.2f} | {db['build_s']:.1f}" if db else f"{p['memory_bytes'] / 2**20:.1f} | —"
            name = label(p) + (" (peer)" if p.get("peer") else "")
            lines.append(f"| {name} | {p['median_ms']:.1f} ({p['min_ms']:.1f}–{p['max_ms']:.1f}) | {p['rmse']:.3g} | "
                         f"{p['max_abs']:.3g} | {p['psnr']:.1f} | {p['ssim']:.4f} | {work} | {extra} |")
        lines.append("")
    with open(doc_path, "w") as f:
        f.write("\n".join(lines))


if __name__ == "__main__":
    if len(sys.argv) < 4:
        sys.exit("usage: tools/charts.py OUT_DIR DOC.md RESULTS.json [RESULTS.json ...]")
    main(*sys.argv[1:])
