#pragma once
// BOP's Visible Surface Discrepancy (Hodan et al., ECCVW 2016 and BOP 2018/2019; bop_toolkit
// pose_error.vsd with visib_mode "bop19" and the step cost): how much of the object's visible
// surface the estimated pose puts in a different place, judged on depth renderings of the model in
// both poses against the test depth image. Unlike MSSD and MSPD it needs no symmetry list: poses
// that look the same score the same.
// Units: metres (depth = camera z, OpenCV frame); pixel (u, v) is the ray through its centre, at
// integer coordinates as in K. Thread safety: pure functions.
#include <prolit/core/math.h>

#include <cstdint>
#include <vector>

namespace prolit::lit {

/// Depth image (width x height, row-major; 0 where the model is not seen) of the triangle mesh
/// (`vertices`, 3 `indices` per triangle; object frame, metres) posed by cameraFromObject, seen
/// through K: at each pixel centre the camera z of the nearest triangle it hits, either facing, as
/// bop_toolkit's renderer draws a model (the exact ray-plane depth, not an interpolated one).
/// Triangles with a vertex at z <= 1 mm are left out (in front of any near plane a BOP renderer uses).
std::vector<float> renderModelDepth(const std::vector<Vec3d>& vertices, const std::vector<uint32_t>& indices, const Mat4d& cameraFromObject,
                                    const Mat3d& K, int width, int height);

/// VSD for each tau: depthEst and depthGt are the model's renderings (renderModelDepth) in the
/// estimated and the true pose, depthTest the scene's depth (0: no measurement, counted visible as
/// in bop19), all in metres on the same width x height grid of K. Distances are along each pixel's
/// ray (bop_toolkit depth_im_to_dist_im_fast); delta is the visibility tolerance (bop19: 15 mm);
/// with diameter > 0 the distances are divided by it (BOP's normalised VSD, taus 0.05 .. 0.5).
/// Each error is (pixels of the union of the two visible masks that are not in their intersection,
/// plus intersection pixels whose distances differ by >= tau) / union pixels; 1 for an empty union.
std::vector<double> vsdErrors(const std::vector<float>& depthEst, const std::vector<float>& depthGt, const std::vector<float>& depthTest,
                              int width, int height, const Mat3d& K, double delta, const std::vector<double>& taus, double diameter);

}  // namespace prolit::lit
