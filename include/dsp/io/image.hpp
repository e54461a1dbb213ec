// An 8-bit RGB raster and its PNG writer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "dsp/io/result.hpp"

namespace dsp::io {

/// An 8-bit sRGB colour.
struct Rgb {
  std::uint8_t r = 0;
  std::uint8_t g = 0;
  std::uint8_t b = 0;

  friend bool operator==(const Rgb&, const Rgb&) = default;
};

/// Largest width or height write_png() and the renderer accept (libpng's own default limit).
inline constexpr std::int32_t kMaxImageSide = 1'000'000;
/// Largest pixel count write_png() and the renderer accept: 400 megapixels, 1.2 GB of RGB.
inline constexpr std::int64_t kMaxImagePixels = 400'000'000;

/// A plain raster: `rgb` holds 3 bytes (r, g, b) per pixel, row-major, row 0 at the top, so the
/// pixel (x, y) starts at byte 3 * (x + width * y).
struct RgbImage {
  std::int32_t width = 0;
  std::int32_t height = 0;
  std::vector<std::uint8_t> rgb;

  RgbImage() = default;
  /// A width x height image filled with `fill`. Precondition: width, height >= 0.
  RgbImage(std::int32_t w, std::int32_t h, Rgb fill = {})
      : width(w), height(h), rgb(3 * static_cast<std::size_t>(w) * static_cast<std::size_t>(h)) {
    for (std::size_t i = 0; i < rgb.size(); i += 3) {
      rgb[i] = fill.r;
      rgb[i + 1] = fill.g;
      rgb[i + 2] = fill.b;
    }
  }

  [[nodiscard]] bool contains(std::int32_t x, std::int32_t y) const {
    return x >= 0 && y >= 0 && x < width && y < height;
  }
  /// Precondition: contains(x, y).
  [[nodiscard]] Rgb at(std::int32_t x, std::int32_t y) const {
    const std::size_t i = offset(x, y);
    return Rgb{rgb[i], rgb[i + 1], rgb[i + 2]};
  }
  /// Precondition: contains(x, y).
  void set(std::int32_t x, std::int32_t y, Rgb c) {
    const std::size_t i = offset(x, y);
    rgb[i] = c.r;
    rgb[i + 1] = c.g;
    rgb[i + 2] = c.b;
  }
  /// Sets the pixel when it lies inside the image; does nothing otherwise.
  void set_clipped(std::int32_t x, std::int32_t y, Rgb c) {
    if (contains(x, y))
      set(x, y, c);
  }

  friend bool operator==(const RgbImage&, const RgbImage&) = default;

 private:
  [[nodiscard]] std::size_t offset(std::int32_t x, std::int32_t y) const {
    return 3 * (static_cast<std::size_t>(x) +
                static_cast<std::size_t>(width) * static_cast<std::size_t>(y));
  }
};

/// Writes `image` as an 8-bit RGB, non-interlaced PNG (the file is created or truncated) and
/// returns the number of bytes written. Fails, without printing and without throwing, with a
/// one-line "path: ..." message when the image is invalid (width or height not positive, above
/// kMaxImageSide, more than kMaxImagePixels pixels, or rgb.size() != 3 * width * height), the
/// file cannot be opened or written, or libpng reports an error; a partly written file is
/// removed.
[[nodiscard]] Result<std::uintmax_t> write_png(const std::string& path, const RgbImage& image);

}  // namespace dsp::io
