// SHA-256 against the FIPS 180-4 / NIST CAVP example digests and coreutils' sha256sum.
#include <prolit/core/sha256.h>
#include <prolit/testing/temp_dir.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace prolit {
namespace {

std::string digest(const std::string& s) {
  Sha256 h;
  h.update(s);
  return h.hexDigest();
}

TEST(Sha256, MatchesTheFipsExamples) {
  EXPECT_EQ(digest(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(digest("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(digest("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(digest(std::string(1000000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, IncrementalUpdatesEqualOneShot) {
  const std::string text(1000, 'x');
  Sha256 h;
  for (size_t i = 0; i < text.size(); i += 7) h.update(text.substr(i, 7));
  EXPECT_EQ(h.hexDigest(), digest(text));
}

TEST(Sha256, ASecondDigestIsTheFirst) {
  Sha256 h;
  h.update("abc");
  const std::string first = h.hexDigest();
  EXPECT_EQ(first, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(h.hexDigest(), first);
}

TEST(Sha256, FileDigestEqualsSha256sum) {
  const testing::TempDir scratch("sha256");
  const auto path = scratch / "bytes.bin";
  {
    std::ofstream out(path, std::ios::binary);
    for (int i = 0; i < 200000; ++i) out.put(char(i * 31 % 251));
  }
  const std::string ours = sha256File(path.string());
  FILE* p = popen(("sha256sum " + path.string()).c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buf[65] = {};
  ASSERT_EQ(fread(buf, 1, 64, p), 64u);
  pclose(p);
  EXPECT_EQ(ours, std::string(buf));
}

}  // namespace
}  // namespace prolit
