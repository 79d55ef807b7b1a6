"""Turns one rendered scene of the cross-renderer set into captures with ground truth for
`prolit eval --captures` (docs/estimator.md, "Captures with ground truth"), one per renderer.

  python3 tools/cross_renderer/make_captures.py SCENE_DIR CAPTURES_DIR FAMILY

SCENE_DIR holds cycles_scene.py's output (cycles/) and prolit's renders of prolit_scene.json
(prolit-draft/, prolit-default/, prolit-high/). The truth comes from prolit's exact labels of the
same scene (the same geometry, poses and rig as the Cycles render): the objects' classes and
camera-from-object poses of frame.json, the centre view's instance label renumbered 1..n as the mask,
its z-depth as depth.exr. Each renderer's views go to CAPTURES_DIR/RENDERER/FAMILY/SCENE/ with
camera.json (the rig of frame.json), truth.json, mask.png and depth.exr.

Before writing anything it checks that Cycles saw the same object: the object pixels of Cycles'
IndexOB pass (cycles/index.png, 16-bit, made from centre.exr by the calling script) against prolit's
instance label, IoU >= 0.9 (the two differ on boundary pixels only: Cycles' index is one sample's,
prolit's the pixel centre's). Prints "IOU <value>".
"""
import json
import os
import shutil
import struct
import sys
import zlib

import numpy as np

RENDERERS = ("cycles", "prolit-draft", "prolit-default", "prolit-high")
PASS_OBJECT = (3, 4)  # cycles_scene.py: the glass and the bottle's cap


def fail(msg):
    sys.exit("make_captures.py: " + msg)


def read_png16(path):
    """A 16-bit greyscale, non-interlaced PNG as a uint16 array (rows top to bottom)."""
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        fail("%s: not a PNG" % path)
    i, idat, hdr = 8, b"", None
    while i < len(data):
        n, tag = struct.unpack(">I4s", data[i:i + 8])
        body = data[i + 8:i + 8 + n]
        i += 12 + n
        if tag == b"IHDR":
            hdr = struct.unpack(">IIBBBBB", body)
        elif tag == b"IDAT":
            idat += body
    w, h, depth, colour, _, _, interlace = hdr
    if depth != 16 or colour != 0 or interlace != 0:
        fail("%s: not a 16-bit grey non-interlaced PNG" % path)
    raw = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(h, 1 + 2 * w)
    out = np.zeros((h, 2 * w), np.int32)
    prev = np.zeros(2 * w, np.int32)
    bpp = 2
    for y in range(h):
        f, line = raw[y, 0], raw[y, 1:].astype(np.int32)
        cur = np.zeros(2 * w, np.int32)
        if f == 0:
            cur = line
        elif f == 2:
            cur = (line + prev) & 255
        else:
            for x in range(2 * w):
                a = cur[x - bpp] if x >= bpp else 0
                b = prev[x]
                c = prev[x - bpp] if x >= bpp else 0
                if f == 1:
                    pred = a
                elif f == 3:
                    pred = (a + b) // 2
                elif f == 4:
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                else:
                    fail("%s: bad PNG filter %d" % (path, f))
                cur[x] = (line[x] + pred) & 255
        out[y] = cur
        prev = cur
    return (out[:, 0::2] * 256 + out[:, 1::2]).astype(np.uint16)


def write_png16(path, a):
    h, w = a.shape
    raw = b"".join(b"\x00" + row.astype(">u2").tobytes() for row in a)
    def chunk(tag, body):
        return struct.pack(">I", len(body)) + tag + body + struct.pack(">I", zlib.crc32(tag + body) & 0xFFFFFFFF)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 16, 0, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def main():
    if len(sys.argv) != 4:
        fail("usage: make_captures.py SCENE_DIR CAPTURES_DIR FAMILY")
    scene_dir, captures, family = sys.argv[1:]
    name = os.path.basename(os.path.normpath(scene_dir))
    truth_dir = os.path.join(scene_dir, "prolit-default")
    frame = json.load(open(os.path.join(truth_dir, "frame.json")))
    rig = frame["rig"]
    centre = frame["views"][rig["centre_view"]]
    K = centre["K"]
    instance = read_png16(os.path.join(truth_dir, "labels", centre["name"] + "_instance.png"))
    labelled = [o for o in frame["objects"] if o["class_id"] > 0]
    if not labelled:
        fail("%s: no labelled object" % truth_dir)
    mask = np.zeros(instance.shape, np.uint16)
    objects = []
    for k, o in enumerate(labelled):
        mask[instance == o["instance_id"]] = k + 1
        p = o["pose_camera_from_object"]
        objects.append({"class": o["class"], "class_id": o["class_id"],
                        "camera_from_object": [r + [t] for r, t in zip(p["R"], p["t_m"])] + [[0, 0, 0, 1]]})
    index = read_png16(os.path.join(scene_dir, "cycles", "index.png"))
    cyc = np.isin(index, PASS_OBJECT)
    ours = mask > 0
    iou = float((cyc & ours).sum()) / max(1, int((cyc | ours).sum()))
    print("IOU %.4f" % iou)
    if iou < 0.9:
        fail("%s: Cycles' object pixels and prolit's instance label disagree (IoU %.3f < 0.9): the scenes differ" % (scene_dir, iou))
    camera = {"prolit_camera": 1, "baseline_m": rig["baseline_m"], "fx": rig["fx"], "fy": rig["fy"], "cx": K[0][2], "cy": K[1][2],
              "focus_distance_m": rig["focus_distance_m"], "rows": rig["rows"], "cols": rig["cols"]}
    for renderer in RENDERERS:
        src = os.path.join(scene_dir, renderer)
        dst = os.path.join(captures, renderer, family, name)
        if os.path.exists(dst):
            shutil.rmtree(dst)
        os.makedirs(dst)
        for v in frame["views"]:
            shutil.copyfile(os.path.join(src, v["name"] + ".png"), os.path.join(dst, v["name"] + ".png"))
        json.dump(camera, open(os.path.join(dst, "camera.json"), "w"), indent=1)
        json.dump({"prolit_capture_truth": 1, "objects": objects, "instance_mask": "mask.png", "depth": "depth.exr",
                   "description": "cross-renderer set scene %s rendered by %s; truth from prolit's labels of the same scene" % (name, renderer)},
                  open(os.path.join(dst, "truth.json"), "w"), indent=1)
        write_png16(os.path.join(dst, "mask.png"), mask)
        shutil.copyfile(os.path.join(truth_dir, "labels", centre["name"] + "_depth.exr"), os.path.join(dst, "depth.exr"))


main()
