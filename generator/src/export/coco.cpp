#include "export_dataset.h"

#include <fmt/format.h>

namespace prolit::exporters {

// COCO instance segmentation: uncompressed RLE, column-major, counts start with a zero run.
namespace {
// COCO's box (pycocotools' toBbox: the pixel extent, width = x1 - x0 + 1).
json cocoBox(const PixelBox& b) { return b.count ? json{b.x0, b.y0, b.x1 - b.x0 + 1, b.y1 - b.y0 + 1} : json{-1, -1, -1, -1}; }

json rleColumnMajor(const std::vector<uint16_t>& inst, int w, int h, int id, PixelBox& box) {
  json counts = json::array();
  bool current = false;
  long run = 0;
  for (int x = 0; x < w; ++x)
    for (int y = 0; y < h; ++y) {
      const bool on = inst[size_t(y) * w + x] == id;
      if (on) box.add(x, y);
      if (on != current) {
        counts.push_back(run);
        run = 0;
        current = on;
      }
      ++run;
    }
  counts.push_back(run);
  return {{"size", {h, w}}, {"counts", counts}};
}

}  // namespace

void writeCoco(const ExportDataset& ds, const fs::path& out, const ExportOptions&) {
  json images = json::array(), annotations = json::array(), categories = json::array();
  for (const json& c : ds.identity()["classes"]) categories.push_back({{"id", c["class_id"]}, {"name", c["name"]}, {"supercategory", "glass"}});
  int imageId = 0, annId = 0;
  for (int64_t k = 0; k < ds.frames(); ++k) {
    const io::FrameRecord f = ds.frame(k);
      const int width = f.rig.spec().width, height = f.rig.spec().height;
    for (int v = 0; v < ds.views(); ++v) {
      if (!f.hasLabels(v)) continue;
      ++imageId;
      const std::string file = fmt::format("images/{:06d}_{}.png", k, f.rig.viewName(v));
      linkOrCopy(f.viewImage(v), out / file);
      images.push_back({{"id", imageId}, {"width", width}, {"height", height}, {"file_name", file}, {"frame", k}, {"view", v}});
      const auto inst = readLabel<uint16_t>(f.labelImage(v, "instance"), width, height);
      for (const io::FrameObject& o : f.objects) {
        PixelBox box;
        json seg = rleColumnMajor(inst, width, height, o.instanceId, box);
        if (box.count == 0) continue;
        annotations.push_back({{"id", ++annId}, {"image_id", imageId}, {"category_id", o.classId}, {"segmentation", seg}, {"area", box.count},
                               {"bbox", cocoBox(box)}, {"iscrowd", 0}, {"instance_id", o.instanceId}});
      }
    }
  }
  writeText(out / "annotations.json",
            json({{"info", {{"description", "prolit dataset export"}, {"version", "1"}}}, {"licenses", json::array()}, {"images", images},
                  {"annotations", annotations}, {"categories", categories}})
                    .dump(1) + "\n");
}

}  // namespace prolit::exporters
