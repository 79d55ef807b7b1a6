#include "export_dataset.h"

#include <prolit/io/bop_depth.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/mesh_export.h>
#include <prolit/scenes/mesh_measure.h>

#include <fmt/format.h>

#include <cmath>
#include <map>

namespace prolit::exporters {

namespace {
// bop_toolkit's misc.calc_2d_bbox: [x_min, y_min, x_max - x_min, y_max - y_min] (no +1).
json bopBbox(int x0, int y0, int x1, int y1) { return json{x0, y0, x1 - x0, y1 - y0}; }
}  // namespace

// BOP (scenewise; the 25 views flattened into the images of a scene, image_map.json maps back).
void writeBop(const ExportDataset& ds, const fs::path& out, const ExportOptions& opt) {
  const double depthScale = io::kBopDepthScaleMm;  // uint16 depth * 0.1 = mm (max 6.55 m; io/bop_depth.h)
  std::map<std::string, int> classIds;
  std::map<std::string, MeshData> meshes;  // metres, object frame
  std::map<std::string, bool> closedMesh;
  json modelsInfo = json::object();
  for (const json& c : ds.identity()["classes"]) {
    const std::string name = c["name"];
    const int id = c["class_id"];
    classIds[name] = id;
    MeshData mesh = ds.classMesh(name);
    meshes[name] = mesh;
    closedMesh[name] = c["mesh"] == "built-in";  // the built-in models are closed shells (their label test checks it)
    for (Vec3f& p : mesh.positions) p *= 1000.0f;  // mm
    const Eigen::AlignedBox3f box = pointBounds(mesh.positions);
    const Vec3f lo = box.min(), hi = box.max();
    writePly((out / "models" / fmt::format("obj_{:06d}.ply", id)).string(), mesh, "millimetres");  // BOP models are in mm
    double diameter = 0.0;
    if (c["mesh"] == "built-in") {
      diameter = profileDiameter(labelledProfiles(name)) * 1000.0;  // exact for the revolved glass (and cap)
    } else {  // user meshes: the exact largest vertex distance
      diameter = pointSetDiameter(mesh.positions);
    }
    json info = {{"diameter", diameter}, {"min_x", lo.x()}, {"min_y", lo.y()}, {"min_z", lo.z()},
                 {"size_x", hi.x() - lo.x()}, {"size_y", hi.y() - lo.y()}, {"size_z", hi.z() - lo.z()}};
    if (c["mesh"] == "built-in") info["symmetries_continuous"] = json::array({{{"axis", {0, 1, 0}}, {"offset", {0, 0, 0}}}});
    modelsInfo[std::to_string(id)] = info;
  }
  writeText(out / "models" / "models_info.json", modelsInfo.dump(2) + "\n");
  // bop_toolkit's evaluation reads models_eval/ (the same models here: they are already the exact
  // labelled meshes, in mm).
  for (const auto& [name, id] : classIds) linkOrCopy(out / "models" / fmt::format("obj_{:06d}.ply", id), out / "models_eval" / fmt::format("obj_{:06d}.ply", id));
  writeText(out / "models_eval" / "models_info.json", modelsInfo.dump(2) + "\n");
  json imageMap = json::object();
  json targets = json::array();  // test_targets_bop19.json: per image and object, the instances with visib_fract >= 0.1
  bool cameraWritten = false;
  for (int64_t scene0 = 0; scene0 < ds.frames(); scene0 += opt.framesPerScene) {
    const int sceneId = int(scene0 / opt.framesPerScene);
    const fs::path sd = out / "train_pbr" / fmt::format("{:06d}", sceneId);
    json sceneCamera = json::object(), sceneGt = json::object(), sceneGtInfo = json::object();
    for (int64_t k = scene0; k < std::min<int64_t>(ds.frames(), scene0 + opt.framesPerScene); ++k) {
      const io::FrameRecord f = ds.frame(k);
      const int width = f.rig.spec().width, height = f.rig.spec().height;
      const int w = width, h = height;
      if (!cameraWritten) {
        // The dataset's one camera: the centre view's intrinsics (every image's own K is in
        // scene_camera.json), whichever views carry labels (--labels-all-views starts at r0_c0).
        const Mat3d Kc = f.rig.intrinsics(f.rig.centreView());
        writeText(out / "camera.json", json({{"cx", Kc(0, 2)}, {"cy", Kc(1, 2)}, {"fx", Kc(0, 0)}, {"fy", Kc(1, 1)}, {"width", w},
                                             {"height", h}, {"depth_scale", depthScale}}).dump(2) + "\n");
        cameraWritten = true;
      }
      for (int v = 0; v < ds.views(); ++v) {
        if (!f.hasLabels(v)) continue;
        const int im = int((k - scene0) * ds.views() + v);
        const std::string imName = fmt::format("{:06d}", im);
        imageMap[std::to_string(sceneId)][std::to_string(im)] = {{"frame", k}, {"view", v}, {"view_name", f.rig.viewName(v)}};
        const Mat3d K = f.rig.intrinsics(v);
        linkOrCopy(f.viewImage(v), sd / "rgb" / (imName + ".png"));
        const auto depth = readLabel<float>(f.labelImage(v, "depth"), w, h);
        std::vector<uint16_t> d16(depth.size());
        for (size_t i = 0; i < depth.size(); ++i) d16[i] = io::bopDepthUnits(depth[i]);
        writeGreyPng(sd / "depth" / (imName + ".png"), w, h, d16);
        const Mat4d viewFromWorld = f.rig.worldFromView(v).inverse();
        sceneCamera[std::to_string(im)] = {{"cam_K", flat9(K)}, {"cam_R_w2c", flat9(viewFromWorld.topLeftCorner<3, 3>())},
                                           {"cam_t_w2c", {viewFromWorld(0, 3) * 1000, viewFromWorld(1, 3) * 1000, viewFromWorld(2, 3) * 1000}},
                                           {"depth_scale", depthScale}};
        const auto inst = readLabel<uint16_t>(f.labelImage(v, "instance"), w, h);
        json gts = json::array(), infos = json::array();
        int gtId = 0;
        for (const io::FrameObject& o : f.objects) {
          const std::string& cls = o.className;
          const Mat4d pose = viewFromObject(f, o, v);
          gts.push_back({{"obj_id", classIds.at(cls)}, {"cam_R_m2c", flat9(pose.topLeftCorner<3, 3>())},
                         {"cam_t_m2c", {pose(0, 3) * 1000, pose(1, 3) * 1000, pose(2, 3) * 1000}}});
          // As bop_toolkit's calc_gt_info.py: px_count_all and bbox_obj over the whole silhouette
          // (enlarged canvas), the visible mask inside the silhouette (its bop19 visibility test
          // only keeps silhouette pixels), boxes [-1, -1, -1, -1] when nothing is visible.
          const FullSilhouette all = fullSilhouette(meshes[cls], closedMesh.at(cls), pose, K, w, h);
          std::vector<uint8_t> visib(all.inImage.size());
          PixelBox bvis;
          int valid = 0;
          for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
              const size_t i = size_t(y) * w + x;
              visib[i] = inst[i] == o.instanceId && all.inImage[i] ? 255 : 0;
              if (all.inImage[i]) valid += d16[i] > 0;
              if (visib[i]) bvis.add(x, y);
            }
          const std::string maskName = fmt::format("{}_{:06d}.png", imName, gtId++);
          writeGreyPng(sd / "mask" / maskName, w, h, all.inImage);
          writeGreyPng(sd / "mask_visib" / maskName, w, h, visib);
          const json none = {-1, -1, -1, -1};
          infos.push_back({{"bbox_obj", bvis.count ? bopBbox(all.x0, all.y0, all.x1, all.y1) : none},
                           {"bbox_visib", bvis.count ? bopBbox(bvis.x0, bvis.y0, bvis.x1, bvis.y1) : none},
                           {"px_count_all", all.countAll},
                           {"px_count_valid", valid},
                           {"px_count_visib", bvis.count},
                           {"visib_fract", all.countAll ? double(bvis.count) / double(all.countAll) : 0.0}});
        }
        sceneGt[std::to_string(im)] = gts;
        sceneGtInfo[std::to_string(im)] = infos;
        std::map<int, int> instancesOf;
        for (size_t g = 0; g < gts.size(); ++g)
          if (infos[g]["visib_fract"].get<double>() >= 0.1) ++instancesOf[gts[g]["obj_id"].get<int>()];
        for (const auto& [obj, count] : instancesOf) targets.push_back({{"im_id", im}, {"inst_count", count}, {"obj_id", obj}, {"scene_id", sceneId}});
      }
    }
    writeText(sd / "scene_camera.json", sceneCamera.dump(1) + "\n");
    writeText(sd / "scene_gt.json", sceneGt.dump(1) + "\n");
    writeText(sd / "scene_gt_info.json", sceneGtInfo.dump(1) + "\n");
  }
  writeText(out / "image_map.json", imageMap.dump(1) + "\n");
  writeText(out / "test_targets_bop19.json", targets.dump(1) + "\n");
  // The lines that register this export in bop_toolkit_lib/dataset_params.py; the toolkit finds a
  // dataset by its folder name under its datasets path, so 'prolit' stands for OUT's folder name.
  std::string ids, symmetric;
  for (const auto& [name, id] : classIds) {
    ids += fmt::format("{}{}", ids.empty() ? "" : ", ", id);
    if (modelsInfo[std::to_string(id)].contains("symmetries_continuous")) symmetric += fmt::format("{}{}", symmetric.empty() ? "" : ", ", id);
  }
  writeText(out / "dataset_params_prolit.py",
            fmt::format("# Lines to add to bop_toolkit_lib/dataset_params.py for this export (written by prolit export);\n"
                        "# 'prolit' stands for the export folder's name under your BOP datasets path.\n"
                        "# get_model_params: obj_ids and symmetric_obj_ids\n"
                        "#     'prolit': [{}],\n"
                        "#     'prolit': [{}],\n"
                        "# get_split_params, before the final else:\n"
                        "#   elif dataset_name == 'prolit':\n"
                        "#     p['scene_ids'] = list(range({}))\n"
                        "#     p['im_size'] = ({}, {})\n"
                        "# and use split 'train' without a split type, through a link train -> train_pbr in the export folder\n"
                        "# (`ln -s train_pbr train`): with split type 'pbr' the toolkit replaces scene_ids by range(50) and\n"
                        "# expects .jpg images. The folder name must have no '_' or '-' (result file names are\n"
                        "# METHOD_DATASET-SPLIT.csv, split at those characters).\n"
                        "# scripts/eval_bop19_pose.py: add to p['errors'][0]['vsd_deltas'] the line\n"
                        "#     'prolit': 15,\n",
                        ids, symmetric, (ds.frames() + opt.framesPerScene - 1) / opt.framesPerScene, ds.identity()["rig"]["width"].get<int>(),
                        ds.identity()["rig"]["height"].get<int>()));

}

}  // namespace prolit::exporters
