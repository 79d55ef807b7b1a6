"""One scene of the cross-renderer regression set (tools/cross_renderer_set.sh), built and rendered
by Blender Cycles (Blender 3.4, CPU), and exported for prolit.

  blender -b --factory-startup -noaudio --python-exit-code 1 --python tools/cross_renderer/cycles_scene.py \
      -- --scenes tools/cross_renderer/scenes.json --name NAME --assets ASSETS_DIR --out DIR [--spp 64] [--threads 0]

ASSETS_DIR is `prolit assets --out` (the five models as PLY, metres, +y up, prolit's object frame).
Writes into DIR (created):
  env.glb             everything but the glass (and the bottle's cap): floor, wall, lights, the 25
                      cameras; the exporter options of the Cycles comparison scripts, so a point
                      light's glTF intensity is its radiant intensity in W/sr
  prolit_scene.json   prolit's scene of the same set-up: env.glb (radiometric light units), the class's
                      procedural shape at the same pose as a labelled dielectric (IOR 1.5), the cap as
                      `part_of` the bottle, the world colour, the rig on the camera view_r2_c2
  floor.png, wall.png the textures (8-bit sRGB; Cycles renders their texels decoded to linear floats,
                      prolit's texture rule)
  cycles/view_r{row}_c{col}.png  the 25 views (8-bit sRGB, Blender's Standard view transform)
  cycles/centre.exr   the centre view as a multilayer EXR (Combined, Depth, IndexOB: the glass is 3,
                      the cap 4)
  cycles_scene.json   what was built: the scene entry, world_from_object and every view's
                      world_from_camera in glTF's frame (y up; the camera's OpenCV frame), the lights,
                      the Cycles settings, each view's render seconds

Scene set-up, Blender's frame (z up, metres): the object's bounding box centred on the vertical axis,
its lowest point 0.5 mm above a 3 x 3 m floor (z = 0), a 3 x 2 m back wall at y = +0.30; the rig's
centre camera at distance_m from the object's bounding-box centre, at elevation_deg above it and
azimuth_deg around it (0 = on the -y side, facing the wall), aimed at the centre (off_centre: aimed
beside it, so the object appears off_centre = (x, y) half-widths from the image centre, y down).
Poses: the model (its axis on +z) turned by tilt_deg about x, then by yaw_deg about z. Lighting A:
a 6 W white point light, world (0.35, 0.40, 0.50); B: a 9 W warm key, a 2 W cool fill, world
(0.30, 0.26, 0.20). Cycles as the comparison scripts (../shared/bench/blender/lf_scene.py): box
filter 1 px, no adaptive sampling, no denoising, 4 diffuse / 8 glossy / 16 transmission bounces,
Lambertian floor and wall (pure Diffuse BSDF), glass a Principled BSDF with transmission 1, roughness
0, IOR 1.5. Every view must see the whole object with a 2-pixel margin, or the scene is refused.
"""
import argparse
import json
import math
import os
import struct
import sys
import time
import zlib

import bpy
import numpy as np
from mathutils import Matrix, Vector

IMG = 224
HFOV_DEG = 40.0
BASELINE_M = 0.001
GRID = 5
LIFT_M = 0.0005
WALL_Y = 0.30
GLASS_IOR = 1.5
PASS_GLASS, PASS_CAP = 3, 4
CAP_RGB = (0.05, 0.05, 0.06)  # the generator's cap colour (generator/src/sampling/bodies.cpp)
# Blender (z up) -> glTF (y up): (x, y, z)_gltf = (x_b, z_b, -y_b)
C_B2G = Matrix(((1, 0, 0, 0), (0, 0, 1, 0), (0, -1, 0, 0), (0, 0, 0, 1)))
LIGHTING = {
    # name: (world RGB, [(position (Blender), power W, RGB)])
    "A": ((0.35, 0.40, 0.50), [((0.25, -0.15, 0.45), 6.0, (1.0, 1.0, 1.0))]),
    "B": ((0.30, 0.26, 0.20), [((-0.22, -0.28, 0.38), 9.0, (1.0, 0.86, 0.72)),
                               ((0.35, -0.10, 0.25), 2.0, (0.75, 0.85, 1.0))]),
}
CLASS_IDS = {"wine_cup": 1, "tall_cup": 2, "glass_jar": 3, "champagne_flute": 4, "bottle": 5}


def fail(msg):
    raise SystemExit("cycles_scene.py: " + msg)


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="cycles_scene.py")
    p.add_argument("--scenes", required=True)
    p.add_argument("--name", required=True)
    p.add_argument("--assets", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--spp", type=int, default=64)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=0)
    return p.parse_args(argv)


# ---------------------------------------------------------------- textures (numpy, deterministic)
def smooth_noise(rng, n, cells):
    """Value noise: a cells x cells grid of uniform values, bilinearly interpolated, tiling."""
    g = rng.random((cells, cells))
    t = np.arange(n) * cells / n
    i0 = np.floor(t).astype(int) % cells
    i1 = (i0 + 1) % cells
    f = t - np.floor(t)
    f = f * f * (3 - 2 * f)
    rows = g[i0][:, :] * (1 - f)[:, None] + g[i1] * f[:, None]
    return rows[:, i0] * (1 - f)[None, :] + rows[:, i1] * f[None, :]


def calm_texture(pattern, rng, n=512):
    """Low-contrast, low-frequency surfaces in muted colours (sRGB-encoded values in [0, 1])."""
    base = rng.uniform(0.35, 0.7, 3) * np.array([1.0, 0.95, 0.85])
    if pattern == "plasters":
        v = 0.6 * smooth_noise(rng, n, 4) + 0.3 * smooth_noise(rng, n, 9) + 0.1 * smooth_noise(rng, n, 23)
        shade = 0.85 + 0.3 * (v - 0.5)
    elif pattern == "woodgrain":
        y = np.arange(n)[:, None] / n
        warp = smooth_noise(rng, n, 6)
        shade = 0.9 + 0.12 * np.sin(2 * math.pi * (6 * y + 1.5 * warp)) + 0.05 * (smooth_noise(rng, n, 16) - 0.5)
    else:
        fail("unknown calm pattern %r" % pattern)
    return np.clip(base[None, None, :] * shade[:, :, None], 0, 1)


def busy_texture(pattern, rng, n=512):
    """High-contrast, saturated, many-edged surfaces; none of them is a pattern prolit's scenarios draw
    (checker, stripes, colour noise, photos), so the set also tests texture transfer."""
    palette = rng.random((8, 3)) ** 0.7
    palette[rng.integers(0, 8, 3)] = [[0.95, 0.95, 0.9], [0.05, 0.05, 0.08], [0.9, 0.15, 0.1]]
    yy, xx = np.mgrid[0:n, 0:n] / n
    if pattern == "voronoi":
        k = 60
        pts = rng.random((k, 2))
        best = np.full((n, n), 9.0)
        second = np.full((n, n), 9.0)
        label = np.zeros((n, n), int)
        for i, (px, py) in enumerate(pts):
            for ox in (-1, 0, 1):
                for oy in (-1, 0, 1):
                    d = (xx - px - ox) ** 2 + (yy - py - oy) ** 2
                    closer = d < best
                    second = np.where(closer, best, np.minimum(second, d))
                    label = np.where(closer, i, label)
                    best = np.where(closer, d, best)
        img = palette[label % 8]
        edge = (np.sqrt(second) - np.sqrt(best)) < 0.006
        img[edge] = 0.02
    elif pattern == "rectangles":
        img = np.empty((n, n, 3))
        img[:] = palette[0]
        for _ in range(90):
            x0, y0 = rng.integers(0, n, 2)
            w, h = rng.integers(n // 40, n // 6, 2)
            c = palette[rng.integers(0, 8)]
            xs = np.arange(x0, x0 + w) % n
            ys = np.arange(y0, y0 + h) % n
            img[np.ix_(ys, xs)] = c
    elif pattern == "plaid":
        img = np.zeros((n, n, 3))
        for axis in (0, 1):
            t = (xx if axis == 0 else yy)
            for _ in range(5):
                f = rng.integers(3, 14)
                c = palette[rng.integers(0, 8)]
                band = (np.sin(2 * math.pi * f * t + rng.uniform(0, 6.3)) > 0.55)
                img = np.where(band[:, :, None], 0.5 * img + 0.5 * c, img)
        img = np.clip(img * 1.6, 0, 1)
    else:
        fail("unknown busy pattern %r" % pattern)
    return np.clip(img, 0, 1)


def write_png(path, rgb):
    """8-bit RGB PNG of an (h, w, 3) array in [0, 1] (row 0 at the top)."""
    h, w, _ = rgb.shape
    raw = b"".join(b"\x00" + row.tobytes() for row in np.round(rgb * 255).astype(np.uint8))
    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def srgb_to_linear(s):
    return np.where(s <= 0.04045, s / 12.92, ((s + 0.055) / 1.055) ** 2.4)


def linear_float_image(name, srgb):
    """A float Blender image of the texels decoded to linear (prolit decodes, then interpolates)."""
    h, w, _ = srgb.shape
    px = np.ones((h, w, 4), np.float32)
    px[:, :, :3] = srgb_to_linear(srgb)
    im = bpy.data.images.new(name + "_linear", w, h, alpha=True, float_buffer=True)
    im.colorspace_settings.name = "Linear"
    im.pixels.foreach_set(px[::-1].ravel())  # Blender's rows run bottom-up
    return im


# ---------------------------------------------------------------- materials
def empty_material(name):
    """A node material with nothing but its output node: (material, node tree, output node)."""
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nt = m.node_tree
    nt.nodes.clear()
    return m, nt, nt.nodes.new("ShaderNodeOutputMaterial")


def surface_material(name, png_image):
    """Principled (exported: metallic 0, roughness 1, specular 0 reads as Lambertian in prolit) with the
    8-bit texture; use_for_render switches it to the render's Diffuse BSDF."""
    m, nt, out = empty_material(name)
    tex = nt.nodes.new("ShaderNodeTexImage")
    tex.image = png_image
    tex.interpolation, tex.extension = "Linear", "REPEAT"
    pr = nt.nodes.new("ShaderNodeBsdfPrincipled")
    pr.name = "Principled"
    pr.inputs["Metallic"].default_value = 0.0
    pr.inputs["Roughness"].default_value = 1.0
    pr.inputs["Specular"].default_value = 0.0
    nt.links.new(tex.outputs["Color"], pr.inputs["Base Color"])
    nt.links.new(pr.outputs["BSDF"], out.inputs["Surface"])
    return m


def use_for_render(m, render_image):
    """Renders `m` as a pure Diffuse BSDF of `render_image` (the texels decoded to linear floats)."""
    nt = m.node_tree
    out = [n for n in nt.nodes if n.type == "OUTPUT_MATERIAL"][0]
    tex = nt.nodes.new("ShaderNodeTexImage")
    tex.image = render_image
    tex.interpolation, tex.extension = "Linear", "REPEAT"
    df = nt.nodes.new("ShaderNodeBsdfDiffuse")
    df.inputs["Roughness"].default_value = 0.0
    nt.links.new(tex.outputs["Color"], df.inputs["Color"])
    nt.links.new(df.outputs["BSDF"], out.inputs["Surface"])


def glass_material():
    m, nt, out = empty_material("glass")
    b = nt.nodes.new("ShaderNodeBsdfPrincipled")
    b.inputs["Base Color"].default_value = (1, 1, 1, 1)
    b.inputs["Metallic"].default_value = 0.0
    b.inputs["Roughness"].default_value = 0.0
    b.inputs["Transmission"].default_value = 1.0
    b.inputs["Transmission Roughness"].default_value = 0.0
    b.inputs["IOR"].default_value = GLASS_IOR
    b.inputs["Specular"].default_value = 0.5
    nt.links.new(b.outputs["BSDF"], out.inputs["Surface"])
    return m


def diffuse_material(name, rgb):
    m, nt, out = empty_material(name)
    df = nt.nodes.new("ShaderNodeBsdfDiffuse")
    df.inputs["Color"].default_value = (*rgb, 1)
    df.inputs["Roughness"].default_value = 0.0
    nt.links.new(df.outputs["BSDF"], out.inputs["Surface"])
    return m


# ---------------------------------------------------------------- geometry
def read_ply(path):
    """prolit's binary little-endian PLY (x y z nx ny nz floats; uchar-count int faces): vertices, triangles."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").split("\n")
    nv = int([l for l in header if l.startswith("element vertex")][0].split()[2])
    nf = int([l for l in header if l.startswith("element face")][0].split()[2])
    if "format binary_little_endian 1.0" not in header or len([l for l in header if l.startswith("property float")]) != 6:
        fail("%s: not prolit's PLY layout" % path)
    v = np.frombuffer(data, "<f4", nv * 6, end).reshape(nv, 6)[:, :3].astype(np.float64)
    f = np.frombuffer(data, np.dtype([("n", "u1"), ("i", "<i4", 3)]), nf, end + nv * 24)
    if np.any(f["n"] != 3):
        fail("%s: faces must be triangles" % path)
    return v, f["i"].astype(np.int64)


def mesh_object(name, verts_gltf, tris, material, pass_index, scene):
    """A Blender mesh of a model given in glTF's frame (y up), converted to Blender's (z up)."""
    vb = np.stack([verts_gltf[:, 0], -verts_gltf[:, 2], verts_gltf[:, 1]], axis=1)
    me = bpy.data.meshes.new(name)
    me.from_pydata(vb.tolist(), [], tris.tolist())
    for poly in me.polygons:
        poly.use_smooth = True
    me.materials.append(material)
    me.update()
    ob = bpy.data.objects.new(name, me)
    ob.pass_index = pass_index
    scene.collection.objects.link(ob)
    return ob, vb


def quad(name, corners, uv_repeat, material, scene):
    me = bpy.data.meshes.new(name)
    me.from_pydata(corners, [], [(0, 1, 2, 3)])
    uvl = me.uv_layers.new(name="UVMap")
    for li, uv in enumerate([(0, 0), (uv_repeat, 0), (uv_repeat, uv_repeat), (0, uv_repeat)]):
        uvl.data[li].uv = uv
    me.materials.append(material)
    me.update()
    ob = bpy.data.objects.new(name, me)
    scene.collection.objects.link(ob)
    return ob


def look_at(pos, target):
    f = (Vector(target) - Vector(pos)).normalized()
    x = f.cross(Vector((0, 0, 1))).normalized()
    z = -f
    y = z.cross(x)
    return Matrix(((x[0], y[0], z[0]), (x[1], y[1], z[1]), (x[2], y[2], z[2])))


def rows(M):
    return [[float(M[r][c]) for c in range(4)] for r in range(4)]


# ---------------------------------------------------------------- the scene
def main():
    args = parse_args()
    with open(args.scenes) as f:
        listing = json.load(f)
    entry = [s for s in listing["scenes"] if s["name"] == args.name]
    if len(entry) != 1:
        fail("%s: no single scene named %r" % (args.scenes, args.name))
    s = entry[0]
    if s["class"] not in CLASS_IDS or s["lighting"] not in LIGHTING:
        fail("%s: scene %r has an unknown class or lighting" % (args.scenes, args.name))
    out = args.out
    os.makedirs(os.path.join(out, "cycles"), exist_ok=True)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    rng = np.random.default_rng(s["texture_seed"])

    # Textures: floor and wall of one family, each its own draw.
    images = {}
    for part in ("floor", "wall"):
        srgb = (calm_texture if s["texture"] == "calm" else busy_texture)(s["pattern"], rng)
        png = os.path.join(out, part + ".png")
        write_png(png, srgb)
        im = bpy.data.images.load(png)
        im.colorspace_settings.name = "sRGB"
        images[part] = (im, linear_float_image(part, np.asarray(srgb, np.float64)))
    m_floor = surface_material("floor", images["floor"][0])
    m_wall = surface_material("wall", images["wall"][0])
    # Tiles: calm 1 m (floor) and 1 m (wall) a tile, busy 0.375 m and 0.4 m (cells of 2-6 cm).
    rep_floor, rep_wall = (3.0, 2.0) if s["texture"] == "calm" else (8.0, 5.0)
    floor = quad("floor", [(-1.5, -1.5, 0), (1.5, -1.5, 0), (1.5, 1.5, 0), (-1.5, 1.5, 0)], rep_floor, m_floor, scene)
    wall = quad("wall", [(-1.5, WALL_Y, 0), (1.5, WALL_Y, 0), (1.5, WALL_Y, 2.0), (-1.5, WALL_Y, 2.0)], rep_wall, m_wall, scene)
    floor.pass_index, wall.pass_index = 1, 2

    # The object: model (axis +z in Blender) tilted about x, yawed about z, centred, 0.5 mm up.
    verts, tris = read_ply(os.path.join(args.assets, s["class"] + ".ply"))
    glass, vb = mesh_object(s["class"], verts, tris, glass_material(), PASS_GLASS, scene)
    parts = [(glass, vb)]
    if s["class"] == "bottle":
        cv, ct = read_ply(os.path.join(args.assets, "bottle_cap.ply"))
        parts.append(mesh_object("bottle_cap", cv, ct, diffuse_material("cap", CAP_RGB), PASS_CAP, scene))
    R = (Matrix.Rotation(math.radians(s["yaw_deg"]), 4, "Z") @ Matrix.Rotation(math.radians(s["tilt_deg"]), 4, "X"))
    allv = np.concatenate([p[1] for p in parts])
    rv = allv @ np.array(R.to_3x3()).T
    lo, hi = rv.min(axis=0), rv.max(axis=0)
    shift = Vector((-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, LIFT_M - lo[2]))
    world_from_object_b = Matrix.Translation(shift) @ R
    for ob, _ in parts:
        ob.matrix_world = world_from_object_b
    centre = Vector(((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2)) + shift

    # Lights and world.
    world_rgb, lights = LIGHTING[s["lighting"]]
    for i, (pos, power, rgb) in enumerate(lights):
        ld = bpy.data.lights.new("light%d" % i, "POINT")
        ld.energy, ld.color, ld.shadow_soft_size, ld.use_custom_distance = power, rgb, 0.0, False
        lo_ = bpy.data.objects.new("light%d" % i, ld)
        lo_.location = pos
        scene.collection.objects.link(lo_)
    w = bpy.data.worlds.new("world")
    w.use_nodes = True
    w.node_tree.nodes["Background"].inputs["Color"].default_value = (*world_rgb, 1)
    w.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0
    scene.world = w

    # The rig: 25 parallel cameras, row 0 at the top (lf_scene.py's rig).
    el, az, d = math.radians(s["elevation_deg"]), math.radians(s["azimuth_deg"]), s["distance_m"]
    eye = centre + d * Vector((math.sin(az) * math.cos(el), -math.cos(az) * math.cos(el), math.sin(el)))
    R0 = look_at(eye, centre)
    half = d * math.tan(math.radians(HFOV_DEG / 2))
    ox, oy = s["off_centre"]
    aim = centre - ox * half * R0.col[0] + oy * half * R0.col[1]
    Rc = look_at(eye, aim)
    lens = 18.0 / math.tan(math.radians(HFOV_DEG / 2))
    fx = (IMG / 2) / math.tan(math.radians(HFOV_DEG / 2))
    views = []
    world_pts = np.array([world_from_object_b @ Vector(p) for p in allv])
    for r in range(GRID):
        for c in range(GRID):
            p = eye + Rc.col[0] * (c - GRID // 2) * BASELINE_M + Rc.col[1] * (GRID // 2 - r) * BASELINE_M
            M = Rc.to_4x4()
            M.translation = p
            cd = bpy.data.cameras.new("view_r%d_c%d" % (r, c))
            cd.type, cd.lens_unit, cd.sensor_fit, cd.sensor_width, cd.lens = "PERSP", "MILLIMETERS", "HORIZONTAL", 36.0, lens
            cd.clip_start, cd.clip_end = 0.01, 100.0
            co = bpy.data.objects.new(cd.name, cd)
            co.matrix_world = M
            scene.collection.objects.link(co)
            # The whole object in view, 2 px from every border (OpenCV: x right, y down, z forward).
            cam = np.array(M.inverted())
            pc = world_pts @ cam[:3, :3].T + cam[:3, 3]
            x = fx * pc[:, 0] / -pc[:, 2] + IMG / 2
            y = -fx * pc[:, 1] / -pc[:, 2] + IMG / 2
            if np.any(pc[:, 2] > -0.05) or x.min() < 2 or y.min() < 2 or x.max() > IMG - 2 or y.max() > IMG - 2:
                fail("%s: the object leaves view %s (x %.1f..%.1f, y %.1f..%.1f px)" % (args.name, cd.name, x.min(), x.max(), y.min(), y.max()))
            views.append(co)
    scene.camera = views[12]

    # Cycles as the comparison scripts.
    rd = scene.render
    rd.engine = "CYCLES"
    rd.resolution_x = rd.resolution_y = IMG
    rd.resolution_percentage = 100
    rd.film_transparent, rd.dither_intensity, rd.use_persistent_data = False, 0.0, True
    rd.threads_mode = "FIXED" if args.threads > 0 else "AUTO"
    if args.threads > 0:
        rd.threads = args.threads
    scene.display_settings.display_device = "sRGB"
    vs = scene.view_settings
    vs.view_transform, vs.look, vs.exposure, vs.gamma = "Standard", "None", 0.0, 1.0
    cy = scene.cycles
    cy.device, cy.samples, cy.seed, cy.use_animated_seed = "CPU", args.spp, args.seed, False
    cy.use_adaptive_sampling = cy.use_denoising = cy.use_preview_denoising = False
    cy.diffuse_bounces, cy.glossy_bounces, cy.transmission_bounces, cy.volume_bounces = 4, 8, 16, 0
    cy.transparent_max_bounces, cy.max_bounces = 8, 32
    cy.caustics_reflective = cy.caustics_refractive = True
    cy.blur_glossy = cy.sample_clamp_direct = cy.sample_clamp_indirect = 0.0
    cy.pixel_filter_type, cy.filter_width = "BOX", 1.0
    vl = scene.view_layers[0]
    vl.use_pass_combined = vl.use_pass_z = vl.use_pass_object_index = True

    # Export for prolit: everything but the object (prolit makes its own from the procedural shape).
    for ob in scene.objects:
        ob.select_set(ob not in [p[0] for p in parts])
    bpy.ops.export_scene.gltf(
        filepath=os.path.join(out, "env.glb"), export_format="GLB", use_selection=True, export_cameras=True,
        export_lights=True, export_yup=True, export_apply=False, export_texcoords=True, export_normals=True,
        export_materials="EXPORT", export_image_format="AUTO", convert_lighting_mode="COMPAT", export_extras=False)
    world_from_object_g = C_B2G @ world_from_object_b @ C_B2G.inverted()
    prolit_scene = {
        "prolit_scene": 1,
        "description": "cross-renderer set scene %s (tools/cross_renderer/cycles_scene.py)" % args.name,
        "materials": {"glass": {"type": "dielectric", "ior": GLASS_IOR}, "cap": {"type": "diffuse", "color": list(CAP_RGB)}},
        "gltf": [{"file": "env.glb", "light_units": "radiometric"}],
        "objects": [{"name": s["class"], "shape": {"type": s["class"], "segments": 128}, "material": "glass",
                     "class": s["class"], "class_id": CLASS_IDS[s["class"]], "transform": {"matrix": rows(world_from_object_g)}}],
        "environment": {"color": list(world_rgb)},
        "rig": {"rows": 5, "cols": 5, "baseline": BASELINE_M, "width": IMG, "height": IMG, "hfov_deg": HFOV_DEG, "camera": "view_r2_c2"},
    }
    if s["class"] == "bottle":
        prolit_scene["objects"].append({"name": "bottle_cap", "shape": {"type": "bottle_cap", "segments": 128}, "material": "cap",
                                        "part_of": "bottle", "transform": {"matrix": rows(world_from_object_g)}})
    with open(os.path.join(out, "prolit_scene.json"), "w") as f:
        json.dump(prolit_scene, f, indent=1)

    # Render the 25 views (Cycles keeps its data between them), the centre one also as EXR.
    use_for_render(m_floor, images["floor"][1])
    use_for_render(m_wall, images["wall"][1])
    ims = rd.image_settings
    seconds = []
    for co in views:
        scene.camera = co
        ims.file_format, ims.color_mode, ims.color_depth, ims.compression = "PNG", "RGB", "8", 15
        rd.filepath = os.path.join(out, "cycles", co.name + ".png")
        t0 = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        seconds.append(time.perf_counter() - t0)
        if co is views[12]:
            ims.file_format, ims.color_mode, ims.color_depth, ims.exr_codec = "OPEN_EXR_MULTILAYER", "RGBA", "32", "ZIP"
            bpy.data.images["Render Result"].save_render(os.path.join(out, "cycles", "centre.exr"), scene=scene)
    info = {"scene": s, "spp": args.spp, "cycles_seed": args.seed, "blender_version": bpy.app.version_string,
            "world_from_object_gltf": rows(world_from_object_g),
            "views": [{"name": co.name, "world_from_camera_gltf_opencv": rows(C_B2G @ co.matrix_world @ Matrix.Diagonal((1, -1, -1, 1)))}
                      for co in views],
            "lights_blender": [{"position": list(p), "power_w": pw, "intensity_w_per_sr": pw / (4 * math.pi), "rgb": list(c)}
                               for p, pw, c in lights],
            "world_rgb": list(world_rgb), "render_seconds": seconds, "render_seconds_total": sum(seconds),
            "pass_index": {"floor": 1, "wall": 2, "glass": PASS_GLASS, "cap": PASS_CAP}}
    with open(os.path.join(out, "cycles_scene.json"), "w") as f:
        json.dump(info, f, indent=1)
    print("CROSSSCENE %s %.1f s" % (args.name, sum(seconds)))


main()
