// Long-run behaviour of `prolit generate` (label "slow", a separate executable so the sanitizer
// pass can skip it).
#include <prolit/generator/dataset.h>
#include <prolit/testing/temp_dir.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;

namespace prolit {
namespace {

long residentKiB() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

// Label "slow": 1,000 frames of a tiny scenario. Resident memory levels off once the bounded caches
// (4 sequences) hold their largest environments: from frame 500 to 1,000 it grows by less than
// 8 MiB, from 100 to 1,000 by less than 32 MiB (measured: +11 MiB by frame 700, then flat).
TEST(GenerateLongRun, MemoryStaysFlatOverAThousandFrames) {
  const testing::TempDir scratch("long_run");
  const fs::path out = scratch / "ds";
  GenerateOptions o;
  o.scenarioPath = std::string(PROLIT_TEST_DATA_DIR) + "/tiny.json";
  o.out = out.string();
  o.frames = 1000;
  o.seed = 3;
  long at100 = -1, at500 = -1, at1000 = -1;
  o.progress = [&](int64_t done, int64_t, double) {
    if (done == 100) at100 = residentKiB();
    if (done == 500) at500 = residentKiB();
    if (done == 1000) at1000 = residentKiB();
    if (done % 100 == 0) std::printf("frame %lld: resident %ld KiB\n", static_cast<long long>(done), residentKiB());
  };
  const GenerateReport r = generateDataset(o);
  EXPECT_EQ(r.rendered, 1000);
  ASSERT_GT(at100, 0);
  RecordProperty("rss_kib_at_100", int(at100));
  RecordProperty("rss_kib_at_500", int(at500));
  RecordProperty("rss_kib_at_1000", int(at1000));
  std::printf("resident memory: %ld KiB after 100 frames, %ld KiB after 1000\n", at100, at1000);
  EXPECT_LT(at1000 - at500, 8 * 1024);
  EXPECT_LT(at1000 - at100, 32 * 1024);
}

}  // namespace
}  // namespace prolit
