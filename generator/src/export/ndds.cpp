#include "export_dataset.h"

#include <prolit/scenes/mesh_measure.h>

#include <fmt/format.h>

#include <cmath>
#include <map>
#include <numbers>

namespace prolit::exporters {

// NDDS / DOPE: rigNNN/<view>/ capturer folders (one set of intrinsics each); lengths in cm, camera frame OpenCV.
void writeNdds(const ExportDataset& ds, const fs::path& out, const ExportOptions&) {
  std::map<std::string, MeshData> meshes;
  std::map<std::string, bool> closedMesh;
  std::map<std::string, std::pair<Vec3d, Vec3d>> bounds;  // class -> bbox (m, object frame)
  json classes = json::array(), objects = json::array();
  for (const json& c : ds.identity()["classes"]) {
    const std::string name = c["name"];
    meshes[name] = ds.classMesh(name);
    closedMesh[name] = c["mesh"] == "built-in";
    const Eigen::AlignedBox3f box = pointBounds(meshes[name].positions);
    const Vec3d lo = box.min().cast<double>(), hi = box.max().cast<double>();
    bounds[name] = {lo, hi};
    classes.push_back(name);
    const Vec3d size = (hi - lo) * 100.0;
    objects.push_back({{"class", name}, {"segmentation_class_id", c["class_id"]},
                       {"fixed_model_transform", {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}},
                       {"cuboid_dimensions", {size.x(), size.y(), size.z()}}});
  }
  const json objectSettings = {{"exported_object_classes", classes}, {"exported_objects", objects}};
  // NDDS readers take one _camera_settings.json per capturer folder, so a folder must hold one
  // set of intrinsics. Off-centre views' principal points follow each sequence's focus distance:
  // frames are grouped by the intrinsics of the whole rig (in order of first appearance), one
  // rigNNN/ folder per group with a capturer folder per view; rigs.json says which frames went where.
  std::map<std::string, int> groupOf;  // all views' K, printed exactly -> group
  json rigs = json::array();
  std::map<std::pair<int, int>, bool> folderMade;  // (group, view)
  for (int64_t k = 0; k < ds.frames(); ++k) {
    const io::FrameRecord f = ds.frame(k);
      const int width = f.rig.spec().width, height = f.rig.spec().height;
    std::string key;
    for (int v = 0; v < ds.views(); ++v) key += json(flat9(f.rig.intrinsics(v))).dump() + ";";
    const auto [it, isNew] = groupOf.emplace(key, int(groupOf.size()));
    const int group = it->second;
    if (isNew) rigs.push_back({{"folder", fmt::format("rig{:03d}", group)}, {"focus_distance_m", f.rig.spec().focusDistance}, {"frames", json::array()}});
    rigs[size_t(group)]["frames"].push_back(k);
    for (int v = 0; v < ds.views(); ++v) {
      if (!f.hasLabels(v)) continue;
      const fs::path vd = out / fmt::format("rig{:03d}", group) / f.rig.viewName(v);
      const Mat3d K = f.rig.intrinsics(v);
      if (!folderMade[{group, v}]) {
        folderMade[{group, v}] = true;
        writeText(vd / "_object_settings.json", objectSettings.dump(2) + "\n");
        const double hfov = degreesFromRadians(2.0 * std::atan(0.5 * width / K(0, 0)));
        writeText(vd / "_camera_settings.json",
                  json({{"camera_settings",
                         {{{"name", f.rig.viewName(v)},
                           {"horizontal_fov", hfov},
                           {"intrinsic_settings", {{"resX", width}, {"resY", height}, {"fx", K(0, 0)}, {"fy", K(1, 1)}, {"cx", K(0, 2)}, {"cy", K(1, 2)}, {"s", 0}}},
                           {"captured_image_size", {{"width", width}, {"height", height}}}}}}})
                          .dump(2) + "\n");
      }
      linkOrCopy(f.viewImage(v), vd / fmt::format("{:06d}.png", k));
      const auto inst = readLabel<uint16_t>(f.labelImage(v, "instance"), width, height);
      const Mat4d world = f.rig.worldFromView(v);
      const Quatd qc(Mat3d(world.topLeftCorner<3, 3>()));
      json frameObjects = json::array();
      auto project = [&](const Vec3d& p) { const Vec3d q = K * (p / p.z()); return json{q.x(), q.y()}; };
      for (const io::FrameObject& o : f.objects) {
        const std::string& cls = o.className;
        const Mat4d pose = viewFromObject(f, o, v);
        const Mat3d R = pose.topLeftCorner<3, 3>();
        const Vec3d t = pose.topRightCorner<3, 1>();
        const auto [lo, hi] = bounds[cls];
        // DOPE's corner order exactly (Deep_Object_Pose, cuboid.py, Cuboid3d.generate_vertexes):
        // object x right, y DOWN, z front, so "top" is -y; FrontTopRight (+x, -y, +z),
        // FrontTopLeft, FrontBottomLeft, FrontBottomRight, then the same at the rear (-z); the
        // centroid last. (prolit's models are y-up: DOPE's "top" face is the glass's base side.)
        const double right = hi.x(), left = lo.x(), top = lo.y(), bottom = hi.y(), front = hi.z(), rear = lo.z();
        const Vec3d corners[8] = {{right, top, front}, {left, top, front}, {left, bottom, front}, {right, bottom, front},
                                  {right, top, rear},  {left, top, rear},  {left, bottom, rear},  {right, bottom, rear}};
        json cuboid = json::array(), projected = json::array();
        for (const Vec3d& c : corners) {
          const Vec3d pc = R * c + t;
          cuboid.push_back({pc.x() * 100, pc.y() * 100, pc.z() * 100});
          projected.push_back(project(pc));
        }
        const Vec3d centroid = R * (0.5 * (lo + hi)) + t;
        projected.push_back(project(centroid));
        PixelBox vis;
        for (int y = 0; y < height; ++y)
          for (int x = 0; x < width; ++x)
            if (inst[size_t(y) * width + x] == o.instanceId) vis.add(x, y);
        // Visibility: visible silhouette pixels over the whole silhouette, including what the
        // image border cuts off (as BOP's visib_fract).
        const FullSilhouette sil = fullSilhouette(meshes[cls], closedMesh.at(cls), pose, K, width, height);
        const int64_t allCount = sil.countAll;
        int64_t visibleInSilhouette = 0, inImage = 0;
        for (size_t i = 0; i < sil.inImage.size(); ++i) {
          visibleInSilhouette += sil.inImage[i] && inst[i] == o.instanceId;
          inImage += sil.inImage[i] != 0;
        }
        const Quatd q(R);
        json poseT = json::array();  // NDDS pose_transform: row-vector convention (transposed), cm
        for (int c = 0; c < 4; ++c)
          poseT.push_back({pose(0, c) * (c == 3 ? 100 : 1), pose(1, c) * (c == 3 ? 100 : 1), pose(2, c) * (c == 3 ? 100 : 1), c == 3 ? 1 : 0});
        frameObjects.push_back({{"class", cls},
                                {"instance_id", o.instanceId},
                                {"visibility", allCount ? double(visibleInSilhouette) / double(allCount) : 0.0},
                                // KITTI's sense: the share of the silhouette the image border cuts off
                                // (0 = wholly inside, occlusion aside); not an NDDS field, readers skip it.
                                {"truncated", allCount ? double(allCount - inImage) / double(allCount) : 0.0},
                                // DOPE's PnP returns the cuboid centroid's position: "location" is that point
                                // (with the model's rotation), pose_transform the model origin's (the glass base).
                                {"location", {centroid.x() * 100, centroid.y() * 100, centroid.z() * 100}},
                                {"model_origin_location", {t.x() * 100, t.y() * 100, t.z() * 100}},
                                {"quaternion_xyzw", {q.x(), q.y(), q.z(), q.w()}},
                                {"pose_transform", poseT},
                                {"cuboid_centroid", {centroid.x() * 100, centroid.y() * 100, centroid.z() * 100}},
                                {"projected_cuboid_centroid", project(centroid)},
                                {"bounding_box", {{"top_left", {vis.count ? vis.y0 : -1, vis.count ? vis.x0 : -1}},
                                                  {"bottom_right", {vis.count ? vis.y1 : -1, vis.count ? vis.x1 : -1}}}},
                                {"cuboid", cuboid},
                                {"projected_cuboid", projected}});
      }
      const json frameJson = {{"camera_data", {{"location_worldframe", {world(0, 3) * 100, world(1, 3) * 100, world(2, 3) * 100}},
                                               {"quaternion_xyzw_worldframe", {qc.x(), qc.y(), qc.z(), qc.w()}},
                                               {"intrinsics", {{"fx", K(0, 0)}, {"fy", K(1, 1)}, {"cx", K(0, 2)}, {"cy", K(1, 2)}}},
                                               {"width", width}, {"height", height}}},
                              {"objects", frameObjects}};
      writeText(vd / fmt::format("{:06d}.json", k), frameJson.dump(1) + "\n");
    }
  }
  writeText(out / "rigs.json", rigs.dump(1) + "\n");
}

}  // namespace prolit::exporters
