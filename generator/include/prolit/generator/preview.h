#pragma once
// prolit preview: the static visual index of a dataset, for a person to check it at a glance.
#include <string>

namespace prolit {

/// Writes a dataset's visual index into `out`: contact sheets of the annotated centre views
/// (sheet_NNN.png, `perSheet` frames each), per frame an epipolar-plane image of the centre row
/// (the parallax of the 5 views at the image's middle row, each view's row repeated 8 times), and
/// index.html linking them with the frame's environment, motion and objects. Static files only.
void writeDatasetPreview(const std::string& datasetDir, const std::string& out, int perSheet = 24, int columns = 6);

}  // namespace prolit
