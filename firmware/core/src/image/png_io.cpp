#include "sw/core/image/png_io.hpp"

#include <png.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include "sw/core/error.hpp"

namespace sw::core {
namespace {

// libpng reports errors through longjmp; every function here turns them into
// an exception only after the jump, outside libpng's frames.

struct Reader {
  std::string_view bytes;
  std::size_t at = 0;
};

void read_bytes(png_structp png, png_bytep out, png_size_t n) {
  auto* r = static_cast<Reader*>(png_get_io_ptr(png));
  if (r->bytes.size() - r->at < n) png_error(png, "truncated");
  std::memcpy(out, r->bytes.data() + r->at, n);
  r->at += n;
}

void append_bytes(png_structp png, png_bytep data, png_size_t n) {
  static_cast<std::string*>(png_get_io_ptr(png))->append(reinterpret_cast<const char*>(data), n);
}

void no_flush(png_structp) {}

// Sets up the conversions to 8 bits without alpha and returns the channels.
int expand_to_8_bits(png_structp png, png_infop info) {
  const int depth = png_get_bit_depth(png, info);
  const int type = png_get_color_type(png, info);
  if (type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (type == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (depth == 16) png_set_strip_16(png);
  png_set_strip_alpha(png);
  png_read_update_info(png, info);
  return png_get_channels(png, info);
}

void row_to_luma(const std::vector<png_byte>& row, int channels, std::uint8_t* dst, int w) {
  for (int x = 0; x < w; ++x) {
    const png_byte* p = &row[static_cast<std::size_t>(x) * static_cast<std::size_t>(channels)];
    dst[x] = channels == 1 ? p[0] : static_cast<std::uint8_t>((77 * p[0] + 150 * p[1] + 29 * p[2] + 128) >> 8);
  }
}

std::string encode(const std::uint8_t* data, std::size_t stride, int w, int h, int type) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    throw Error(ErrorCode::kIo, "libpng: out of memory");
  }
  std::string out;
  volatile bool ok = false;  // volatile: set between setjmp and a possible longjmp
  if (setjmp(png_jmpbuf(png)) == 0) {
    png_set_write_fn(png, &out, append_bytes, no_flush);
    png_set_IHDR(png, info, static_cast<png_uint_32>(w), static_cast<png_uint_32>(h), 8, type,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < h; ++y) png_write_row(png, data + static_cast<std::size_t>(y) * stride);
    png_write_end(png, nullptr);
    ok = true;
  }
  png_destroy_write_struct(&png, &info);
  if (!ok) throw Error(ErrorCode::kInvalidArgument, "libpng refused a " + std::to_string(w) + "x" + std::to_string(h) + " image");
  return out;
}

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throw Error(ErrorCode::kIo, "cannot open " + path + " for writing");
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  f.close();
  if (!f) throw Error(ErrorCode::kIo, "writing " + path + " failed");
}

}  // namespace

Gray8 decode_png_gray(std::string_view bytes, const std::string& name) {
  constexpr std::size_t kSignature = 8;
  if (bytes.size() < kSignature ||
      png_sig_cmp(reinterpret_cast<png_const_bytep>(bytes.data()), 0, kSignature) != 0)
    throw Error(ErrorCode::kFormat, name + ": not a PNG file");
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw Error(ErrorCode::kIo, "libpng: out of memory");
  }
  Reader reader{bytes, 0};
  Gray8 img;
  std::vector<png_byte> row;
  volatile bool ok = false;  // volatile: set between setjmp and a possible longjmp
  if (setjmp(png_jmpbuf(png)) == 0) {
    png_set_read_fn(png, &reader, read_bytes);
    png_read_info(png, info);
    const auto w = static_cast<int>(png_get_image_width(png, info));
    const auto h = static_cast<int>(png_get_image_height(png, info));
    const int channels = expand_to_8_bits(png, info);
    img.reset(w, h);
    row.resize(png_get_rowbytes(png, info));
    for (int y = 0; y < h; ++y) {
      png_read_row(png, row.data(), nullptr);
      row_to_luma(row, channels, img.row(y), w);
    }
    png_read_end(png, nullptr);  // a file cut after its last row is still cut
    ok = true;
  }
  png_destroy_read_struct(&png, &info, nullptr);
  if (!ok) throw Error(ErrorCode::kFormat, name + ": corrupt or truncated PNG data");
  return img;
}

std::string encode_png_gray(const Gray8& img) {
  return encode(img.row(0), img.stride(), img.width(), img.height(), PNG_COLOR_TYPE_GRAY);
}

std::string encode_png_rgb(const Plane<std::uint8_t>& rgb, int width) {
  return encode(rgb.row(0), rgb.stride(), width, rgb.height(), PNG_COLOR_TYPE_RGB);
}

Gray8 read_png_gray(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(ErrorCode::kIo, "cannot open " + path);
  const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (f.bad()) throw Error(ErrorCode::kIo, "reading " + path + " failed");
  return decode_png_gray(bytes, path);
}

void write_png_gray(const std::string& path, const Gray8& img) { write_file(path, encode_png_gray(img)); }

void write_png_rgb(const std::string& path, const Plane<std::uint8_t>& rgb, int width) {
  write_file(path, encode_png_rgb(rgb, width));
}

}  // namespace sw::core
