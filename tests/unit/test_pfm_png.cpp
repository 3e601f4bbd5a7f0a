#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "sw/core/error.hpp"
#include "sw/core/image/pfm.hpp"
#include "sw/core/image/png_io.hpp"

namespace sw::core {
namespace {

const std::string kData = SW_TEST_DATA;

// Statistics of the Middlebury ground truth as stated by its provider in
// meta.json (min 5.5, max 55.0, valid fraction 0.96783), not by our reader.
TEST(Pfm, ReadsMiddleburyGroundTruthAsPublished) {
  const Disparity gt = read_pfm(kData + "/middlebury/cones/gt.pfm");
  ASSERT_EQ(gt.width(), 450);
  ASSERT_EQ(gt.height(), 375);
  float lo = std::numeric_limits<float>::infinity(), hi = 0;
  long valid = 0;
  for (int y = 0; y < gt.height(); ++y)
    for (int x = 0; x < gt.width(); ++x)
      if (std::isfinite(gt.at(x, y))) {
        ++valid;
        lo = std::min(lo, gt.at(x, y));
        hi = std::max(hi, gt.at(x, y));
      }
  EXPECT_FLOAT_EQ(lo, 5.5f);
  EXPECT_FLOAT_EQ(hi, 55.0f);
  EXPECT_NEAR(static_cast<double>(valid) / (450.0 * 375.0), 0.9678281481, 1e-9);
}

// The bytes on disk, checked against the format's definition: header, then
// rows bottom to top, little-endian float32, +inf kept.
TEST(Pfm, WritesMiddleburyLayout) {
  Disparity d(2, 2);
  d.at(0, 0) = 1.0f;
  d.at(1, 0) = 2.0f;
  d.at(0, 1) = std::numeric_limits<float>::infinity();
  d.at(1, 1) = 4.0f;
  const auto path = std::filesystem::temp_directory_path() / "sw_test_layout.pfm";
  write_pfm(path.string(), d);
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const std::string header = "Pf\n2 2\n-1\n";
  ASSERT_EQ(bytes.size(), header.size() + 16);
  EXPECT_EQ(bytes.substr(0, header.size()), header);
  const unsigned char* p = reinterpret_cast<const unsigned char*>(bytes.data() + header.size());
  // first stored row is the bottom one: +inf = 0x7f800000, then 4.0 = 0x40800000
  EXPECT_EQ(p[0], 0x00); EXPECT_EQ(p[3], 0x7f); EXPECT_EQ(p[2], 0x80);
  EXPECT_EQ(p[7], 0x40); EXPECT_EQ(p[6], 0x80);
  EXPECT_EQ(p[11], 0x3f); EXPECT_EQ(p[10], 0x80);  // 1.0 = 0x3f800000
  EXPECT_EQ(p[15], 0x40); EXPECT_EQ(p[14], 0x00);  // 2.0 = 0x40000000
  std::filesystem::remove(path);
}

TEST(Pfm, TruncatedFileIsAFormatError) {
  const auto path = std::filesystem::temp_directory_path() / "sw_test_trunc.pfm";
  { std::ofstream(path, std::ios::binary) << "Pf\n10 10\n-1\n" << std::string(17, '\0'); }
  try {
    (void)read_pfm(path.string());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kFormat);
  }
  std::filesystem::remove(path);
}

// The Middlebury masks: every non-occluded pixel has a ground-truth value.
TEST(Png, ReadsMiddleburyImagesAndMasks) {
  const Gray8 left = read_png_gray(kData + "/middlebury/cones/left.png");
  EXPECT_EQ(left.width(), 450);
  EXPECT_EQ(left.height(), 375);
  const Gray8 mask = read_png_gray(kData + "/middlebury/cones/nonocc.png");  // 1-bit palette PNG
  const Disparity gt = read_pfm(kData + "/middlebury/cones/gt.pfm");
  long evaluated = 0;
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x) {
      const int m = mask.at(x, y);
      ASSERT_TRUE(m == 0 || m == 255) << m;
      if (m == 255) {
        ++evaluated;
        ASSERT_TRUE(std::isfinite(gt.at(x, y)));
      }
    }
  EXPECT_GT(evaluated, 450 * 375 / 2);
}

TEST(Png, MissingAndCorruptFilesGetSpecificErrors) {
  try {
    (void)read_png_gray("/nonexistent/x.png");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kIo);
  }
  // a real PNG cut in half
  std::ifstream in(kData + "/middlebury/venus/left.png", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const auto path = std::filesystem::temp_directory_path() / "sw_test_cut.png";
  { std::ofstream(path, std::ios::binary) << bytes.substr(0, bytes.size() / 2); }
  try {
    (void)read_png_gray(path.string());
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kFormat);
  }
  std::filesystem::remove(path);
}

// The encoders work in memory (the service port sends pictures without a
// file); what they write, the decoder and libpng's file reader take back
// pixel for pixel. The width is odd so that the rows are padded.
TEST(Png, EncodesInMemoryAndDecodesTheSamePixels) {
  std::mt19937 rng(std::random_device{}());
  std::uniform_int_distribution<int> byte(0, 255), side(1, 97);
  Gray8 g(side(rng) | 1, side(rng));
  for (int y = 0; y < g.height(); ++y)
    for (int x = 0; x < g.width(); ++x) g.at(x, y) = static_cast<std::uint8_t>(byte(rng));
  const std::string png = encode_png_gray(g);
  const Gray8 back = decode_png_gray(png);
  ASSERT_EQ(back.width(), g.width());
  ASSERT_EQ(back.height(), g.height());
  for (int y = 0; y < g.height(); ++y)
    for (int x = 0; x < g.width(); ++x) ASSERT_EQ(back.at(x, y), g.at(x, y)) << x << "," << y;

  // RGB comes back as its BT.601 luma
  Plane<std::uint8_t> rgb(3 * g.width(), g.height());
  for (int y = 0; y < g.height(); ++y)
    for (int x = 0; x < 3 * g.width(); ++x) rgb.at(x, y) = static_cast<std::uint8_t>(byte(rng));
  const Gray8 luma = decode_png_gray(encode_png_rgb(rgb, g.width()));
  for (int y = 0; y < g.height(); ++y)
    for (int x = 0; x < g.width(); ++x) {
      const int r = rgb.at(3 * x, y), gr = rgb.at(3 * x + 1, y), b = rgb.at(3 * x + 2, y);
      ASSERT_EQ(luma.at(x, y), (77 * r + 150 * gr + 29 * b + 128) >> 8);
    }

  // every cut of the bytes is a format error, never a crash or a picture
  for (std::size_t n : {std::size_t{0}, std::size_t{7}, std::size_t{8}, png.size() / 2, png.size() - 1}) {
    try {
      (void)decode_png_gray(std::string_view(png).substr(0, n), "cut");
      FAIL() << n << " of " << png.size() << " bytes decoded";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kFormat) << n;
    }
  }
}

}  // namespace
}  // namespace sw::core
