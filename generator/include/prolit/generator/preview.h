#pragma once
// prolit preview: the static visual index of a dataset, for a person to check it at a glance.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace prolit {

/// Writes a dataset's visual index into `out`: contact sheets of the annotated centre views
/// (sheet_NNN.png, `perSheet` frames each), per frame an epipolar-plane image of the centre row
/// (the parallax of the 5 views at the image's middle row, each view's row repeated 8 times), and
/// index.html linking them with the frame's environment, motion and objects; the same sheets per
/// environment (env_<k>_NNN.png, environments numbered in order of first appearance); the label
/// distribution, grain and appearance statistics (distribution.json, .png and a table). Static files only.
/// The grain statistic of distribution.json: (glass, background) mean absolute Laplacian of an
/// 8-bit RGB image's luma over interior pixels of segmentation class 1 and 0 (labels/*_segmentation.png);
/// NaN for a class without interior pixels.
std::pair<double, double> grainOfGlassAndBackground(const std::vector<uint8_t>& rgb, const std::vector<uint8_t>& seg, int width, int height);

void writeDatasetPreview(const std::string& datasetDir, const std::string& out, int perSheet = 24, int columns = 6);

}  // namespace prolit
