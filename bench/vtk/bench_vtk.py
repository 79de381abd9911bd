"""
bench_vtk.py -- wavecast against VTK's CPU ray caster, same frames.

For each case (volume, image size, threads, shading) it renders an orbit
(3 degrees per frame) with vtkFixedPointVolumeRayCastMapper and with the
wavecast driver (wavecast_frames), back to back, then:
  - times: median per frame (VTK: the mapper's GetTimeToDraw; wavecast:
    wcast_render_image), ratio = ours / VTK;
  - agreement: PSNR between VTK's and wavecast's images of the same frames
    (issue 5 asks >= 30 dB, so both did the same work);
  - wavecast's own accuracy: MSE of each mode against its uniform reference.
It writes the report (bench/vtk.md) and side-by-side pictures (docs/vtk_*.png).

Run through bench/vtk/run.sh (make bench-vtk), which provides the venv.
"""
import argparse
import datetime
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import numpy as np  # noqa: E402

import scene  # noqa: E402
import vtk_frames  # noqa: E402  (sets the offscreen window before vtk loads)
import vtk  # noqa: E402
from vtk.util import numpy_support  # noqa: E402

REPO = os.path.dirname(os.path.dirname(HERE))

# Issue 5's targets: ours / VTK at most this, per mode.
TARGETS = {"uniform_skip": 1.0 / 3.0, "adaptive_e0": 1.0 / 4.0, "d4_e10": 1.0 / 6.0}
# D4 at E = 10 with the footprint rule: issue 5 names no rule, so the report
# measures it against the same target, apart from the count (the library's
# default rule, full, is what d4_e10 measures and what the count uses).
APART = {"d4_e10_fp": "d4_e10"}
MODE_TITLES = {
    "reference": "uniform, no skipping (our reference)",
    "uniform_skip": "uniform + skipping",
    "adaptive_e0": "D4 E=0 + guard + skipping",
    "d4_e10": "D4 E=10 + guard + skipping",
    "d4_e10_fp": "D4 E=10 footprint + guard + skipping",
}
MODES = ["reference", "uniform_skip", "adaptive_e0", "d4_e10", "d4_e10_fp"]
PSNR_MIN_DB = 30.0   # issue 5: images agree
E10_MSE_MAX = 1.5    # issue 5: D4 E=10 against our reference


def psnr(a, b, mask=None):
    """PSNR in dB between two uint8 RGB images (inf when equal)."""
    d = a.astype(np.float64) - b.astype(np.float64)
    if mask is not None:
        d = d[mask]
    mse = float(np.mean(d * d)) if d.size else 0.0
    return (math.inf if mse == 0.0 else 10.0 * math.log10(255.0 ** 2 / mse)), mse


def mse_rgb(a, b):
    d = a.astype(np.float64) - b.astype(np.float64)
    return float(np.mean(d * d))


def save_png(path, rgb):
    """Writes an (h, w, 3) uint8 array, row 0 at the top, with vtkPNGWriter."""
    h, w, _ = rgb.shape
    img = vtk.vtkImageData()
    img.SetDimensions(w, h, 1)
    arr = numpy_support.numpy_to_vtk(np.ascontiguousarray(rgb[::-1]).reshape(-1, 3), deep=True,
                                     array_type=vtk.VTK_UNSIGNED_CHAR)
    img.GetPointData().SetScalars(arr)
    wr = vtk.vtkPNGWriter()
    wr.SetFileName(path)
    wr.SetInputData(img)
    wr.Write()


def machine_description():
    info = {}
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            if ":" in line:
                k, v = line.split(":", 1)
                info[k.strip()] = v.strip()
    except (OSError, subprocess.CalledProcessError):
        pass
    parts = [info.get("Model name", platform.processor() or "unknown CPU")]
    if "CPU(s)" in info:
        parts.append("%s logical CPUs" % info["CPU(s)"])
    if "Thread(s) per core" in info:
        parts.append("%s thread(s) per core" % info["Thread(s) per core"])
    if "Hypervisor vendor" in info:
        parts.append("virtualised (%s)" % info["Hypervisor vendor"])
    if "L2 cache" in info:
        parts.append("L2 %s" % info["L2 cache"])
    if "L3 cache" in info:
        parts.append("L3 %s" % info["L3 cache"])
    flags = info.get("Flags", "").split()
    simd = [f for f in ("sse4_2", "avx2", "avx512f") if f in flags]
    if simd:
        parts.append("SIMD " + "/".join(simd))
    return ", ".join(parts)


def source_description():
    """The commit measured, and whether lib/ had uncommitted changes."""
    try:
        head = subprocess.run(["git", "-C", REPO, "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", REPO, "status", "--porcelain", "--", "lib", "include"],
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "source revision unknown"
    return "commit %s%s" % (head, " with uncommitted changes in lib/ or include/" if dirty else "")


def compiler_description():
    cc = os.environ.get("CC", "cc")
    try:
        out = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout
        return out.splitlines()[0] if out else cc
    except OSError:
        return cc


def run_driver(driver, scene_path):
    """Runs wavecast_frames; returns (results, dumps, analysis_ms, version) or
    raises RuntimeError with its message."""
    try:
        p = subprocess.run([driver, scene_path], capture_output=True, text=True)
    except OSError as e:
        raise RuntimeError("cannot run %s: %s" % (driver, e)) from e
    results, dumps, analysis_ms, version, failures = {}, {}, None, "?", {}
    for line in p.stdout.splitlines():
        w = line.split()
        if not w:
            continue
        if w[0] == "result":
            results[w[1]] = {"median_ms": float(w[2]), "min_ms": float(w[3]),
                             "setup_ms": float(w[4]), "samples": float(w[5]),
                             "cpu_ms": float(w[6]), "frames_timed": int(w[7])}
        elif w[0] == "dump":
            dumps[(w[1], int(w[2]))] = w[3]
        elif w[0] == "analysis_ms":
            analysis_ms = float(w[1])
        elif w[0] == "version":
            version = w[1]
        elif w[0] == "failed":
            failures[w[1]] = " ".join(w[2:])
    if not results:
        lines = (p.stderr or p.stdout).strip().splitlines()
        raise RuntimeError(lines[-1] if lines else "%s exited with %d" % (driver, p.returncode))
    return results, dumps, analysis_ms, version, failures


def read_rgba_as_rgb(path, w, h):
    raw = np.fromfile(path, dtype=np.uint8)
    if raw.size != w * h * 4:
        raise RuntimeError("%s: %d bytes, expected %d" % (path, raw.size, w * h * 4))
    return raw.reshape(h, w, 4)[:, :, :3].copy()


def verdict(ratio, target):
    if ratio <= target:
        return "met (%.3f <= %.3f; %.0f%% headroom)" % (ratio, target, 100.0 * (1.0 - ratio / target))
    return "**missed** (%.3f > %.3f; needs %.2fx faster)" % (ratio, target, ratio / target)


def fmt_db(x):
    return "inf" if math.isinf(x) else "%.1f" % x


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("--driver", required=True, help="the wavecast_frames program")
    ap.add_argument("--frames", type=int, default=30, help="frames per orbit (3 degrees each)")
    ap.add_argument("--quick", action="store_true", help="5 frames, neghip only: a smoke run")
    # (3: on this shared machine one run in three of a case can be slowed by
    # half by other guests; the fastest of 3 medians was stable over runs)
    ap.add_argument("--repeat", type=int, default=3,
                    help="runs of each case per renderer; the fastest median counts")
    ap.add_argument("--source", help="what the driver was built from, for the report "
                    "(default: this tree's commit and whether lib/ has uncommitted changes)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary frames and scenes")
    ap.add_argument("--only", choices=["neghip", "protein256"], help="one volume only")
    ap.add_argument("--report", default=os.path.join(REPO, "bench", "vtk.md"))
    ap.add_argument("--docs", default=os.path.join(REPO, "docs"))
    ap.add_argument("--data", default=os.environ.get("WCAST_SHARED_DATA",
                                                     os.path.join(REPO, "..", "shared", "data")))
    args = ap.parse_args()
    frames = 5 if args.quick else args.frames
    if args.quick:
        args.repeat = 1
    load_before = os.getloadavg()
    dump_frames = sorted({0, frames // 2})
    tmp = tempfile.mkdtemp(prefix="wcast-bench-vtk-")

    neghip_path = os.path.join(args.data, "neghip_64x64x64_uint8.raw")
    if not os.path.exists(neghip_path):
        sys.exit("bench-vtk: %s is missing (shared datasets)" % neghip_path)
    volumes = []
    if args.only != "protein256":
        volumes.append(("neghip 64^3", "neghip", neghip_path, (64, 64, 64), [150, 512]))
    if not args.quick and args.only != "neghip":
        protein_path = os.path.join(tmp, "protein256.raw")
        p = subprocess.run([args.driver, "--builtin", "256", protein_path],
                           capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit("bench-vtk: cannot write the 256^3 volume: " + p.stderr.strip())
        volumes.append(("protein 256^3", "protein256", protein_path, (256, 256, 256), [512]))
    spacing = (1.0, 1.0, 1.0)

    rows, pictures, floors = [], {}, []
    driver_version, window_class = "?", "?"
    for title, key, path, dims, sizes in volumes:
        samples = np.fromfile(path, dtype=np.uint8)
        assert samples.size == dims[0] * dims[1] * dims[2], path
        samples = samples.reshape(dims[2], dims[1], dims[0])
        for size in sizes:
            # VTK's cost when nothing is visible: the same TF with opacity 0
            # everywhere (one thread, no shading). What it still spends is
            # stepping through samples its min-max volume lets it skip.
            clear_tf = [(p[0], p[1], p[2], p[3], 0.0) for p in scene.TF_POINTS]
            vc = vtk_frames.render_frames(samples, dims, spacing, size, size, 0, 1, frames, [],
                                          clear_tf)
            floors.append((title, size, vc["median_ms"]))
            for shading in (0, 1):
                for threads in (1, 2):
                    label = "%s %dx%d %dT shading %s" % (title, size, size, threads,
                                                         "on" if shading else "off")
                    print("bench-vtk: %s ..." % label, flush=True)
                    scene_path = os.path.join(tmp, "%s_%d_%d_%d.scene" % (key, size, shading, threads))
                    prefix = os.path.join(tmp, "%s_%d_%d_%d" % (key, size, shading, threads))
                    scene.write_scene_file(scene_path, path, dims, spacing, size, size, shading,
                                           threads, frames, dump_frames, prefix)
                    # VTK, then wavecast, `repeat` times alternating; each
                    # side keeps its fastest median (the machine is shared:
                    # the minimum is the run least disturbed by others).
                    v, res, dumps, failures, error = None, {}, {}, {}, None
                    for rep in range(args.repeat):
                        vr = vtk_frames.render_frames(samples, dims, spacing, size, size, shading,
                                                      threads, frames, dump_frames if rep == 0 else [])
                        if v is None:
                            v = vr
                        else:
                            v["median_ms"] = min(v["median_ms"], vr["median_ms"])
                            v["median_wall_ms"] = min(v["median_wall_ms"], vr["median_wall_ms"])
                            v["median_cpu_ms"] = min(v["median_cpu_ms"], vr["median_cpu_ms"])
                        try:
                            rr, dd, _, driver_version, failures = run_driver(args.driver, scene_path)
                        except RuntimeError as e:
                            error = str(e)
                            print("  wavecast: %s" % e, flush=True)
                            break
                        dumps.update(dd)
                        for mode, m in rr.items():
                            if mode not in res or m["median_ms"] < res[mode]["median_ms"]:
                                res[mode] = m
                    window_class = v["window_class"]
                    row = {"volume": title, "key": key, "size": size, "threads": threads,
                           "shading": shading, "vtk_ms": v["median_ms"],
                           "vtk_wall_ms": v["median_wall_ms"], "vtk_cpu_ms": v["median_cpu_ms"],
                           "modes": {}, "error": error}
                    row["failures"] = failures
                    for mode, why in failures.items():
                        print("  %-13s failed: %s" % (mode, why), flush=True)
                    ref_imgs = {f: read_rgba_as_rgb(dumps[("reference", f)], size, size)
                                for f in dump_frames if ("reference", f) in dumps}
                    for mode in MODES:
                        if mode not in res:
                            continue
                        m = dict(res[mode])
                        m["ratio"] = m["median_ms"] / v["median_ms"]
                        m["cpu_ratio"] = m["cpu_ms"] / v["median_cpu_ms"]
                        worst_psnr, worst_fg, worst_mse_ref, max_abs_ref = math.inf, math.inf, 0.0, 0
                        for f in dump_frames:
                            ours = read_rgba_as_rgb(dumps[(mode, f)], size, size)
                            theirs = v["images"][f]
                            db, _ = psnr(ours, theirs)
                            fg = (ours.max(axis=2) > 0) | (theirs.max(axis=2) > 0)
                            db_fg, _ = psnr(ours, theirs, fg)
                            worst_psnr, worst_fg = min(worst_psnr, db), min(worst_fg, db_fg)
                            if f in ref_imgs:
                                worst_mse_ref = max(worst_mse_ref, mse_rgb(ours, ref_imgs[f]))
                                max_abs_ref = max(max_abs_ref, int(np.max(np.abs(
                                    ours.astype(np.int16) - ref_imgs[f].astype(np.int16)))))
                            if f == 0 and size == 512 and threads == 1:
                                pictures.setdefault((key, shading), {"vtk": theirs})[mode] = ours
                        m["psnr"], m["psnr_fg"] = worst_psnr, worst_fg
                        m["mse_ref"], m["max_abs_ref"] = worst_mse_ref, max_abs_ref
                        row["modes"][mode] = m
                        print("  %-13s %8.2f ms  VTK %8.2f ms  ratio %.3f  PSNR %s dB (fg %s)  "
                              "MSE vs ref %.3f" % (mode, m["median_ms"], v["median_ms"], m["ratio"],
                                                   fmt_db(worst_psnr), fmt_db(worst_fg),
                                                   worst_mse_ref), flush=True)
                    if not row["modes"]:
                        print("  VTK %.2f ms (mapper), %.2f ms (Render wall)" %
                              (v["median_ms"], v["median_wall_ms"]), flush=True)
                        if size == 512 and threads == 1:
                            pictures[(key, shading)] = {"vtk": v["images"][0]}
                    rows.append(row)

    # Side-by-side pictures: per volume, rows = shading off/on, columns =
    # VTK | wavecast reference | wavecast D4 E=10 | |VTK - reference| x 4.
    os.makedirs(args.docs, exist_ok=True)
    picture_files = []
    for _, key, _, _, _ in volumes:
        strips = []
        for shading in (0, 1):
            if (key, shading) not in pictures:
                continue
            pic = pictures[(key, shading)]
            theirs = pic["vtk"]
            blank = np.zeros_like(theirs)
            ours, fast = pic.get("reference", blank), pic.get("d4_e10", blank)
            diff = np.clip(4 * np.abs(ours.astype(np.int16) - theirs.astype(np.int16)), 0,
                           255).astype(np.uint8)
            gap = np.full((theirs.shape[0], 4, 3), 128, np.uint8)
            strips.append(np.concatenate([theirs, gap, ours, gap, fast, gap, diff], axis=1))
        if strips:
            gap = np.full((4, strips[0].shape[1], 3), 128, np.uint8)
            picture = strips[0] if len(strips) == 1 else np.concatenate([strips[0], gap, strips[1]])
            out = os.path.join(args.docs, "vtk_%s.png" % key)
            save_png(out, picture)
            picture_files.append(os.path.relpath(out, REPO))

    load = (load_before, os.getloadavg())
    write_report(args, rows, frames, dump_frames, driver_version, window_class, picture_files, load,
                 floors)
    if args.keep:
        print("bench-vtk: frames and scenes kept in %s" % tmp)
    else:
        shutil.rmtree(tmp, ignore_errors=True)
    print("bench-vtk: wrote %s and %s" % (os.path.relpath(args.report, REPO), ", ".join(picture_files)))


def write_report(args, rows, frames, dump_frames, driver_version, window_class, picture_files,
                 load, floors):
    out = []
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    out.append("# wavecast vs VTK's CPU ray caster (vtkFixedPointVolumeRayCastMapper)\n")
    out.append("Written by `make bench-vtk` (bench/vtk/), %s%s.\n" %
               (now, ", **quick run**" if args.quick else ""))
    out.append("- Machine: %s." % machine_description())
    out.append("- VTK %s from PyPI in a private venv, rendering offscreen with %s "
               "(Mesa llvmpipe; OpenGL only shows the finished image, the ray casting is VTK's CPU code)."
               % (vtk.vtkVersion.GetVTKVersion(), window_class))
    out.append("- wavecast %s (%s), %s, the project's CFLAGS (default `-O2 -g`)." %
               (driver_version, args.source or source_description(), compiler_description()))
    run_args = []
    if args.frames != 30:
        run_args.append("--frames %d" % args.frames)
    if args.repeat != 3:
        run_args.append("--repeat %d" % args.repeat)
    if args.quick:
        run_args.append("--quick")
    if args.only:
        run_args.append("--only %s" % args.only)
    command = "make bench-vtk" + (' VTK_BENCH_ARGS="%s"' % " ".join(run_args) if run_args else "")
    out.append("- Command: `%s` (bench/vtk/vtk.mk; `VTK_BENCH_ARGS=\"--frames N --repeat R\"` "
               "to change the run; `--quick` for a smoke run)." % command)
    out.append("- Scene (bench/vtk/scene.py): orthographic orbit, azimuth from %g deg in %g-degree "
               "steps, elevation %g deg, zoom %g; %d frames per case, times are the **median per "
               "frame** after one untimed warm-up frame; sample distance %g voxel for both "
               "(VTK: SetSampleDistance = SetInteractiveSampleDistance, AutoAdjustSampleDistancesOff, "
               "ImageSampleDistance 1); opacity unit distance %g; trilinear interpolation; "
               "black background; same transfer function (value, r, g, b, opacity): %s."
               % (scene.START_AZIMUTH, scene.DEGREES_PER_FRAME, scene.ELEVATION, scene.ZOOM, frames,
                  scene.STEP_VOXELS, scene.OPACITY_UNIT_DISTANCE,
                  "; ".join("%g: %g %g %g %g" % p for p in scene.TF_POINTS)))
    out.append("- Each case ran %d time(s) per renderer, alternating VTK and wavecast; each keeps its "
               "fastest median. The machine is shared: 1-minute load average %.2f at the start, "
               "%.2f at the end (2 means both cores busy with other work)."
               % (args.repeat, load[0][0], load[1][0]))
    out.append("- VTK ms is the mapper's own GetTimeToDraw() (its per-image set-up, the ray casting and "
               "showing the image); the wall time of the whole Render() is in the last table. "
               "Ours is wcast_render_image alone. Threads: VTK SetNumberOfThreads, ours "
               "wcast_image_options.threads.")
    out.append("- Our reference (uniform, no skipping) renders only the compared frames (%s), so its "
               "time is the median of those; it is there for its images, not for a target."
               % ", ".join(str(f) for f in dump_frames))
    out.append("- PSNR: VTK's image against ours (RGB, whole frame; \"fg\" = only pixels where either "
               "image is not background), worst of frames %s. MSE vs ref: against our own uniform "
               "reference (RGB, 0..255 units), worst frame.\n" % ", ".join(str(f) for f in dump_frames))

    out.append("## Summary\n")
    out.append("| mode | target (ours/VTK) | cases met | best ratio | worst ratio | worst PSNR vs VTK dB | "
               "worst MSE vs ref |")
    out.append("|---|---|---|---|---|---|---|")
    for mode in MODES:
        ms = [r["modes"][mode] for r in rows if mode in r["modes"]]
        if not ms:
            continue
        target = TARGETS.get(mode, TARGETS.get(APART.get(mode)))
        ratios = [m["ratio"] for m in ms]
        met_cases = sum(1 for x in ratios if target is not None and x <= target)
        out.append("| %s | %s | %s | %.3f | %.3f | %s | %s |" % (
            MODE_TITLES[mode], "%.3f" % target if target else "-",
            ("%d of %d" % (met_cases, len(ms)) + (" (apart)" if mode in APART else ""))
            if target else "-", min(ratios), max(ratios),
            fmt_db(min(m["psnr"] for m in ms)),
            "-" if mode == "reference" else "%.3f" % max(m["mse_ref"] for m in ms)))
    out.append("")
    out.append("## Ratios against the targets of issue 5\n")
    out.append("| volume | image | threads | shading | VTK ms | mode | ours ms | ours/VTK | target | "
               "PSNR vs VTK dB (fg) | MSE vs ref (max abs) | our samples/frame |")
    out.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
    met = missed = 0
    apart = {}  # counted mode -> {id(row): whether its APART twin met the target there}
    agree_fail = []
    for r in rows:
        head = "| %s | %dx%d | %d | %s | %.1f " % (r["volume"], r["size"], r["size"], r["threads"],
                                                  "on" if r["shading"] else "off", r["vtk_ms"])
        if r["error"]:
            out.append(head + "| wavecast failed: %s | | | | | | |" % r["error"].replace("|", "/"))
            continue
        for mode in MODES:
            m = r["modes"].get(mode)
            if not m:
                if mode in r.get("failures", {}):
                    out.append(head + "| %s | failed: %s | | | | | |" % (
                        MODE_TITLES[mode], r["failures"][mode].replace("|", "/")))
                continue
            target = TARGETS.get(mode)
            if target is not None:
                ok = m["ratio"] <= target
                met += ok
                missed += not ok
                tcell = verdict(m["ratio"], target)
            elif mode in APART:
                target = TARGETS[APART[mode]]
                apart.setdefault(APART[mode], {})[id(r)] = m["ratio"] <= target and \
                    m["mse_ref"] <= E10_MSE_MAX
                tcell = verdict(m["ratio"], target) + " (apart: not counted)"
            else:
                tcell = "(none)"
            if m["psnr"] < PSNR_MIN_DB:
                agree_fail.append((r, mode, m["psnr"]))
            mse_cell = "-" if mode == "reference" else "%.3f (%d)" % (m["mse_ref"], m["max_abs_ref"])
            if mode in ("d4_e10", "d4_e10_fp"):
                mse_cell += " %s" % ("ok" if m["mse_ref"] <= E10_MSE_MAX else "**> 1.5**")
            out.append(head + "| %s | %.2f | %.3f | %s | %s (%s)%s | %s | %.0f |" % (
                MODE_TITLES[mode], m["median_ms"], m["ratio"], tcell, fmt_db(m["psnr"]),
                fmt_db(m["psnr_fg"]), "" if m["psnr"] >= PSNR_MIN_DB else " **< 30**", mse_cell,
                m["samples"]))
    out.append("")
    if met + missed:
        out.append("Targets met: %d of %d.%s\n" % (
            met, met + missed,
            "" if not agree_fail else " Images disagree (PSNR < 30 dB) in %d rows: those ratios do "
            "not compare equal work, see the notes." % len(agree_fail)))
        for twin, counted in APART.items():
            if counted not in apart:
                continue
            swapped = met
            for r in rows:
                if id(r) in apart[counted] and counted in r["modes"]:
                    swapped += apart[counted][id(r)] - (r["modes"][counted]["ratio"] <= TARGETS[counted])
            out.append("With %s in place of %s (its MSE against the reference within %.1f as the "
                       "issue asks): %d of %d. Issue 5 names no index rule; the count above keeps "
                       "the library's default (full), as issue 4 asks for its own D4 target.\n" % (
                           MODE_TITLES[twin], MODE_TITLES[counted], E10_MSE_MAX, swapped,
                           met + missed))
    else:
        out.append("No wavecast numbers yet: the driver failed (the library's renderer is not in "
                   "yet); only VTK's side was measured.\n")

    out.append("## VTK alone\n")
    out.append("| volume | image | threads | shading | mapper ms (median) | Render() wall ms | "
               "Render() CPU ms (all threads) |")
    out.append("|---|---|---|---|---|---|---|")
    for r in rows:
        out.append("| %s | %dx%d | %d | %s | %.1f | %.1f | %.1f |" % (
            r["volume"], r["size"], r["size"], r["threads"], "on" if r["shading"] else "off",
            r["vtk_ms"], r["vtk_wall_ms"], r["vtk_cpu_ms"]))
    out.append("")
    out.append("VTK with the same transfer function made fully transparent (opacity 0 everywhere; one "
               "thread, no shading), i.e. what it spends when there is nothing to see:\n")
    out.append("| volume | image | VTK ms, nothing visible | share of its normal 1-thread unshaded frame |")
    out.append("|---|---|---|---|")
    for title, size, ms in floors:
        normal = [r["vtk_ms"] for r in rows if r["volume"] == title and r["size"] == size
                  and r["threads"] == 1 and not r["shading"]]
        out.append("| %s | %dx%d | %.1f | %s |" % (title, size, size, ms,
                                                   "%.0f %%" % (100.0 * ms / normal[0]) if normal else "-"))
    out.append("")
    out.append("## CPU time, a cross-check on a shared machine\n")
    out.append("CPU time of all threads per frame (median), which counts only each renderer's own "
               "work when other jobs compete for the cores (VTK: the whole Render(), so it includes "
               "llvmpipe drawing the image). Not what the targets are about, which are wall times.\n")
    out.append("| volume | image | threads | shading | VTK CPU ms | mode | ours CPU ms | ours/VTK (CPU) |")
    out.append("|---|---|---|---|---|---|---|---|")
    for r in rows:
        for mode in MODES:
            m = r["modes"].get(mode)
            if m:
                out.append("| %s | %dx%d | %d | %s | %.1f | %s | %.1f | %.3f |" % (
                    r["volume"], r["size"], r["size"], r["threads"],
                    "on" if r["shading"] else "off", r["vtk_cpu_ms"], MODE_TITLES[mode],
                    m["cpu_ms"], m["cpu_ratio"]))
    out.append("")
    if picture_files:
        out.append("## Pictures\n")
        out.append("Frame 0 at 512x512, one thread: VTK | wavecast reference | wavecast D4 E=10 | "
                   "|VTK - reference| x 4; top row shading off, bottom row shading on.\n")
        for p in picture_files:
            out.append("![%s](../%s)\n" % (os.path.basename(p), p))
    notes_path = os.path.join(HERE, "NOTES.md")
    if os.path.exists(notes_path):
        out.append("## Notes\n")
        with open(notes_path) as f:
            out.append(f.read().strip() + "\n")
    with open(args.report, "w") as f:
        f.write("\n".join(out))


if __name__ == "__main__":
    main()
