// write_png through libpng.
//
// libpng reports errors by calling an error function that must not return; it longjmps back to
// the setjmp in write_rows(). Between that setjmp and any longjmp no C++ object with a
// destructor is created, so the jump skips no destructor. Messages are copied into fixed
// buffers (no allocation inside the callbacks) and nothing is printed.
#include <png.h>

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <string>

#include "dsp/io/image.hpp"
#include "text_util.hpp"

namespace dsp::io {
namespace {

struct PngMessages {
  char error[256] = {};
  char warning[256] = {};  ///< the last warning; kept only so that libpng does not print it
};

void on_png_error(png_structp png, png_const_charp message) {
  auto* m = static_cast<PngMessages*>(png_get_error_ptr(png));
  if (m != nullptr) {
    std::snprintf(m->error, sizeof m->error, "%s",
                  message != nullptr ? message : "unknown libpng error");
  }
  png_longjmp(png, 1);
}

void on_png_warning(png_structp png, png_const_charp message) {
  auto* m = static_cast<PngMessages*>(png_get_error_ptr(png));
  if (m != nullptr && message != nullptr)
    std::snprintf(m->warning, sizeof m->warning, "%s", message);
}

/// Encodes `image` into the open file. False (with m.error set) when libpng fails.
/// Precondition: the image has been validated.
bool write_rows(std::FILE* file, const RgbImage& image, PngMessages& m) {
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, &m, on_png_error, on_png_warning);
  if (png == nullptr) {
    std::snprintf(m.error, sizeof m.error, "cannot initialise libpng");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    std::snprintf(m.error, sizeof m.error, "cannot initialise libpng");
    return false;
  }
  // `png` and `info` are not modified after this point, so they survive the longjmp.
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width),
               static_cast<png_uint_32>(image.height), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  const std::size_t stride = 3 * static_cast<std::size_t>(image.width);
  for (std::int32_t y = 0; y < image.height; ++y)
    png_write_row(png, image.rgb.data() + stride * static_cast<std::size_t>(y));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

/// Empty when the image can be written, else why not.
std::string check_image(const RgbImage& image) {
  if (image.width <= 0 || image.height <= 0) {
    return "cannot write an empty image (" + std::to_string(image.width) + " x " +
           std::to_string(image.height) + " pixels)";
  }
  if (image.width > kMaxImageSide || image.height > kMaxImageSide) {
    return "image of " + std::to_string(image.width) + " x " + std::to_string(image.height) +
           " pixels is too large (at most " + std::to_string(kMaxImageSide) + " on a side)";
  }
  const std::int64_t pixels = std::int64_t{image.width} * std::int64_t{image.height};
  if (pixels > kMaxImagePixels) {
    return "image of " + std::to_string(image.width) + " x " + std::to_string(image.height) +
           " pixels is too large (at most " + std::to_string(kMaxImagePixels / 1'000'000) +
           " megapixels)";
  }
  if (image.rgb.size() != 3 * static_cast<std::size_t>(pixels)) {
    return "image data holds " + std::to_string(image.rgb.size()) + " bytes, expected 3 x " +
           std::to_string(image.width) + " x " + std::to_string(image.height);
  }
  return {};
}

}  // namespace

Result<std::uintmax_t> write_png(const std::string& path, const RgbImage& image) {
  using R = Result<std::uintmax_t>;
  if (std::string why = check_image(image); !why.empty())
    return R::failure(detail::file_error(path, why));

  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) {
    const int err = errno;
    return R::failure(
        detail::file_error(path, std::string("cannot open for writing: ") + std::strerror(err)));
  }
  PngMessages messages;
  bool ok = write_rows(file, image, messages);
  int err = 0;
  long bytes = -1;
  if (ok) {
    if (std::fflush(file) != 0 || std::ferror(file) != 0) {
      err = errno;
      ok = false;
    } else {
      bytes = std::ftell(file);
    }
  }
  if (std::fclose(file) != 0 && ok) {
    err = errno;
    ok = false;
  }
  if (!ok) {
    std::remove(path.c_str());
    std::string why = messages.error[0] != '\0' ? std::string("libpng: ") + messages.error
                      : err != 0                ? std::string(std::strerror(err))
                                                : std::string("write error");
    return R::failure(
        detail::file_error(path, "cannot write the PNG: " + detail::single_line(why)));
  }
  return static_cast<std::uintmax_t>(bytes < 0 ? 0 : bytes);
}

}  // namespace dsp::io
