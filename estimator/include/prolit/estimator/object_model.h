#pragma once
// The object models the estimator fits and scores: per class the mesh whose silhouette the particle
// filter rasterises (coarse, for speed), the points ADD-S is computed over (all vertices of the
// full-resolution labelled mesh, as the YCB-Video toolbox uses the model's vertices), the model-frame
// box centre (the 2D-centre point of the labels) and the symmetry axis. Object frame, metres.
#include <prolit/core/math.h>
#include <prolit/scenes/silhouette_raster.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace prolit::lit {

struct ObjectModel {
  std::string name;
  int classId = 0;
  std::vector<Vec3f> rasterVertices;     ///< coarse mesh for silhouettes (built-ins: glassware.h's silhouette solids)
  std::vector<uint32_t> rasterIndices;   ///< 3 per triangle
  std::vector<Vec3f> surfaceVertices;    ///< coarse mesh of the real surfaces (PMCL's points): no silhouette lids
  std::vector<uint32_t> surfaceIndices;  ///< 3 per triangle
  std::vector<Vec3d> points;             ///< ADD-S / ADD model points
  std::vector<uint32_t> pointTriangles;  ///< the full mesh's triangles over `points`, 3 per triangle (VSD's depth renderings)
  Vec3d bboxMin = Vec3d::Zero(), bboxMax = Vec3d::Zero();
  Vec3d centre() const { return 0.5 * (bboxMin + bboxMax); }
  double diameter = 0.0;                 ///< largest distance between two model points (metres)
  /// Smallest and largest diagonal (metres) of the axis-aligned box of the model's orthographic
  /// projection over view directions and rolls about them (projectedDiagonalRange): at depth Z
  /// a whole, unoccluded view of the object has a box diagonal between f * min / Z and f * max / Z.
  double minProjectedDiagonal = 0.0, maxProjectedDiagonal = 0.0;
  bool symmetricAboutY = false;          ///< continuous rotational symmetry about the object's +y axis
  /// The raster mesh is closed: every silhouette pixel is covered by the triangles of either facing,
  /// so the rasteriser draws only one facing (half the work). False for user meshes.
  bool closedRasterMesh = false;
  MeshEdges rasterEdges;                 ///< compileMeshEdges(rasterVertices, rasterIndices) for a closed raster mesh (its outline fill); empty: filled by triangles
  bool closedSurfaceMesh = false;        ///< the same for the surface mesh (outward-facing points need it)
};

/// {min, max} over view directions (a Fibonacci sphere of 512, both senses alike) and rolls (24
/// over a quarter turn, where the box repeats) of the diagonal of the axis-aligned box of the
/// points' orthographic projection. At most 4,096 of the points (evenly strided) are used.
std::pair<double, double> projectedDiagonalRange(const std::vector<Vec3f>& points);

/// The models of a dataset's classes, looked up by class name.
class ModelSet {
 public:
  /// The five built-in glass models (the labelled meshes: bottle with cap).
  static ModelSet builtin();
  /// The classes of a native dataset (DIR/dataset.json): built-in ones and user meshes in DIR/models.
  static ModelSet fromDataset(const std::filesystem::path& datasetDir);

  /// Throws prolit::Error naming the class when it is unknown.
  const ObjectModel& get(const std::string& className) const;
  bool contains(const std::string& className) const { return models_.count(className) > 0; }

 private:
  std::map<std::string, ObjectModel> models_;
};

}  // namespace prolit::lit
