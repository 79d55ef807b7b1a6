#include "commands.h"

#include <prolit/core/error.h>
#include <prolit/io/files.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/mesh_export.h>

#include <fmt/format.h>

#include <filesystem>

namespace prolit::cli {
namespace {

struct AssetsCommand {
  std::string out;
  int segments = 128;
  int points = 4096;

  void run() {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(out, ec);
    if (ec) fail(out, "cannot create folder: {}", ec.message());
    MaterialDesc glass;
    glass.name = "glass";
    glass.type = MaterialType::Dielectric;
    nlohmann::json info = glasswareModelsInfo();
    uint64_t seed = 1;
    for (const GlasswareInfo& g : glasswareCatalogue()) {
      const MeshData mesh = makeGlassware(g.name, segments);
      const std::string base = (fs::path(out) / g.name).string();
      writePly(base + ".ply", mesh);
      writeGlb(base + ".glb", mesh, glass, g.wall);
      writePointCloudPly(base + "_points.ply", samplePointCloud(mesh, points, seed++));
      info[g.name]["files"] = {{"mesh_ply", g.name + ".ply"}, {"mesh_glb", g.name + ".glb"}, {"points_ply", g.name + "_points.ply"}};
      info[g.name]["triangles"] = mesh.triangleCount();
      fmt::print("{}: {} triangles, {:.2f} x {:.2f} cm, diameter {:.2f} cm\n", g.name, mesh.triangleCount(), 100 * g.width,
                 100 * g.height, 100 * info[g.name]["diameter_m"].get<double>());
    }
    MaterialDesc cap;
    cap.name = "cap";
    cap.type = MaterialType::Conductor;
    cap.roughness = 0.35f;
    const MeshData capMesh = makeBottleCap(segments);
    writePly((fs::path(out) / "bottle_cap.ply").string(), capMesh);
    writeGlb((fs::path(out) / "bottle_cap.glb").string(), capMesh, cap, 0.0f);
    info["bottle"]["files"]["cap_ply"] = "bottle_cap.ply";
    const fs::path infoPath = fs::path(out) / "models_info.json";
    io::writeFileAtomic(infoPath, info.dump(2) + "\n");  // checks the write and the close
    fmt::print("models, point clouds and models_info.json (metres): {}\n", fs::absolute(out).lexically_normal().string());
  }
};

}  // namespace

void registerAssets(CLI::App& app) {
  auto cmd = std::make_shared<AssetsCommand>();
  CLI::App* sub = app.add_subcommand("assets", "Write the five ProLIT glass models (PLY, GLB), point clouds and models_info.json.");
  sub->add_option("--out", cmd->out, "output folder")->required();
  sub->add_option("--segments", cmd->segments, "segments around the axis (even)")->check(CLI::Range(8, 4096))->capture_default_str();
  sub->add_option("--points", cmd->points, "points per model point cloud")->check(CLI::Range(1, 10000000))->capture_default_str();
  sub->callback([cmd] { cmd->run(); });
}

}  // namespace prolit::cli
