// Exporters, each read back with a reader written here (not the exporter's code) and checked
// against the native dataset: BOP poses + K reproject the model onto its mask, COCO RLE decodes to
// the instance mask, NDDS cuboid centroids match the renderer's projected centres, HCI disparity
// follows the benchmark's depth relation from parameters.cfg, WebDataset tars parse as ustar with
// the frame's bytes (and GNU tar agrees).
#include <prolit/core/error.h>
#include <prolit/generator/contact_sheet.h>
#include <prolit/generator/preview.h>
#include <prolit/generator/dataset.h>
#include <prolit/generator/export.h>
#include <prolit/io/frame_record.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/import.h>
#include <prolit/scenes/mesh_export.h>
#include <prolit/scenes/shapes.h>
#include <prolit/testing/temp_dir.h>

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <array>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <unistd.h>

namespace prolit {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

template <class T>
std::vector<T> image(const fs::path& p, OIIO::TypeDesc type, int& w, int& h) {
  auto in = OIIO::ImageInput::open(p.string());
  EXPECT_TRUE(in) << p;
  if (!in) return {};
  w = in->spec().width;
  h = in->spec().height;
  std::vector<T> px(size_t(w) * h * in->spec().nchannels);
  in->read_image(0, 0, 0, in->spec().nchannels, type, px.data());
  return px;
}

class Export : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One folder per process: ctest runs every test of this fixture in its own process, in parallel.
    root_ = fs::temp_directory_path() / ("prolit_export_test_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    try {
      build();
    } catch (const std::exception& e) {
      setupError_ = e.what();
    }
  }
  void SetUp() override { ASSERT_TRUE(setupError_.empty()) << "dataset/export set-up failed: " << setupError_; }
  static void build() {
    // small.json with a negative framing margin, so that some objects are cut by the image border
    // and the exporters' truncation rules (BOP's enlarged canvas, NDDS visibility) are exercised.
    fs::create_directories(root_);
    json scenario = json::parse(slurp(std::string(PROLIT_TEST_DATA_DIR) + "/small.json"));
    scenario["camera"]["margin_px"] = -16;
    scenario["camera"]["look_offset"] = {0.7, 0.9};
    scenario["objects"]["count"] = {2, 2};
    scenario["camera"]["distance_m"] = {0.45, 0.7};
    std::ofstream(root_ / "truncating.json") << scenario.dump(1);
    GenerateOptions o;
    o.scenarioPath = (root_ / "truncating.json").string();
    o.out = (root_ / "ds").string();
    o.frames = 2;
    o.seed = 21;
    o.labelsAllViews = true;
    generateDataset(o);
    for (const std::string& f : exportFormats()) exportDataset(o.out, f, (root_ / f).string());
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }
  static fs::path frameDir(int64_t k) { return root_ / "ds" / "frames" / io::frameFolderName(k); }
  static json frameJson(int64_t k) { return json::parse(slurp(frameDir(k) / "frame.json")); }
  static fs::path root_;
  static std::string setupError_;
};
fs::path Export::root_;
std::string Export::setupError_;

// Our own silhouette of a mesh (mm) at (R, t) seen through K on bop_toolkit's enlarged canvas:
// pixel centres inside any projected triangle (edge functions, either winding). Returns the pixel
// count and the box [x, y, x_max - x_min, y_max - y_min] in image coordinates.
struct Silhouette {
  int64_t count = 0;
  std::array<int, 4> box{-1, -1, -1, -1};
  std::vector<uint8_t> inImage;  // w x h: the part of the silhouette inside the image
};
Silhouette enlargedSilhouette(const MeshData& m, const Mat3d& R, const Vec3d& t, const Mat3d& K, int w, int h) {
  const int W = 3 * w, H = 3 * h;
  std::vector<uint8_t> canvas(size_t(W) * H, 0);
  std::vector<Vec2d> p(m.positions.size());
  for (size_t i = 0; i < p.size(); ++i) {
    const Vec3d q = K * (R * m.positions[i].cast<double>() + t);
    p[i] = Vec2d(q.x() / q.z() + w, q.y() / q.z() + h);
  }
  for (size_t f = 0; f + 2 < m.indices.size(); f += 3) {
    const Vec2d a = p[m.indices[f]], b = p[m.indices[f + 1]], c = p[m.indices[f + 2]];
    const int x0 = std::max(0, int(std::floor(std::min({a.x(), b.x(), c.x()})))), x1 = std::min(W - 1, int(std::ceil(std::max({a.x(), b.x(), c.x()}))));
    const int y0 = std::max(0, int(std::floor(std::min({a.y(), b.y(), c.y()})))), y1 = std::min(H - 1, int(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    auto edge = [](const Vec2d& u, const Vec2d& v, const Vec2d& q) { return (v.x() - u.x()) * (q.y() - u.y()) - (v.y() - u.y()) * (q.x() - u.x()); };
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const Vec2d q(x, y);
        const double e0 = edge(a, b, q), e1 = edge(b, c, q), e2 = edge(c, a, q);
        if ((e0 >= 0 && e1 >= 0 && e2 >= 0) || (e0 <= 0 && e1 <= 0 && e2 <= 0)) canvas[size_t(y) * W + x] = 1;
      }
  }
  Silhouette s;
  s.inImage.assign(size_t(w) * h, 0);
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -(1 << 30), y1 = -(1 << 30);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (canvas[size_t(y) * W + x]) {
        ++s.count;
        if (x >= w && y >= h && x < 2 * w && y < 2 * h) s.inImage[size_t(y - h) * w + (x - w)] = 1;
        x0 = std::min(x0, x - w), y0 = std::min(y0, y - h), x1 = std::max(x1, x - w), y1 = std::max(y1, y - h);
      }
  if (s.count) s.box = {x0, y0, x1 - x0, y1 - y0};
  return s;
}

TEST_F(Export, BopPosesAndIntrinsicsReprojectTheModelOntoItsMask) {
  const fs::path bop = root_ / "bop";
  const json imageMap = json::parse(slurp(bop / "image_map.json"));
  const json gt = json::parse(slurp(bop / "train_pbr/000000/scene_gt.json"));
  const json cam = json::parse(slurp(bop / "train_pbr/000000/scene_camera.json"));
  const json info = json::parse(slurp(bop / "train_pbr/000000/scene_gt_info.json"));
  const json models = json::parse(slurp(bop / "models/models_info.json"));
  ASSERT_EQ(gt.size(), 50u);  // 2 frames x 25 views
  // camera.json is the centre view's camera (view 12 of frame 0 = image 12), not view r0_c0's,
  // although every view carries labels here.
  const json camera = json::parse(slurp(bop / "camera.json"));
  const json& centreK = cam["12"]["cam_K"];
  EXPECT_EQ(camera["fx"], centreK[0]);
  EXPECT_EQ(camera["cx"], centreK[2]);
  EXPECT_EQ(camera["fy"], centreK[4]);
  EXPECT_EQ(camera["cy"], centreK[5]);
  EXPECT_NE(cam["0"]["cam_K"][2], centreK[2]) << "the fixture's views differ in principal point (focus at the target)";
  int checked = 0, truncated = 0;
  for (auto it = gt.begin(); it != gt.end(); ++it) {
    const std::string im = it.key();
    const json& c = cam[im];
    Mat3d K;
    for (int i = 0; i < 9; ++i) K(i / 3, i % 3) = c["cam_K"][i];
    for (size_t g = 0; g < it->size(); ++g) {
      const json& o = (*it)[g];
      const int objId = o["obj_id"];
      const MeshData model = loadMeshFile((bop / "models" / fmt::format("obj_{:06d}.ply", objId)).string());  // assimp, mm
      EXPECT_NE(slurp(bop / "models" / fmt::format("obj_{:06d}.ply", objId)).substr(0, 200).find("comment prolit mesh, millimetres"),
                std::string::npos);  // the header says the unit its vertices are in
      Mat3d R;
      for (int i = 0; i < 9; ++i) R(i / 3, i % 3) = o["cam_R_m2c"][i];
      const Vec3d t(o["cam_t_m2c"][0], o["cam_t_m2c"][1], o["cam_t_m2c"][2]);
      int w, h;
      const auto mask = image<uint8_t>(bop / "train_pbr/000000/mask" / fmt::format("{:06d}_{:06d}.png", std::stoi(im), g), OIIO::TypeDesc::UINT8, w, h);
      const auto visib = image<uint8_t>(bop / "train_pbr/000000/mask_visib" / fmt::format("{:06d}_{:06d}.png", std::stoi(im), g), OIIO::TypeDesc::UINT8, w, h);
      // Every model vertex lands within one pixel of the exported mask (silhouette vertices sit on
      // its edge), wherever a pixel-centre rasteriser shows that part at all: our own silhouette
      // of the PLY at the exported pose (below) has a pixel within one pixel of it. Parts thinner
      // than a pixel between pixel centres (a flute's foot seen edge-on at 48 px) are in neither
      // mask, as in bop_toolkit's renderer; the two masks must then agree within 1 % (+2 pixels).
      const Silhouette own = enlargedSilhouette(model, R, t, K, w, h);
      const auto near = [&](const auto& img, double u, double v) {
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int x = int(std::lround(u)) + dx, y = int(std::lround(v)) + dy;
            if (x >= 0 && y >= 0 && x < w && y < h && img[size_t(y) * w + x]) return true;
          }
        return false;
      };
      int inside = 0, total = 0, subPixel = 0;
      for (const Vec3f& p : model.positions) {
        const Vec3d q = K * (R * p.cast<double>() + t);
        const double u = q.x() / q.z(), v = q.y() / q.z();
        if (u < 0.5 || v < 0.5 || u > w - 1.5 || v > h - 1.5) continue;  // cut off by the border (truncated objects)
        if (!near(own.inImage, u, v)) {
          ++subPixel;
          continue;
        }
        ++total;
        inside += near(mask, u, v);
      }
      EXPECT_LT(subPixel, int(model.positions.size()) / 10) << "image " << im << " object " << g;
      int differ = 0, ownCount = 0;
      for (size_t i = 0; i < mask.size(); ++i) {
        differ += (mask[i] != 0) != (own.inImage[i] != 0);
        ownCount += own.inImage[i] != 0;
      }
      EXPECT_LE(differ, 2 + ownCount / 100) << "image " << im << " object " << g << ": exported mask against our silhouette";
      EXPECT_GT(double(inside) / total, 0.99) << "image " << im << " object " << g;
      double u0 = 1e30, v0 = 1e30, u1 = -1e30, v1 = -1e30;
      for (const Vec3f& p : model.positions) {
        const Vec3d q = K * (R * p.cast<double>() + t);
        u0 = std::min(u0, q.x() / q.z());
        u1 = std::max(u1, q.x() / q.z());
        v0 = std::min(v0, q.y() / q.z());
        v1 = std::max(v1, q.y() / q.z());
      }
      int outside = 0;  // renderer's instance pixels outside the exported pose's projection
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) outside += visib[size_t(y) * w + x] && !(x >= u0 - 1 && x <= u1 + 1 && y >= v0 - 1 && y <= v1 + 1);
      EXPECT_EQ(outside, 0) << "image " << im << " object " << g;
      int visibCount = 0, allCount = 0;
      for (size_t i = 0; i < mask.size(); ++i) {
        EXPECT_FALSE(visib[i] && !mask[i]) << "visible pixel outside the full mask, image " << im;
        visibCount += visib[i] != 0;
        allCount += mask[i] != 0;
      }
      EXPECT_EQ(info[im][g]["px_count_visib"], visibCount);
      // bop_toolkit's calc_gt_info.py, recomputed here with our own rasteriser of the exported PLY on
      // its enlarged canvas (3W x 3H, image at offset (W, H)): px_count_all, visib_fract and
      // bbox_obj cover what the border cuts off; misc.calc_2d_bbox has no +1.
      const Silhouette& large = own;
      const json& gi = info[im][g];
      EXPECT_GE(gi["px_count_all"].get<int64_t>(), allCount);
      truncated += gi["px_count_all"].get<int64_t>() > allCount + 2;
      EXPECT_NEAR(double(gi["px_count_all"].get<int64_t>()), double(large.count), 2.0 + 0.01 * double(large.count)) << "image " << im;
      EXPECT_NEAR(gi["visib_fract"].get<double>(), large.count ? double(visibCount) / double(large.count) : 0.0, 0.01);
      EXPECT_LE(gi["visib_fract"].get<double>(), 1.0);
      if (visibCount == 0) {
        EXPECT_EQ(gi["bbox_obj"], json({-1, -1, -1, -1}));
        EXPECT_EQ(gi["bbox_visib"], json({-1, -1, -1, -1}));
      } else {
        for (int c = 0; c < 4; ++c) EXPECT_NEAR(gi["bbox_obj"][c].get<double>(), double(large.box[c]), 1.0) << "image " << im << " coord " << c;
        int x0 = w, y0 = h, x1 = -1, y1 = -1;
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x)
            if (visib[size_t(y) * w + x]) x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
        EXPECT_EQ(gi["bbox_visib"], json({x0, y0, x1 - x0, y1 - y0}));
      }
      // Model size in mm against the catalogue (metres).
      const json fj = frameJson(imageMap["0"][im]["frame"].get<int>());
      const json& frameObj = fj["objects"][g];
      double height = glassware(frameObj["class"]).height;  // the bottle is labelled with its cap on
      if (frameObj["class"] == "bottle")
        for (const Vec3f& p : makeBottleCap().positions) height = std::max(height, double(p.y()));
      EXPECT_NEAR(models[std::to_string(objId)]["size_y"].get<double>(), height * 1000.0, 0.01 * 1000.0);
      ++checked;
    }
    // Depth: uint16 * depth_scale = mm of the native depth label.
    const json& where = imageMap["0"][im];
    int w, h, w2, h2;
    const auto depth16 = image<uint16_t>(bop / "train_pbr/000000/depth" / fmt::format("{:06d}.png", std::stoi(im)), OIIO::TypeDesc::UINT16, w, h);
    const auto depthM = image<float>(frameDir(where["frame"]) / "labels" / (where["view_name"].get<std::string>() + "_depth.exr"), OIIO::TypeDesc::FLOAT, w2, h2);
    for (size_t i = 0; i < depthM.size(); ++i)
      if (std::isfinite(depthM[i]) && depthM[i] < 6.5) {
        EXPECT_NEAR(depth16[i] * c["depth_scale"].get<double>(), depthM[i] * 1000.0, 0.05 + 1e-6);
      }
  }
  EXPECT_EQ(checked, 100);  // 2 objects in each of the 50 images
  EXPECT_GT(truncated, 0) << "some object-views are cut by the image border (margin_px < 0)";
}

// COCO RLE: column-major runs starting with zeros.
std::vector<uint8_t> decodeRle(const json& seg) {
  const int h = seg["size"][0], w = seg["size"][1];
  std::vector<uint8_t> m(size_t(w) * h, 0);
  size_t pos = 0;
  bool on = false;
  for (const json& c : seg["counts"]) {
    for (long i = 0; i < c.get<long>(); ++i, ++pos)
      if (on) m[(pos % h) * w + pos / h] = 1;
    on = !on;
  }
  EXPECT_EQ(pos, size_t(w) * h);
  return m;
}

TEST_F(Export, BopExportHasWhatTheToolkitsScriptsRead) {
  const fs::path bop = root_ / "bop";
  // bop_toolkit_lib/dataset_params.py: models/ and models_eval/ with obj_{id:06d}.ply and
  // models_info.json; split folder train_pbr/{scene:06d}/rgb/{im_id:06d}.png (read as split
  // 'train' through a link, as the snippet says), and the evaluation's test_targets_bop19.json.
  const json models = json::parse(slurp(bop / "models/models_info.json"));
  EXPECT_EQ(json::parse(slurp(bop / "models_eval/models_info.json")), models);
  for (auto it = models.begin(); it != models.end(); ++it) {
    const std::string ply = fmt::format("obj_{:06d}.ply", std::stoi(it.key()));
    EXPECT_EQ(slurp(bop / "models_eval" / ply), slurp(bop / "models" / ply));
  }
  const json targets = json::parse(slurp(bop / "test_targets_bop19.json"));
  const json gt = json::parse(slurp(bop / "train_pbr/000000/scene_gt.json"));
  const json info = json::parse(slurp(bop / "train_pbr/000000/scene_gt_info.json"));
  // Recount: instances per (image, object) with visib_fract >= 0.1 (the BOP'19 target rule).
  std::map<std::pair<int, int>, int> expected;
  for (auto it = gt.begin(); it != gt.end(); ++it)
    for (size_t g = 0; g < it.value().size(); ++g)
      if (info[it.key()][g]["visib_fract"].get<double>() >= 0.1) ++expected[{std::stoi(it.key()), it.value()[g]["obj_id"].get<int>()}];
  std::map<std::pair<int, int>, int> listed;
  for (const json& t : targets) {
    EXPECT_EQ(t["scene_id"], 0);
    listed[{t["im_id"].get<int>(), t["obj_id"].get<int>()}] = t["inst_count"];
    EXPECT_TRUE(fs::exists(bop / "train_pbr/000000/rgb" / fmt::format("{:06d}.png", t["im_id"].get<int>())));
  }
  EXPECT_EQ(listed, expected);
  EXPECT_FALSE(listed.empty());
  const std::string params = slurp(bop / "dataset_params_prolit.py");
  EXPECT_NE(params.find("p['scene_ids'] = list(range(1))"), std::string::npos) << params;
  EXPECT_NE(params.find("p['im_size'] = (48, 48)"), std::string::npos) << params;
  // The split the toolkit reads as written (its pbr split type forces scene_ids = range(50) and
  // .jpg), and eval_bop19_pose.py's VSD delta, which it keeps per dataset name.
  EXPECT_NE(params.find("ln -s train_pbr train"), std::string::npos) << params;
  EXPECT_NE(params.find("'prolit': 15,"), std::string::npos) << params;
}

TEST_F(Export, CocoRleDecodesToTheInstanceMask) {
  const json coco = json::parse(slurp(root_ / "coco/annotations.json"));
  std::map<int, json> images;
  for (const json& im : coco["images"]) images[im["id"]] = im;
  ASSERT_FALSE(coco["annotations"].empty());
  for (const json& a : coco["annotations"]) {
    const json& im = images[a["image_id"]];
    const json fj = frameJson(im["frame"]);
    const std::string view = fj["views"][im["view"].get<size_t>()]["name"];
    int w, h;
    const auto inst = image<uint16_t>(frameDir(im["frame"]) / "labels" / (view + "_instance.png"), OIIO::TypeDesc::UINT16, w, h);
    // The annotation's extra instance_id names the frame's object; its category is that object's class.
    const int id = a["instance_id"];
    bool listed = false;
    for (const json& o : fj["objects"]) listed |= o["instance_id"] == id && o["class_id"] == a["category_id"];
    EXPECT_TRUE(listed) << "annotation " << a["id"];
    const std::vector<uint8_t> m = decodeRle(a["segmentation"]);
    int area = 0;
    for (size_t i = 0; i < m.size(); ++i) {
      ASSERT_EQ(m[i] != 0, inst[i] == id) << "pixel " << i;
      area += m[i];
    }
    EXPECT_EQ(a["area"], area);
    EXPECT_TRUE(fs::exists(root_ / "coco" / im["file_name"].get<std::string>()));
  }
}

TEST_F(Export, NddsCuboidCentroidsMatchTheRenderersProjectedCentres) {
  int cutViews = 0;  // object-views the border truncates (the fixture's scenario lets parts reach 16 px past it)
  for (int64_t k = 0; k < 2; ++k) {
    const json fj = frameJson(k);
    for (int v : {0, 12, 24}) {
      const std::string view = fj["views"][size_t(v)]["name"];
      // rigs.json names the capturer group of the frame; a group folder holds one set of intrinsics.
      const json rigs = json::parse(slurp(root_ / "ndds" / "rigs.json"));
      std::string group;
      for (const json& g : rigs)
        for (const json& f : g["frames"])
          if (f == k) group = g["folder"];
      ASSERT_FALSE(group.empty()) << "frame " << k << " is in no rig group";
      const fs::path capturer = root_ / "ndds" / group / view;
      const json nd = json::parse(slurp(capturer / fmt::format("{:06d}.json", k)));
      ASSERT_EQ(nd["objects"].size(), fj["objects"].size());
      for (size_t i = 0; i < nd["objects"].size(); ++i) {
        const json& o = nd["objects"][i];
        ASSERT_EQ(o["projected_cuboid"].size(), 9u);
        // frame.json's centre_2d_per_view was projected by the renderer's rig (LightFieldRig::project).
        const json& c2 = fj["objects"][i]["centre_2d_per_view"][size_t(v)];
        EXPECT_NEAR(o["projected_cuboid_centroid"][0].get<double>(), c2[0].get<double>(), 1e-6);
        EXPECT_NEAR(o["projected_cuboid_centroid"][1].get<double>(), c2[1].get<double>(), 1e-6);
        EXPECT_EQ(o["projected_cuboid"][8], o["projected_cuboid_centroid"]);
        // DOPE's own cuboid (Deep_Object_Pose cuboid.py, Cuboid3d: centred at the origin, x right,
        // y down, z front, vertex 0 = FrontTopRight (+x, -y, +z)) posed with quaternion_xyzw at
        // cuboid_centroid must land on projected_cuboid: that is what CuboidPNPSolver inverts.
        const json settingsView = json::parse(slurp(capturer / "_object_settings.json"));
        json dims;
        for (const json& e : settingsView["exported_objects"])
          if (e["class"] == o["class"]) dims = e["cuboid_dimensions"];
        ASSERT_FALSE(dims.is_null());
        const double cw = dims[0], ch = dims[1], cd = dims[2];
        const double r = cw / 2, l = -cw / 2, top = -ch / 2, bottom = ch / 2, front = cd / 2, rear = -cd / 2;
        const Vec3d dope[8] = {{r, top, front}, {l, top, front}, {l, bottom, front}, {r, bottom, front},
                               {r, top, rear},  {l, top, rear},  {l, bottom, rear},  {r, bottom, rear}};
        const Quatd q(o["quaternion_xyzw"][3].get<double>(), o["quaternion_xyzw"][0].get<double>(), o["quaternion_xyzw"][1].get<double>(),
                      o["quaternion_xyzw"][2].get<double>());
        const Vec3d centroid(o["cuboid_centroid"][0].get<double>(), o["cuboid_centroid"][1].get<double>(), o["cuboid_centroid"][2].get<double>());
        // The camera file of the capturer folder is what NDDS readers use: it must be this frame's.
        const json in = json::parse(slurp(capturer / "_camera_settings.json"))["camera_settings"][0]["intrinsic_settings"];
        for (const char* key : {"fx", "fy", "cx", "cy"}) EXPECT_EQ(in[key], nd["camera_data"]["intrinsics"][key]) << key;
        for (int c = 0; c < 8; ++c) {
          const Vec3d pc = q.toRotationMatrix() * dope[c] + centroid;
          EXPECT_NEAR(in["fx"].get<double>() * pc.x() / pc.z() + in["cx"].get<double>(), o["projected_cuboid"][c][0].get<double>(), 1e-4) << c;
          EXPECT_NEAR(in["fy"].get<double>() * pc.y() / pc.z() + in["cy"].get<double>(), o["projected_cuboid"][c][1].get<double>(), 1e-4) << c;
        }
        // Centimetres; "location" is the cuboid centroid (what DOPE's PnP returns), the model
        // origin (the glass base) is model_origin_location = the pose translation.
        EXPECT_EQ(o["location"], o["cuboid_centroid"]);
        EXPECT_GT(o["location"][2].get<double>(), 10.0);
        const json& t = fj["objects"][i]["pose_camera_from_object"]["t_m"];
        if (v == 12) {
          for (int a = 0; a < 3; ++a) EXPECT_NEAR(o["model_origin_location"][size_t(a)].get<double>(), t[size_t(a)].get<double>() * 100.0, 1e-9);
        }
        EXPECT_GE(o["visibility"].get<double>(), 0.0);
        EXPECT_LE(o["visibility"].get<double>(), 1.0);
        // The same definition as BOP's visib_fract (checked there against an own enlarged-canvas
        // raster), truncated objects included: image (frame * 25 + view) of BOP scene 0.
        const json bopInfo = json::parse(slurp(root_ / "bop/train_pbr/000000/scene_gt_info.json"));
        const json& gi = bopInfo[std::to_string(k * 25 + v)][i];
        EXPECT_NEAR(o["visibility"].get<double>(), gi["visib_fract"].get<double>(), 1e-12);
        // truncated: the share of the full silhouette (BOP's px_count_all, enlarged canvas) outside
        // the image, i.e. not in BOP's in-image mask. Both come from the exporters' one silhouette
        // routine; the BOP side is checked against this file's own rasteriser above.
        int mw, mh;
        const auto fullMask = image<uint8_t>(root_ / fmt::format("bop/train_pbr/000000/mask/{:06d}_{:06d}.png", k * 25 + v, i), OIIO::TypeDesc::UINT8, mw, mh);
        int64_t inImage = 0;
        for (uint8_t m : fullMask) inImage += m != 0;
        const double all = double(gi["px_count_all"].get<int64_t>());
        EXPECT_NEAR(o["truncated"].get<double>(), all > 0 ? (all - double(inImage)) / all : 0.0, 1e-12);
        cutViews += o["truncated"].get<double>() > 0.0;
      }
      const json settings = json::parse(slurp(capturer / "_object_settings.json"));
      for (const json& e : settings["exported_objects"]) {
        const GlasswareInfo& g = glassware(e["class"]);
        double height = g.height;  // the bottle is labelled with its cap on
        if (g.name == "bottle")
          for (const Vec3f& p : makeBottleCap().positions) height = std::max(height, double(p.y()));
        EXPECT_NEAR(e["cuboid_dimensions"][1].get<double>(), height * 100.0, 0.01 * height * 100.0);
        EXPECT_NEAR(e["cuboid_dimensions"][0].get<double>(), g.width * 100.0, 0.01 * g.width * 100.0);
      }
    }
  }
  EXPECT_GT(cutViews, 0) << "no checked view of the truncating fixture cuts an object";
}

std::vector<float> readPfm(const fs::path& p, int& w, int& h) {
  std::ifstream f(p, std::ios::binary);
  std::string magic;
  double scale;
  f >> magic >> w >> h >> scale;
  f.get();
  EXPECT_EQ(magic, "Pf");
  EXPECT_LT(scale, 0.0);  // little-endian
  std::vector<float> rows(size_t(w) * h);
  f.read(reinterpret_cast<char*>(rows.data()), std::streamsize(rows.size() * sizeof(float)));
  std::vector<float> top(rows.size());  // PFM stores the bottom row first
  for (int y = 0; y < h; ++y) std::memcpy(&top[size_t(y) * w], &rows[size_t(h - 1 - y) * w], sizeof(float) * size_t(w));
  return top;
}

TEST_F(Export, HciDisparityFollowsTheBenchmarksDepthRelation) {
  for (int64_t k = 0; k < 2; ++k) {
    const fs::path d = root_ / "hci" / fmt::format("{:06d}", k);
    std::map<std::string, double> cfg;
    std::ifstream in(d / "parameters.cfg");
    std::string line;
    while (std::getline(in, line)) {
      const auto eq = line.find(" = ");
      if (eq == std::string::npos) continue;
      try {
        cfg[line.substr(0, eq)] = std::stod(line.substr(eq + 3));
      } catch (...) {
      }
    }
    // Every numeric key the HCI Blender add-on's loader reads (lightfield_blender_addon,
    // OBJECT_OT_load_lightfield: float()/int() of each), so its "load config" works on the export.
    for (const char* key : {"focal_length_mm", "image_resolution_x_px", "image_resolution_y_px", "sensor_size_mm", "fstop", "frustum_disp_min",
                            "frustum_disp_max", "disp_min", "disp_max", "depth_map_scale", "cycles_seed", "num_cams_x", "num_cams_y", "baseline_mm",
                            "focus_distance_m", "center_cam_x_m", "center_cam_y_m", "center_cam_z_m", "center_cam_rx_rad", "center_cam_ry_rad",
                            "center_cam_rz_rad"})
      ASSERT_TRUE(cfg.count(key)) << key;
    {
      std::ifstream again(d / "parameters.cfg");
      std::string text((std::istreambuf_iterator<char>(again)), std::istreambuf_iterator<char>());
      for (const char* key : {"scene", "category", "date", "version", "authors", "contact"}) EXPECT_NE(text.find(std::string("\n") + key + " ="), std::string::npos) << key;
    }
    const double maxRes = std::max(cfg["image_resolution_x_px"], cfg["image_resolution_y_px"]);
    int w, h, w2, h2;
    const auto depth = readPfm(d / "gt_depth_lowres.pfm", w, h);
    const auto disp = readPfm(d / "gt_disp_lowres.pfm", w2, h2);
    const fs::path fd = frameDir(k);
    int we, he;
    const auto exr = image<float>(fd / "labels/view_r2_c2_depth.exr", OIIO::TypeDesc::FLOAT, we, he);
    for (size_t i = 0; i < depth.size(); ++i) {
      ASSERT_EQ(std::isfinite(depth[i]), std::isfinite(exr[i]));
      if (!std::isfinite(depth[i])) continue;
      EXPECT_FLOAT_EQ(depth[i], exr[i]);  // orientation: PFM rows flipped back match the label
      const double expected = cfg["baseline_mm"] * cfg["focal_length_mm"] * maxRes / cfg["sensor_size_mm"] / 1000.0 *
                              (1.0 / depth[i] - 1.0 / cfg["focus_distance_m"]);
      EXPECT_NEAR(disp[i], expected, 1e-4 * std::max(1.0, std::abs(expected)));
    }
    // The opaque-background maps: the first opaque surface behind the glass.
    const auto opaque = readPfm(d / "gt_depth_opaque_lowres.pfm", w, h);
    const auto opaqueDisp = readPfm(d / "gt_disp_opaque_lowres.pfm", w2, h2);
    const auto opaqueExr = image<float>(fd / "labels/view_r2_c2_depth_opaque.exr", OIIO::TypeDesc::FLOAT, we, he);
    ASSERT_EQ(opaque.size(), opaqueExr.size());
    int behindGlass = 0;
    for (size_t i = 0; i < opaque.size(); ++i) {
      ASSERT_EQ(std::isfinite(opaque[i]), std::isfinite(opaqueExr[i]));
      if (!std::isfinite(opaque[i])) continue;
      EXPECT_FLOAT_EQ(opaque[i], opaqueExr[i]);
      behindGlass += std::isfinite(depth[i]) && opaque[i] > depth[i] + 1e-4f;
      const double expected = cfg["baseline_mm"] * cfg["focal_length_mm"] * maxRes / cfg["sensor_size_mm"] / 1000.0 *
                              (1.0 / opaque[i] - 1.0 / cfg["focus_distance_m"]);
      EXPECT_NEAR(opaqueDisp[i], expected, 1e-4 * std::max(1.0, std::abs(expected)));
    }
    EXPECT_GT(behindGlass, 0) << "the glass's pixels see a farther opaque surface";
    for (int v = 0; v < int(cfg["num_cams_x"] * cfg["num_cams_y"]); ++v)
      EXPECT_EQ(slurp(d / fmt::format("input_Cam{:03d}.png", v)), slurp(fd / fmt::format("view_r{}_c{}.png", v / 5, v % 5)));
  }
}

TEST_F(Export, WebDatasetTarsParseAsUstarWithTheFramesBytes) {
  const std::string tar = slurp(root_ / "webdataset/prolit-000000.tar");
  ASSERT_EQ(tar.size() % 512, 0u);
  size_t pos = 0;
  std::vector<std::string> names;
  int npyMembers = 0;
  while (pos + 512 <= tar.size()) {
    const char* hdr = tar.data() + pos;
    if (std::all_of(hdr, hdr + 512, [](char c) { return c == 0; })) break;
    unsigned sum = 0;
    for (int i = 0; i < 512; ++i) sum += (i >= 148 && i < 156) ? ' ' : static_cast<unsigned char>(hdr[i]);
    EXPECT_EQ(sum, std::stoul(std::string(hdr + 148, 6), nullptr, 8));
    EXPECT_EQ(std::string(hdr + 257, 5), "ustar");
    const std::string name(hdr);
    const size_t size = std::stoul(std::string(hdr + 124, 11), nullptr, 8);
    // key = frame folder, the rest the file's path with '/' -> '.'
    const std::string key = name.substr(0, name.find('.'));
    std::string rel = name.substr(name.find('.') + 1);
    if (rel.rfind("labels.", 0) == 0) rel[6] = '/';
    if (rel.ends_with("_instance.npy")) {
      // NumPy's format (numpy/lib/format.py, version 1.0): magic, version, little-endian header
      // length, a dict literal padded so the data starts at a multiple of 64, then the array.
      const std::string npy = tar.substr(pos + 512, size);
      ASSERT_EQ(npy.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8)) << name;
      const size_t headerLen = static_cast<unsigned char>(npy[8]) | size_t(static_cast<unsigned char>(npy[9])) << 8;
      EXPECT_EQ((10 + headerLen) % 64, 0u) << name;
      const std::string header = npy.substr(10, headerLen);
      int w = 0, h = 0;
      const auto png = image<uint16_t>(frameDir(std::stoll(key)) / (rel.substr(0, rel.size() - 4) + ".png"), OIIO::TypeDesc::UINT16, w, h);
      EXPECT_EQ(header, fmt::format("{{'descr': '<u2', 'fortran_order': False, 'shape': ({}, {}), }}", h, w) +
                            std::string(headerLen - 1 - fmt::format("{{'descr': '<u2', 'fortran_order': False, 'shape': ({}, {}), }}", h, w).size(), ' ') + "\n");
      ASSERT_EQ(npy.size(), 10 + headerLen + 2 * png.size()) << name;
      for (size_t i = 0; i < png.size(); ++i)
        ASSERT_EQ(uint16_t(static_cast<unsigned char>(npy[10 + headerLen + 2 * i]) | static_cast<unsigned char>(npy[11 + headerLen + 2 * i]) << 8), png[i]) << name << " pixel " << i;
      ++npyMembers;
    } else {
      EXPECT_EQ(tar.substr(pos + 512, size), slurp(frameDir(std::stoll(key)) / rel)) << name;
    }
    names.push_back(name);
    pos += 512 + (size + 511) / 512 * 512;
  }
  EXPECT_GT(names.size(), 50u);
  EXPECT_GE(npyMembers, 2 * 25) << "one .npy per instance label (2 frames, all views labelled)";
  // GNU tar lists the same members.
  FILE* p = popen(("tar -tf " + (root_ / "webdataset/prolit-000000.tar").string()).c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::vector<std::string> listed;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) listed.emplace_back(std::string(buf, std::strlen(buf) - 1));
  EXPECT_EQ(pclose(p), 0);
  EXPECT_EQ(listed, names);
}

TEST_F(Export, PreviewShowsEveryFrameWithItsEpipolarPlaneImage) {
  writeDatasetPreview((root_ / "ds").string(), (root_ / "preview").string(), 24, 6);
  const std::string index = slurp(root_ / "preview/index.html");
  int w, h;
  const auto sheet = image<uint8_t>(root_ / "preview/sheet_000.png", OIIO::TypeDesc::UINT8, w, h);
  EXPECT_EQ(w, 2 * 48 + 1);  // two frames side by side, 1 px gap
  EXPECT_EQ(h, 48);
  // One sheet per environment the frames drew, in order of first appearance, holding its frames.
  std::vector<std::string> envs;
  std::map<std::string, int> framesOf;
  for (int64_t k = 0; k < 2; ++k) {
    const std::string env = json::parse(slurp(frameDir(k) / "frame.json"))["sample"]["environment"]["name"];
    if (std::find(envs.begin(), envs.end(), env) == envs.end()) envs.push_back(env);
    ++framesOf[env];
  }
  for (size_t e = 0; e < envs.size(); ++e) {
    int ew, eh;
    (void)image<uint8_t>(root_ / "preview" / fmt::format("env_{}_000.png", e), OIIO::TypeDesc::UINT8, ew, eh);
    EXPECT_EQ(ew, framesOf[envs[e]] * 48 + framesOf[envs[e]] - 1) << envs[e];
    EXPECT_NE(index.find(fmt::format("env_{}_000.png", e)), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(root_ / "preview" / fmt::format("env_{}_000.png", envs.size())));
  EXPECT_NE(index.find("Appearance and grain"), std::string::npos);
  for (int64_t k = 0; k < 2; ++k) {
    EXPECT_NE(index.find(fmt::format("epi/{:06d}.png", k)), std::string::npos);
    int ew, eh, vw, vh;
    const auto epi = image<uint8_t>(root_ / "preview/epi" / fmt::format("{:06d}.png", k), OIIO::TypeDesc::UINT8, ew, eh);
    ASSERT_EQ(eh, 5 * 8);
    for (int c = 0; c < 5; ++c) {
      const auto view = image<uint8_t>(frameDir(k) / fmt::format("view_r2_c{}.png", c), OIIO::TypeDesc::UINT8, vw, vh);
      for (int x = 0; x < vw * 3; ++x) ASSERT_EQ(epi[size_t(c * 8) * ew * 3 + x], view[size_t(vh / 2) * vw * 3 + x]) << "frame " << k << " view col " << c;
    }
  }
}

TEST_F(Export, PreviewDistributionCountsEveryLabelledCentreOnce) {
  writeDatasetPreview((root_ / "ds").string(), (root_ / "preview").string(), 24, 6);
  const json d = json::parse(slurp(root_ / "preview/distribution.json"));
  // The truth, straight from the frames' own frame.json: centre-view 2D centres of labelled objects.
  int64_t instances = 0, quadrant[4] = {0, 0, 0, 0};
  std::vector<int64_t> heat(16 * 16, 0);
  for (int64_t k = 0; k < 2; ++k) {
    const json f = json::parse(slurp(frameDir(k) / "frame.json"));
    const int c = f["rig"]["centre_view"], w = f["rig"]["width"], h = f["rig"]["height"];
    for (const json& o : f["objects"]) {
      if (o["class_id"].get<int>() == 0) continue;
      ++instances;
      const json& uv = o["centre_2d_per_view"][size_t(c)];
      if (uv.is_null()) continue;
      const double u = uv[0], v = uv[1];
      ++quadrant[(u > 0.5 * (w - 1) ? 1 : 0) + (v > 0.5 * (h - 1) ? 2 : 0)];
      ++heat[size_t(std::clamp(int((v + 0.5) / h * 16), 0, 15)) * 16 + size_t(std::clamp(int((u + 0.5) / w * 16), 0, 15))];
    }
  }
  EXPECT_EQ(d["instances"].get<int64_t>(), instances);
  EXPECT_EQ(d["centre_heatmap"]["counts_row_major"].get<std::vector<int64_t>>(), heat);
  const double n = double(std::max<int64_t>(1, quadrant[0] + quadrant[1] + quadrant[2] + quadrant[3]));
  EXPECT_DOUBLE_EQ(d["centre_quadrant_fraction"]["bottom_right"].get<double>(), quadrant[3] / n);
  EXPECT_EQ(d["visible_pixels"]["count"].get<int64_t>(), instances);
  EXPECT_EQ(d["grain"]["glass"]["count"].get<int64_t>() + d["grain"]["background"]["count"].get<int64_t>() > 0, true);
  EXPECT_TRUE(fs::is_regular_file(root_ / "preview/distribution.png"));
}

// The grain statistic against an image whose Laplacian is known: a +-a checker on glass has
// |4 v - neighbours| = 8 a at every pixel, a flat background 0, a linear ramp 0; pixels next to a
// silhouette edge and boundary pixels are not counted.
TEST(Preview, GrainIsTheMeanAbsoluteLaplacianOfInteriorPixels) {
  const int w = 40, h = 30;
  std::vector<uint8_t> rgb(size_t(w) * h * 3), seg(size_t(w) * h, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool glass = x >= 10 && x < 30 && y >= 5 && y < 25;
      seg[size_t(y) * w + x] = glass ? 1 : (x == 9 ? 2 : 0);
      const int v = glass ? ((x + y) % 2 ? 110 : 90) : 20 + x;  // checker of a = 10; a ramp outside
      for (int c = 0; c < 3; ++c) rgb[(size_t(y) * w + x) * 3 + c] = uint8_t(v);
    }
  const auto [glass, background] = grainOfGlassAndBackground(rgb, seg, w, h);
  EXPECT_NEAR(glass, 80.0, 1e-3);
  EXPECT_NEAR(background, 0.0, 1e-3);
  std::fill(seg.begin(), seg.end(), uint8_t(0));
  EXPECT_TRUE(std::isnan(grainOfGlassAndBackground(rgb, seg, w, h).first));
}

TEST_F(Export, IncompleteDatasetsAndExistingOutputsAreRefused) {
  EXPECT_THROW(exportDataset((root_ / "ds").string(), "bop", (root_ / "bop").string()), Error);  // exists
  EXPECT_THROW(exportDataset((root_ / "ds").string(), "obj", (root_ / "x").string()), Error);
  fs::create_directories(root_ / "broken");
  fs::copy_file(root_ / "ds/dataset.json", root_ / "broken/dataset.json");
  EXPECT_THROW(exportDataset((root_ / "broken").string(), "coco", (root_ / "y").string()), Error);  // no manifest
  EXPECT_FALSE(fs::exists(root_ / "y"));
}

}  // namespace
}  // namespace prolit

namespace prolit {
namespace {

// A 4 x 4 rig with a 5 cm baseline (no view at the rig origin, which is half a baseline = 2-3 px
// away from the nearest view: poses are relative to the rig frame) and a user class
// given in centimetres with scale 0.01: BOP models come out in mm at the scaled size and every
// pose still reprojects its model onto its mask in every view.
TEST(ExportEdgeCases, ThreeObjectFramesInEveryEnvironmentValidateAndExport) {
  // The generator and the validator agree on multi-object frames with distractors in every
  // environment (occlusions between objects, hidden centres, background instance ids), and every
  // exporter takes the result.
  const testing::TempDir scratch("export_three");
  const fs::path& dir = scratch.path();
  for (const std::string env : {"room", "temple", "forest"}) {
    const fs::path scenario = dir / (env + ".json");
    std::ofstream(scenario) << R"({"prolit_scenario": 1,
      "rig": {"rows": 3, "cols": 3, "width": 40, "height": 40, "baseline": 0.001, "hfov_deg": 40},
      "render": {"spp": 1, "split_depth": 1},
      "sequence": {"frames": 2},
      "objects": {"classes": ["wine_cup", "tall_cup", "glass_jar", "champagne_flute", "bottle"], "count": [3, 3]},
      "distractors": {"count": [1, 3]},
      "environments": [")" << env << R"("],
      "camera": {"distance_m": [0.7, 1.4], "margin_px": 1}})";
    GenerateOptions o;
    o.scenarioPath = scenario.string();
    o.out = (dir / ("ds_" + env)).string();
    o.frames = 4;
    o.seed = 8;
    generateDataset(o);
    const std::vector<ValidationProblem> problems = validateDataset(o.out);
    for (const ValidationProblem& p : problems) ADD_FAILURE() << env << " frame " << p.frame << ": " << p.what;
    for (int64_t k = 0; k < o.frames; ++k) {
      const json fj = json::parse(slurp(fs::path(o.out) / "frames" / io::frameFolderName(k) / "frame.json"));
      EXPECT_EQ(fj["objects"].size(), 3u) << env << " frame " << k;
      EXPECT_GT(fj["instances"].size(), fj["objects"].size()) << "background geometry has listed ids too";
    }
    for (const std::string& f : exportFormats()) EXPECT_NO_THROW(exportDataset(o.out, f, (dir / (env + "_" + f)).string())) << env << " " << f;
  }
  // An id in the instance image that frame.json does not list is a problem validate names.
  const fs::path frame0 = dir / "ds_room" / "frames" / io::frameFolderName(0) / "frame.json";
  json fj = json::parse(slurp(frame0));
  json kept = json::array();
  for (const json& e : fj["instances"])
    if (e["labelled"].get<bool>()) kept.push_back(e);
  fj["instances"] = kept;
  std::ofstream(frame0) << fj.dump(1);
  bool named = false;
  for (const ValidationProblem& p : validateDataset((dir / "ds_room").string())) named |= p.what.find("is not listed in frame.json's instances") != std::string::npos;
  EXPECT_TRUE(named) << "validate names an unlisted instance id";
}

TEST(ExportEdgeCases, EvenRigAndScaledUserMeshReprojectInBop) {
  const testing::TempDir scratch("export_even");
  const fs::path& dir = scratch.path();
  MeshData box = makeBox(Vec3f(6.0f, 10.0f, 6.0f));  // centimetres
  for (Vec3f& p : box.positions) p.y() += 5.0f;
  writePly((dir / "carton_cm.ply").string(), box);
  {
    std::ofstream(dir / "even.json") << R"({"prolit_scenario": 1,
      "rig": {"rows": 4, "cols": 4, "width": 40, "height": 40, "baseline": 0.05},
      "render": {"spp": 1, "split_depth": 1},
      "sequence": {"frames": 1},
      "objects": {"classes": [{"name": "carton", "mesh": "carton_cm.ply", "class_id": 9, "scale": 0.01}, "glass_jar"], "count": [2, 2]},
      "environments": ["room"],
      "motion": {"modes": {"falling": 1}}})";
  }
  GenerateOptions o;
  o.scenarioPath = (dir / "even.json").string();
  o.out = (dir / "ds").string();
  o.frames = 1;
  o.seed = 2;
  o.labelsAllViews = true;
  generateDataset(o);
  EXPECT_TRUE(validateDataset(o.out).empty());
  exportDataset(o.out, "bop", (dir / "bop").string());
  const json models = json::parse(slurp(dir / "bop/models/models_info.json"));
  EXPECT_NEAR(models["9"]["size_y"].get<double>(), 100.0, 0.5);  // 10 cm box, scale applied, in mm
  const json gt = json::parse(slurp(dir / "bop/train_pbr/000000/scene_gt.json"));
  const json cam = json::parse(slurp(dir / "bop/train_pbr/000000/scene_camera.json"));
  ASSERT_EQ(gt.size(), 16u);
  for (auto it = gt.begin(); it != gt.end(); ++it) {
    Mat3d K;
    for (int i = 0; i < 9; ++i) K(i / 3, i % 3) = cam[it.key()]["cam_K"][i];
    for (size_t g = 0; g < it->size(); ++g) {
      const json& e = (*it)[g];
      const MeshData model = loadMeshFile((dir / "bop/models" / fmt::format("obj_{:06d}.ply", e["obj_id"].get<int>())).string());
      Mat3d R;
      for (int i = 0; i < 9; ++i) R(i / 3, i % 3) = e["cam_R_m2c"][i];
      const Vec3d t(e["cam_t_m2c"][0], e["cam_t_m2c"][1], e["cam_t_m2c"][2]);
      int w, h;
      const auto mask = image<uint8_t>(dir / "bop/train_pbr/000000/mask" / fmt::format("{:06d}_{:06d}.png", std::stoi(it.key()), g), OIIO::TypeDesc::UINT8, w, h);
      const auto visib = image<uint8_t>(dir / "bop/train_pbr/000000/mask_visib" / fmt::format("{:06d}_{:06d}.png", std::stoi(it.key()), g), OIIO::TypeDesc::UINT8, w, h);
      int inside = 0, inImage = 0;  // two objects on a 40 px view need not both be framed: count what projects into it
      double u0 = 1e30, v0 = 1e30, u1 = -1e30, v1 = -1e30;
      for (const Vec3f& p : model.positions) {
        const Vec3d q = K * (R * p.cast<double>() + t);
        u0 = std::min(u0, q.x() / q.z());
        u1 = std::max(u1, q.x() / q.z());
        v0 = std::min(v0, q.y() / q.z());
        v1 = std::max(v1, q.y() / q.z());
        const int x = int(std::lround(q.x() / q.z())), y = int(std::lround(q.y() / q.z()));
        if (x < 0 || y < 0 || x >= w || y >= h) continue;
        ++inImage;
        bool hit = false;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            hit |= x + dx >= 0 && y + dy >= 0 && x + dx < w && y + dy < h && mask[size_t(y + dy) * w + x + dx];
        inside += hit;
      }
      if (inImage > 0) {
        EXPECT_GT(double(inside) / inImage, 0.99) << "image " << it.key() << " object " << g << " obj_id " << e["obj_id"];
      }
      // Independent of the exporter's own masks: the renderer's instance pixels (mask_visib) lie
      // inside the box spanned by the model projected with the exported pose and K.
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          if (visib[size_t(y) * w + x]) {
            EXPECT_TRUE(x >= u0 - 1 && x <= u1 + 1 && y >= v0 - 1 && y <= v1 + 1) << "image " << it.key() << " pixel " << x << "," << y;
          }
    }
  }
}

}  // namespace
}  // namespace prolit
