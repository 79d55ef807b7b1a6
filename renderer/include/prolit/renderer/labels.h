#pragma once
// Segmentation rule (docs/output-format.md): a pixel is "transparent" (1) when its pixel-centre
// ray first hits a dielectric object, "background" (0) otherwise (including opaque objects).
// A transparent pixel is "boundary" (2) when some pixel q with Euclidean distance
// |p - q| <= boundaryWidth (pixel centres, q inside the image) has a different instance id,
// i.e. it lies within boundaryWidth px inside its object's silhouette contour. The image border
// is not a contour. boundaryWidth 0 disables the boundary class.
#include <cstdint>
#include <vector>

namespace prolit {

std::vector<uint8_t> segmentationFromIds(const std::vector<uint16_t>& instanceId, const std::vector<uint8_t>& isDielectric,
                                         int width, int height, int boundaryWidth);

}  // namespace prolit
