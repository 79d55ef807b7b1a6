#include "export_dataset.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace prolit::exporters {

// HCI 4D light-field benchmark layout, one folder per frame.
namespace {
void writePfm(const fs::path& p, int w, int h, const std::vector<float>& px) {
  std::ofstream f(p, std::ios::binary);
  f << "Pf\n" << w << " " << h << "\n-1\n";
  for (int y = h - 1; y >= 0; --y) f.write(reinterpret_cast<const char*>(&px[size_t(y) * w]), std::streamsize(sizeof(float) * size_t(w)));
  f.close();
  if (!f) fail(p.string(), "write failed (disk full?)");
}

}  // namespace

void writeHci(const ExportDataset& ds, const fs::path& out, const ExportOptions&) {
  const json& rig = ds.identity()["rig"];
  const int rows = rig["rows"], cols = rig["cols"];
  for (int64_t k = 0; k < ds.frames(); ++k) {
    const io::FrameRecord f = ds.frame(k);
      const int width = f.rig.spec().width, height = f.rig.spec().height;
    const fs::path fd = out / fmt::format("{:06d}", k);
    for (int v = 0; v < rows * cols; ++v) linkOrCopy(f.viewImage(v), fd / fmt::format("input_Cam{:03d}.png", v));
    const int centre = f.rig.centreView();
    const double fx = f.rig.spec().fx, baseline = f.rig.spec().baseline, focus = f.rig.spec().focusDistance;
    // HCI: disp = b * f_px * (1/Z - 1/Z_focus), pixels between adjacent views, positive = nearer:
    // the rig's disparityFromDepth; no surface (infinite depth) has the disparity of infinity.
    constexpr double kNoSurface = std::numeric_limits<double>::infinity();
    auto disparity = [&](const std::vector<float>& depth) {
      std::vector<float> disp(depth.size());
      for (size_t i = 0; i < depth.size(); ++i) disp[i] = float(f.rig.disparityFromDepth(std::isfinite(depth[i]) ? double(depth[i]) : kNoSurface));
      return disp;
    };
    // The benchmark's maps are of the first surface, glass included (what the views show of the
    // glass's own shape); the _opaque maps see through glass to the first opaque surface.
    const auto depth = readLabel<float>(f.labelImage(centre, "depth"), width, height);
    const std::vector<float> disp = disparity(depth);
    double dmin = 1e30, dmax = -1e30;
    for (size_t i = 0; i < depth.size(); ++i)
      if (std::isfinite(depth[i])) {
        dmin = std::min(dmin, double(disp[i]));
        dmax = std::max(dmax, double(disp[i]));
      }
    writePfm(fd / "gt_depth_lowres.pfm", width, height, depth);
    writePfm(fd / "gt_disp_lowres.pfm", width, height, disp);
    const auto opaque = readLabel<float>(f.labelImage(centre, "depth_opaque"), width, height);
    writePfm(fd / "gt_depth_opaque_lowres.pfm", width, height, opaque);
    writePfm(fd / "gt_disp_opaque_lowres.pfm", width, height, disparity(opaque));
    linkOrCopy(f.labelImage(centre, "instance"), fd / "objectids_highres.png");
    const double sensorMm = 35.0, maxRes = std::max(width, height);
    const Mat4d world = f.rig.worldFromView(centre);
    // Blender-convention camera (looks down -z, y up) rotation as XYZ Euler angles, in prolit's world.
    const Mat3d blender = world.topLeftCorner<3, 3>() * Vec3d(1, -1, -1).asDiagonal();
    const Vec3d euler = blender.eulerAngles(2, 1, 0);  // z, y, x
    std::ostringstream cfg;
    cfg << "[intrinsics]\n"
        << fmt::format("focal_length_mm = {:.9g}\n", fx * sensorMm / maxRes) << fmt::format("image_resolution_x_px = {}\n", width)
        << fmt::format("image_resolution_y_px = {}\n", height) << fmt::format("sensor_size_mm = {:.9g}\n", sensorMm) << "fstop = 100\n\n"
        << "[extrinsics]\n"
        << fmt::format("num_cams_x = {}\nnum_cams_y = {}\n", cols, rows) << fmt::format("baseline_mm = {:.9g}\n", baseline * 1000.0)
        << fmt::format("focus_distance_m = {:.9g}\n", focus > 0.0 ? focus : 1e12)
        << fmt::format("center_cam_x_m = {:.9g}\ncenter_cam_y_m = {:.9g}\ncenter_cam_z_m = {:.9g}\n", world(0, 3), world(1, 3), world(2, 3))
        << fmt::format("center_cam_rx_rad = {:.9g}\ncenter_cam_ry_rad = {:.9g}\ncenter_cam_rz_rad = {:.9g}\n", euler[2], euler[1], euler[0])
        << fmt::format("offset = {:.9g}\n\n", -f.rig.disparityFromDepth(kNoSurface)) << "[meta]\n"
        << fmt::format("scene = {:06d}\n", k) << "category = prolit\ndate = \nversion = v1\nauthors = prolit\ncontact = \n"
        << fmt::format("cycles_seed = {}\n", f.json.at("seed").get<uint64_t>())  // the frame's render seed (the HCI add-on reads this key)
        << fmt::format("disp_min = {:.9g}\ndisp_max = {:.9g}\nfrustum_disp_min = {:.9g}\nfrustum_disp_max = {:.9g}\n", dmin, dmax, dmin, dmax)
        << "depth_map_scale = 1\n";
    writeText(fd / "parameters.cfg", cfg.str());
  }
}

}  // namespace prolit::exporters
