#!/usr/bin/python3
"""Region-by-region comparison of a prolit render with the Cycles renders of one calibration case.

  /usr/bin/python3 tools/calibration/compare_regions.py CASE_DIR CASE PROLIT_EXR

CASE_DIR holds what tools/calibration/cycles_case.py wrote for CASE (CASE.json and the Cycles EXRs);
PROLIT_EXR is prolit's linear EXR of the same camera. Needs Debian's python3-numpy and
python3-openimageio. Regions come from Cycles' object-index pass (floor 1, wall 2, cup 3, jar 4, box 5), each
eroded by one pixel so that no pixel straddling two regions counts. For each region and each Cycles
variant it prints the mean linear radiance of both renderers and prolit's excess in percent, per
channel and on the channel mean, with a 3-sigma noise bound of that excess (from the per-pixel spread
of the difference image, which the scene's own variation cancels out of); for the plain cases it adds
the analytic value (glass_world: the world's radiance, the furnace's exact answer for a lossless
dielectric). Prints one JSON line starting
with "CALRESULT" and exits 0 (the verdict is the reader's: the script measures, it does not judge).
"""
import json
import math
import os
import sys

import numpy as np
import OpenImageIO as oiio

REGIONS = {1: "floor", 2: "wall", 3: "cup", 4: "jar", 5: "box"}


def read_channels(path, names):
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise SystemExit("compare_regions.py: cannot read %s: %s" % (path, oiio.geterror()))
    spec = inp.spec()
    pixels = inp.read_image(0, 0, 0, spec.nchannels, "float")
    inp.close()
    channels = list(spec.channelnames)
    out = []
    for n in names:
        hits = [i for i, c in enumerate(channels) if c == n or c.endswith("." + n)]
        if not hits:
            raise SystemExit("compare_regions.py: %s has no channel %s (it has %s)" % (path, n, channels))
        out.append(pixels[:, :, hits[0]])
    return np.stack(out, axis=-1)


def eroded_regions(index):
    idx = np.rint(index).astype(np.int64)
    same = np.ones(idx.shape, dtype=bool)
    same[1:-1, 1:-1] = ((idx[1:-1, 1:-1] == idx[:-2, 1:-1]) & (idx[1:-1, 1:-1] == idx[2:, 1:-1]) &
                        (idx[1:-1, 1:-1] == idx[1:-1, :-2]) & (idx[1:-1, 1:-1] == idx[1:-1, 2:]))
    same[0, :] = same[-1, :] = same[:, 0] = same[:, -1] = False
    return {name: same & (idx == k) for k, name in REGIONS.items() if np.any(same & (idx == k))}


def analytic_floor(info, h, w):
    """Exact radiance of the constant-albedo floor (z = 0, Blender frame) at each pixel centre."""
    M = np.array(info["world_from_camera_blender"])
    f = (w / 2) / math.tan(math.radians(info["hfov_deg"]) / 2)
    v, u = np.mgrid[0:h, 0:w] + 0.5
    d_cam = np.stack([(u - w / 2) / f, -(v - h / 2) / f, -np.ones_like(u)], axis=-1)
    d = d_cam @ M[:3, :3].T
    o = M[:3, 3]
    t = -o[2] / d[..., 2]
    p = o + t[..., None] * d
    a = info["constant_albedo"]
    radiance = np.zeros((h, w, 3))
    if info["light_position_blender"] is not None:
        to_light = np.array(info["light_position_blender"]) - p
        dist2 = np.sum(to_light * to_light, axis=-1)
        cos = to_light[..., 2] / np.sqrt(dist2)
        radiance += (a / math.pi * info["light_intensity_w_per_sr"] * cos / dist2)[..., None]
    radiance += a * np.array(info["world_rgb"])[None, None, :]
    return radiance


def noise_bound_pct(a, b, mask):
    """3 sigma of the region mean of a - b, relative to b's mean, in percent."""
    diff = (a - b)[mask]
    return 3 * diff.std(axis=0) / math.sqrt(max(1, len(diff))) / b[mask].mean(axis=0) * 100


def main():
    if len(sys.argv) != 4:
        raise SystemExit(__doc__)
    case_dir, case, prolit_exr = sys.argv[1:]
    with open(os.path.join(case_dir, case + ".json")) as f:
        info = json.load(f)
    prolit = read_channels(prolit_exr, ["R", "G", "B"])
    result = {"case": case, "regions": {}}
    variants = info["cycles"]
    index = read_channels(os.path.join(case_dir, next(iter(variants.values()))), ["X"])[..., 0]
    regions = eroded_regions(index)
    h, w = index.shape
    exact, exact_region = None, None
    if info["constant_albedo"] is not None and info["objects"] == ["floor"]:
        exact, exact_region = analytic_floor(info, h, w), "floor"
    elif info["case"] == "glass_world":
        exact, exact_region = np.broadcast_to(np.array(info["world_rgb"]), (h, w, 3)), "cup"
    print("%s (%d spp Cycles, %s diffuse bounces)" % (case, info["spp"], info["diffuse_bounces"]))
    for region, mask in regions.items():
        mp = prolit[mask].mean(axis=0)
        row = {"pixels": int(mask.sum()), "prolit": mp.tolist()}
        for name, file in variants.items():
            cyc = read_channels(os.path.join(case_dir, file), ["R", "G", "B"])
            mc = cyc[mask].mean(axis=0)
            excess = (mp / mc - 1) * 100
            bound = noise_bound_pct(prolit, cyc, mask)
            row[name] = {"cycles": mc.tolist(), "excess_pct": excess.tolist(),
                         "excess_mean_pct": float((mp.mean() / mc.mean() - 1) * 100),
                         "noise_3sigma_pct": bound.tolist()}
            print("  %-6s %6d px  Cycles %-6s %s  prolit %s  prolit excess %s %%  (mean %+.2f %%, noise +-%.2f %%)" % (
                region, mask.sum(), name, np.array2string(mc, precision=4), np.array2string(mp, precision=4),
                np.array2string(excess, precision=2, sign="+"), row[name]["excess_mean_pct"], float(bound.max())))
        if exact is not None and region == exact_region:
            me = exact[mask].mean(axis=0)
            row["analytic"] = me.tolist()
            row["prolit_vs_analytic_pct"] = ((mp / me - 1) * 100).tolist()
            for name, file in variants.items():
                row[name]["cycles_vs_analytic_pct"] = ((np.array(row[name]["cycles"]) / me - 1) * 100).tolist()
            print("  %-6s analytic %s  prolit %s %%  Cycles %s %%" % (
                region, np.array2string(me, precision=4), np.array2string((mp / me - 1) * 100, precision=3, sign="+"),
                np.array2string(np.array(row[next(iter(variants))]["cycles_vs_analytic_pct"]), precision=3, sign="+")))
        result["regions"][region] = row
    print("CALRESULT " + json.dumps(result))


main()
