"""One calibration case for prolit's path integrator against Blender Cycles (Blender 3.4, CPU).

Runs inside Blender *after* the peer's scene builder has built the comparison scene without
rendering or exporting it:

  blender -b --factory-startup -noaudio --python-exit-code 1 \
      --python ../shared/bench/blender/lf_scene.py --python tools/calibration/cycles_case.py \
      -- --views 0 --no-export --out OUT

(the arguments after "--" are lf_scene.py's; this script is configured by environment variables,
because both scripts see the same argv). The case strips that scene down to isolate one thing, exports
what is left as glTF (the same exporter options as lf_scene.py, so the point light's glTF intensity is
its radiant intensity in W/sr), and renders the centre view with Cycles into a multilayer EXR
(Combined, Depth, IndexOB). tools/calibration/compare_regions.py then compares prolit's render of the
exported glTF with it, region by region (floor 1, wall 2, cup 3 in IndexOB).

Environment:
  CAL_CASE   point_plane | world_plane | texture_plane | one_bounce | full_scene | glass_world |
             second_scene
  CAL_OUT    output folder (created): CASE.glb, CASE_cycles.exr (or CASE_byte.exr and
             CASE_float.exr for the textured cases) with a PNG of each, CASE.json (what the case keeps, its camera and
             light, the Cycles settings)
  CAL_SPP    Cycles samples per pixel (default 1024)
  CAL_VIEW   the camera to render (default view_r2_c2, the centre view); the EXR names carry it when
             it is another view (CASE_byte_view_r0_c0.exr); "all" renders the 25 views one after the
             other in this process (a light field as Cycles renders one: its data kept between the
             renders), each into its own EXR and PNG, and render_seconds is their sum
  CAL_TEXTURES  byte | float | both (default both): which of the two renders of a textured case to make
             (see below); CASE.json's "render_seconds" holds each render's wall time

Cases (everything else as lf_scene.py: camera, light position and power, world colour, box filter):
  point_plane    floor only, constant albedo 0.5, point light, black world, 0 diffuse bounces:
                 point-light units and the cosine law
  world_plane    floor only, constant albedo 0.5, uniform world, no light, 0 diffuse bounces
  texture_plane  floor only with its texture, point light and world, 0 diffuse bounces
  one_bounce     floor and wall with constant albedo 0.5, light and world, 1 diffuse bounce
  full_scene     the whole scene (cup included), 4 diffuse bounces (lf_scene.py's default)
  glass_world    the cup alone in the uniform world, no light: a furnace for a lossless dielectric,
                 whose every pixel has the world's radiance exactly, so any departure is a path the
                 renderer cut or a loss or gain of its glass (run lf_scene.py with larger
                 --glossy-bounces / --transmission-bounces to see Cycles' limits at work)
  second_scene   issue 14's second comparison scene (needs lf_scene.py --jar): the glass jar instead
                 of the cup, a red diffuse box behind it (seen through the glass; object index 5), the
                 wall a constant green-grey Lambertian, the floor's texture kept, the point light moved
                 to the other side, warmer and stronger, and a warm world colour; 4 diffuse bounces

Textured cases render twice: "byte" keeps the 8-bit sRGB PNG (Cycles then interpolates the encoded
bytes and decodes afterwards), "float" gives Cycles the same texels decoded to linear floats first
(interpolation of linear values, as prolit, pbrt-v4, Mitsuba 3 and GPU sRGB textures do).
"""
import json
import math
import os
import time

import bpy
import numpy as np

CASES = {
    # case: (objects kept, constant albedo or None for the textures, light on, world on, diffuse bounces)
    "point_plane": (("floor",), 0.5, True, False, 0),
    "world_plane": (("floor",), 0.5, False, True, 0),
    "texture_plane": (("floor",), None, True, True, 0),
    "one_bounce": (("floor", "wall"), 0.5, True, True, 1),
    "full_scene": (("floor", "wall", "cup"), None, True, True, 4),
    "glass_world": (("cup",), None, False, True, 4),
    "second_scene": (("floor", "wall", "jar", "box"), None, True, True, 4),
}

# second_scene's changes to lf_scene.py's scene (Blender's Z-up frame, metres, linear RGB).
SECOND_WALL_ALBEDO = (0.42, 0.50, 0.40)
SECOND_BOX_ALBEDO = (0.70, 0.12, 0.08)
SECOND_BOX = ((-0.035, 0.06, 0.0), (0.015, 0.10, 0.07))  # axis-aligned corners, on the floor, half behind the jar
SECOND_LIGHT_POS = (-0.22, -0.28, 0.38)
SECOND_LIGHT_POWER_W = 9.0
SECOND_LIGHT_RGB = (1.0, 0.86, 0.72)
SECOND_WORLD_RGB = (0.30, 0.26, 0.20)


def srgb_to_linear(s):
    return np.where(s <= 0.04045, s / 12.92, ((s + 0.055) / 1.055) ** 2.4)


def constant_albedo(material, albedo):
    """Replaces the material's texture by a constant colour (grey level or RGB) in both its glTF and
    its Cycles BSDF."""
    rgba = (*albedo, 1.0) if isinstance(albedo, tuple) else (albedo, albedo, albedo, 1.0)
    nt = material.node_tree
    for name in ("Principled", "Diffuse"):
        node = nt.nodes[name]
        for link in list(node.inputs["Base Color" if name == "Principled" else "Color"].links):
            nt.links.remove(link)
    nt.nodes["Principled"].inputs["Base Color"].default_value = rgba
    nt.nodes["Diffuse"].inputs["Color"].default_value = rgba


def add_box(scene, template, corners, albedo, pass_index):
    """An axis-aligned Lambertian box (outward-facing quads) with a copy of `template`'s
    Principled-for-export / Diffuse-for-render material pair set to a constant albedo."""
    (x0, y0, z0), (x1, y1, z1) = corners
    verts = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
             (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    faces = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    me = bpy.data.meshes.new("box")
    me.from_pydata(verts, [], faces)
    material = template.copy()
    material.name = "box"
    constant_albedo(material, albedo)
    me.materials.append(material)
    me.update()
    ob = bpy.data.objects.new("box", me)
    ob.pass_index = pass_index
    scene.collection.objects.link(ob)
    return ob


def build_second_scene(scene):
    """Turns lf_scene.py's scene (built with --jar) into second_scene (see the docstring above)."""
    if "jar" not in bpy.data.objects:
        raise SystemExit("cycles_case.py: second_scene needs lf_scene.py's --jar")
    bpy.data.objects["jar"].location = (0.02, 0.0, bpy.data.objects["jar"].location[2])
    add_box(scene, bpy.data.objects["wall"].active_material, SECOND_BOX, SECOND_BOX_ALBEDO, 5)
    constant_albedo(bpy.data.objects["wall"].active_material, SECOND_WALL_ALBEDO)
    light = bpy.data.objects["light"]
    light.location = SECOND_LIGHT_POS
    light.data.energy = SECOND_LIGHT_POWER_W
    light.data.color = SECOND_LIGHT_RGB
    scene.world.node_tree.nodes["Background"].inputs["Color"].default_value = (*SECOND_WORLD_RGB, 1.0)


def linear_float_copy(image):
    """A float image holding `image`'s sRGB-encoded texels decoded to linear (alpha kept)."""
    w, h = image.size
    px = np.empty(w * h * 4, dtype=np.float32)
    image.pixels.foreach_get(px)
    px = px.reshape(-1, 4)
    px[:, :3] = srgb_to_linear(px[:, :3].astype(np.float64)).astype(np.float32)
    out = bpy.data.images.new(image.name + "_linear", w, h, alpha=True, float_buffer=True)
    out.colorspace_settings.name = "Linear"
    out.pixels.foreach_set(px.ravel())
    out.pack()
    return out


def link_output(material, node_name):
    """lf_scene.py exports the Principled BSDF (glTF PBR) and renders the Diffuse BSDF (pure Lambert)."""
    nt = material.node_tree
    out = [n for n in nt.nodes if n.type == "OUTPUT_MATERIAL"][0]
    nt.links.new(nt.nodes[node_name].outputs["BSDF"], out.inputs["Surface"])


def save_multilayer_exr(path):
    """Renders the scene's camera into a multilayer EXR and the same render as an 8-bit sRGB PNG beside
    it (Blender's own view transform, as lf_scene.py's PNG views); returns the render's wall time in
    seconds (the render alone, not the scene set-up or the files)."""
    scene = bpy.context.scene
    ims = scene.render.image_settings
    ims.file_format, ims.color_mode, ims.color_depth, ims.exr_codec = "OPEN_EXR_MULTILAYER", "RGBA", "32", "ZIP"
    start = time.perf_counter()
    bpy.ops.render.render(write_still=False)
    seconds = time.perf_counter() - start
    bpy.data.images["Render Result"].save_render(path, scene=scene)
    ims.file_format, ims.color_mode, ims.color_depth = "PNG", "RGB", "8"
    bpy.data.images["Render Result"].save_render(os.path.splitext(path)[0] + ".png", scene=scene)
    return seconds


def main():
    case = os.environ.get("CAL_CASE", "")
    if case not in CASES:
        raise SystemExit("cycles_case.py: CAL_CASE must be one of %s, not %r" % (sorted(CASES), case))
    out = os.environ["CAL_OUT"]
    spp = int(os.environ.get("CAL_SPP", "1024"))
    variants = os.environ.get("CAL_TEXTURES", "both")
    if variants not in ("byte", "float", "both"):
        raise SystemExit("cycles_case.py: CAL_TEXTURES must be byte, float or both, not %r" % variants)
    os.makedirs(out, exist_ok=True)
    keep, albedo, light_on, world_on, bounces = CASES[case]
    scene = bpy.context.scene
    if case == "second_scene":
        build_second_scene(scene)

    for ob in list(scene.objects):
        if ob.type == "MESH" and ob.name not in keep:
            bpy.data.objects.remove(ob, do_unlink=True)
        elif ob.type == "LIGHT" and not light_on:
            bpy.data.objects.remove(ob, do_unlink=True)
    if not world_on:
        scene.world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    textured = [ob.active_material for ob in scene.objects if ob.type == "MESH" and ob.name in ("floor", "wall", "box")]
    if albedo is not None:
        for m in textured:
            constant_albedo(m, albedo)
    scene.cycles.diffuse_bounces = bounces
    scene.cycles.samples = spp
    view = os.environ.get("CAL_VIEW", "view_r2_c2")
    cameras = ["view_r%d_c%d" % (r, c) for r in range(5) for c in range(5)] if view == "all" else [view]
    for cam in cameras:
        if cam not in bpy.data.objects or bpy.data.objects[cam].type != "CAMERA":
            raise SystemExit("cycles_case.py: CAL_VIEW %r is not a camera of the scene" % cam)
    scene.camera = bpy.data.objects[cameras[0]]
    tag = "" if view == "view_r2_c2" else "_" + view

    for m in textured:
        link_output(m, "Principled")
    glb = os.path.join(out, case + ".glb")
    bpy.ops.export_scene.gltf(
        filepath=glb, export_format="GLB", use_selection=False, export_cameras=True, export_lights=True,
        export_yup=True, export_apply=False, export_texcoords=True, export_normals=True,
        export_materials="EXPORT", export_image_format="AUTO", convert_lighting_mode="COMPAT",
        export_extras=False)

    for m in textured:
        link_output(m, "Diffuse")
    renders, seconds = {}, {}
    has_texture = any(n.type == "TEX_IMAGE" for m in textured for n in m.node_tree.nodes
                      if any(link.from_node == n for link in m.node_tree.links))
    def render_cameras(variant):
        """Renders each camera in turn in this one process (Cycles keeps its data between them, as
        lf_scene.py's 25-view render does); returns the EXR's name (a list of 25 for "all") and the summed
        render seconds."""
        names, total = [], 0.0
        for cam in cameras:
            scene.camera = bpy.data.objects[cam]
            names.append("%s_%s%s.exr" % (case, variant, "" if cam == "view_r2_c2" else "_" + cam))
            total += save_multilayer_exr(os.path.join(out, names[-1]))
        return names[0] if len(names) == 1 else names, total

    if not has_texture or variants != "float":
        first = "byte" if has_texture else "cycles"
        renders[first], seconds[first] = render_cameras(first)
    if has_texture and variants != "byte":
        for m in textured:
            node = [n for n in m.node_tree.nodes if n.type == "TEX_IMAGE"][0]
            node.image = linear_float_copy(node.image)
        renders["float"], seconds["float"] = render_cameras("float")

    # The JSON's camera frame is the centre view's when all 25 were rendered.
    scene.camera = bpy.data.objects["view_r2_c2" if view == "all" else view]
    world = scene.world.node_tree.nodes["Background"]
    info = {
        "case": case, "objects": list(keep), "constant_albedo": albedo, "light": light_on,
        "world_rgb": list(world.inputs["Color"].default_value)[:3] if world_on else [0.0, 0.0, 0.0],
        "diffuse_bounces": bounces, "spp": spp, "gltf": os.path.basename(glb), "cycles": renders, "render_seconds": seconds,
        "camera": view, "width": scene.render.resolution_x, "height": scene.render.resolution_y,
        # For the analytic values of the plain cases (Blender's Z-up frame; the camera looks down -Z).
        "world_from_camera_blender": [list(r) for r in scene.camera.matrix_world],
        "hfov_deg": math.degrees(scene.camera.data.angle_x),
        "light_position_blender": list(bpy.data.objects["light"].location) if light_on else None,
        "light_intensity_w_per_sr": bpy.data.objects["light"].data.energy / (4 * math.pi) if light_on else 0.0,
        "light_rgb": list(bpy.data.objects["light"].data.color) if light_on else None,
        "glossy_bounces": scene.cycles.glossy_bounces, "transmission_bounces": scene.cycles.transmission_bounces,
        "blender_version": bpy.app.version_string,
    }
    with open(os.path.join(out, case + tag + ".json"), "w") as f:
        json.dump(info, f, indent=1)
    print("CALCASE " + json.dumps(info))


main()
