#include "sw/core/image/png_io.hpp"

#include <png.h>

#include <cstdio>
#include <memory>
#include <vector>

#include "sw/core/image/error.hpp"

namespace sw::core {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

// libpng reports errors through longjmp; we turn them into an exception
// only after the jump, outside libpng's frames.
[[noreturn]] void png_fail(const std::string& path, const char* what) {
  throw Error(ErrorCode::kFormat, path + ": " + what);
}

}  // namespace

Gray8 read_png_gray(const std::string& path) {
  File f(std::fopen(path.c_str(), "rb"));
  if (!f) throw Error(ErrorCode::kIo, "cannot open " + path);
  png_byte sig[8];
  if (std::fread(sig, 1, 8, f.get()) != 8 || png_sig_cmp(sig, 0, 8) != 0) png_fail(path, "not a PNG file");

  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw Error(ErrorCode::kIo, "libpng: out of memory");
  }
  Gray8 img;
  std::vector<png_byte> rowbuf;
  volatile bool ok = false;  // volatile: set between setjmp and a possible longjmp
  if (setjmp(png_jmpbuf(png)) == 0) {
    png_init_io(png, f.get());
    png_set_sig_bytes(png, 8);
    png_read_info(png, info);
    const auto w = static_cast<int>(png_get_image_width(png, info));
    const auto h = static_cast<int>(png_get_image_height(png, info));
    const int depth = png_get_bit_depth(png, info);
    const int type = png_get_color_type(png, info);
    if (type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
    if (type == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
    if (depth == 16) png_set_strip_16(png);
    png_set_strip_alpha(png);
    png_read_update_info(png, info);
    const int channels = png_get_channels(png, info);
    img.reset(w, h);
    rowbuf.resize(png_get_rowbytes(png, info));
    for (int y = 0; y < h; ++y) {
      png_read_row(png, rowbuf.data(), nullptr);
      std::uint8_t* dst = img.row(y);
      if (channels == 1) {
        for (int x = 0; x < w; ++x) dst[x] = rowbuf[static_cast<std::size_t>(x)];
      } else {
        for (int x = 0; x < w; ++x) {
          const png_byte* p = &rowbuf[static_cast<std::size_t>(x) * static_cast<std::size_t>(channels)];
          dst[x] = static_cast<std::uint8_t>((77 * p[0] + 150 * p[1] + 29 * p[2] + 128) >> 8);
        }
      }
    }
    ok = true;
  }
  png_destroy_read_struct(&png, &info, nullptr);
  if (!ok) png_fail(path, "corrupt or truncated PNG data");
  return img;
}

namespace {
void write_png(const std::string& path, const std::uint8_t* data, std::size_t stride, int w, int h, int type) {
  File f(std::fopen(path.c_str(), "wb"));
  if (!f) throw Error(ErrorCode::kIo, "cannot open " + path + " for writing");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    throw Error(ErrorCode::kIo, "libpng: out of memory");
  }
  volatile bool ok = false;  // volatile: set between setjmp and a possible longjmp
  if (setjmp(png_jmpbuf(png)) == 0) {
    png_init_io(png, f.get());
    png_set_IHDR(png, info, static_cast<png_uint_32>(w), static_cast<png_uint_32>(h), 8, type,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < h; ++y) png_write_row(png, data + static_cast<std::size_t>(y) * stride);
    png_write_end(png, nullptr);
    ok = true;
  }
  png_destroy_write_struct(&png, &info);
  if (!ok) throw Error(ErrorCode::kIo, "writing " + path + " failed");
}
}  // namespace

void write_png_gray(const std::string& path, const Gray8& img) {
  write_png(path, img.row(0), img.stride(), img.width(), img.height(), PNG_COLOR_TYPE_GRAY);
}

void write_png_rgb(const std::string& path, const Plane<std::uint8_t>& rgb, int width) {
  write_png(path, rgb.row(0), rgb.stride(), width, rgb.height(), PNG_COLOR_TYPE_RGB);
}

}  // namespace sw::core
