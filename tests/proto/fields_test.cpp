// proto::model_name: whatever a file is called, the name it gives a stream is one that
// read_name accepts (printable ASCII, no path separator, at most kMaxModelName bytes).
#include "proto/fields.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace meshcast::proto {
namespace {

Error read_back(const std::string& name) {
  std::vector<std::uint8_t> bytes;
  ByteWriter w(bytes);
  write_name(w, name);
  ByteReader r(bytes);
  std::string read;
  return read_name(r, read);
}

TEST(ModelName, KeepsPrintableAsciiAndReplacesTheRest) {
  EXPECT_EQ(model_name("fandisk"), "fandisk");
  EXPECT_EQ(model_name("mech-holes shark (v2)"), "mech-holes shark (v2)");
  // One '_' per character: "ü" is two bytes in UTF-8, "€" three.
  EXPECT_EQ(model_name("B\xC3\xBCste \xE2\x82\xAC"), "B_ste _");
  EXPECT_EQ(model_name("a/b\\c\td\x7F"), "a_b_c_d_");
  // A byte that is not UTF-8 (Latin-1 "ü") is one character too.
  EXPECT_EQ(model_name("B\xFCste"), "B_ste");
  EXPECT_EQ(model_name(std::string(100, 'x')), std::string(kMaxModelName, 'x'));
  EXPECT_EQ(model_name(""), "");
}

TEST(ModelName, EveryNameItGivesReadsBack) {
  std::string all;
  for (int c = 1; c < 256; ++c) all.push_back(static_cast<char>(c));
  for (std::size_t at = 0; at < all.size(); at += 7) {
    const std::string name = model_name(all.substr(at, 40));
    EXPECT_EQ(read_back(name), Error::none) << at;
  }
  EXPECT_EQ(read_back("B\xC3\xBCste"), Error::bad_name);  // what a raw stem gave before
}

}  // namespace
}  // namespace meshcast::proto
