// ROS map_server maps: a small YAML description and a PGM image.
//
// Only the flat YAML that map_server writes is understood: one `key: value` per line, comments,
// quoted scalars, and `origin` as a flow list `[x, y, yaw]` or a block list of `- value` lines.
// Keys other than the ones below are ignored.
//
//   image            required; relative to the yaml's directory unless absolute
//   resolution       required; metres per cell, > 0
//   origin           required; [x, y, yaw], yaw must be 0 (rotated maps are not supported)
//   negate           required; 0/1 (or false/true)
//   occupied_thresh  required; in [0, 1]
//   free_thresh      required; in [0, 1], <= occupied_thresh
//   mode             optional; only `trinary` (the default) is supported
//
// PGM: P5 (binary) and P2 (ASCII), comments allowed in the header (and, for P2, in the raster).
// Any maxval in [1, 65535] is accepted and pixels are scaled to [0, 255] without rounding, i.e.
// p = (maxval - v) / maxval (v / maxval with negate), which equals map_server's (255 - v) / 255
// for the usual maxval 255. A P5 image with maxval > 255 holds big-endian 16-bit samples.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dsp/io/map_reader.hpp"
#include "parse.hpp"
#include "text_util.hpp"

namespace dsp::io {

namespace {

using detail::file_error;
using detail::line_error;
using detail::quote;

/// Longest image name a yaml may give (Linux's PATH_MAX).
constexpr std::size_t kMaxImagePathBytes = 4096;

// ---- the YAML subset ---------------------------------------------------------------------------

struct YamlValue {
  std::string scalar;              ///< unquoted scalar, empty for a list
  std::vector<std::string> items;  ///< elements of a flow or block list
  bool is_list = false;
  std::size_t line = 0;
};

using YamlMap = std::map<std::string, YamlValue, std::less<>>;

/// The line without a trailing comment; '#' starts one at the line start or after a blank,
/// outside quotes.
std::string_view strip_comment(std::string_view line) {
  char quote_char = 0;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quote_char != 0) {
      if (c == quote_char) {
        quote_char = 0;
      }
    } else if (c == '\'' || c == '"') {
      quote_char = c;
    } else if (c == '#' && (i == 0 || line[i - 1] == ' ' || line[i - 1] == '\t')) {
      return line.substr(0, i);
    }
  }
  return line;
}

std::string unquote(std::string_view s) {
  s = detail::trim(s);
  if (s.size() >= 2 && (s.front() == '\'' || s.front() == '"') && s.back() == s.front()) {
    s = s.substr(1, s.size() - 2);
  }
  return std::string(s);
}

Result<YamlMap> parse_yaml(const std::string& path, std::string_view text) {
  YamlMap map;
  detail::LineCursor lines(text);
  std::string_view raw;
  YamlValue* open_block = nullptr;  // the last key, when it had no inline value
  while (lines.next(raw)) {
    const std::size_t n = lines.line_number();
    const std::string_view line = detail::trim(strip_comment(raw));
    if (line.empty() || line == "---" || line == "...") {
      continue;
    }
    if (line.front() == '-' && (line.size() == 1 || line[1] == ' ' || line[1] == '\t')) {
      if (open_block == nullptr) {
        return Result<YamlMap>::failure(
            line_error(path, n, "list item " + quote(line) + " outside a key"));
      }
      open_block->is_list = true;
      open_block->items.push_back(unquote(line.substr(1)));
      continue;
    }
    if (raw.front() == ' ' || raw.front() == '\t') {
      return Result<YamlMap>::failure(
          line_error(path, n, "nested YAML mappings are not supported: " + quote(line)));
    }
    const std::size_t colon = line.find(':');
    if (colon == std::string_view::npos || colon == 0) {
      return Result<YamlMap>::failure(
          line_error(path, n, "expected 'key: value', got " + quote(line)));
    }
    const std::string key(detail::trim(line.substr(0, colon)));
    const std::string_view value = detail::trim(line.substr(colon + 1));
    if (map.count(key) != 0) {
      return Result<YamlMap>::failure(line_error(path, n, "duplicate key " + quote(key)));
    }
    YamlValue& entry = map[key];
    entry.line = n;
    open_block = nullptr;
    if (value.empty()) {
      open_block = &entry;
    } else if (value.front() == '[') {
      if (value.back() != ']') {
        return Result<YamlMap>::failure(
            line_error(path, n, "unterminated list for " + quote(key) + " (missing ']')"));
      }
      entry.is_list = true;
      std::string_view inner = value.substr(1, value.size() - 2);
      if (!detail::trim(inner).empty()) {
        while (true) {
          const std::size_t comma = inner.find(',');
          entry.items.push_back(unquote(inner.substr(0, comma)));
          if (comma == std::string_view::npos) {
            break;
          }
          inner.remove_prefix(comma + 1);
        }
      }
    } else {
      entry.scalar = unquote(value);
    }
  }
  return map;
}

/// Reads the typed keys out of the YAML map; every failure names the yaml file and the line.
class YamlFields {
 public:
  YamlFields(const std::string& path, const YamlMap& map) : path_(path), map_(map) {}

  [[nodiscard]] const std::string& error() const { return error_; }

  /// The scalar of a required key, or nullptr after recording an error.
  const YamlValue* scalar(std::string_view key) {
    const auto it = map_.find(key);
    if (it == map_.end()) {
      fail(file_error(path_, "missing key " + quote(key)));
      return nullptr;
    }
    if (it->second.is_list || it->second.scalar.empty()) {
      fail(line_error(path_, it->second.line, "key " + quote(key) + " needs a scalar value"));
      return nullptr;
    }
    return &it->second;
  }

  std::optional<double> number(std::string_view key, double lo, double hi) {
    const YamlValue* v = scalar(key);
    if (v == nullptr) {
      return std::nullopt;
    }
    const std::optional<double> d = detail::parse_double(v->scalar);
    if (!d || *d < lo || *d > hi) {
      fail(line_error(path_, v->line,
                      std::string(key) + " must be a number in [" + format(lo) + ", " + format(hi) +
                          "], got " + quote(v->scalar)));
      return std::nullopt;
    }
    return d;
  }

  void fail(std::string message) {
    if (error_.empty()) {
      error_ = std::move(message);
    }
  }

 private:
  static std::string format(double d) {
    if (std::isinf(d)) {
      return "inf";
    }
    std::string s = std::to_string(d);
    while (s.size() > 1 && s.back() == '0') {
      s.pop_back();
    }
    if (!s.empty() && s.back() == '.') {
      s.pop_back();
    }
    return s;
  }

  const std::string& path_;
  const YamlMap& map_;
  std::string error_;
};

using detail::RosMapDescription;

Result<RosMapDescription> describe(const std::string& yaml_path, const YamlMap& map) {
  YamlFields fields(yaml_path, map);
  RosMapDescription d;

  if (const auto mode = map.find("mode"); mode != map.end()) {
    const std::string& m = mode->second.scalar;
    if (m == "scale" || m == "raw") {
      return Result<RosMapDescription>::failure(
          line_error(yaml_path, mode->second.line,
                     "mode " + quote(m) + " is not supported (only 'trinary', the default)"));
    }
    if (m != "trinary") {
      return Result<RosMapDescription>::failure(
          line_error(yaml_path, mode->second.line,
                     "unknown mode " + quote(m) +
                         " (map_server knows trinary, scale and raw; "
                         "only trinary is supported)"));
    }
  }

  if (const YamlValue* image = fields.scalar("image")) {
    // The name starts every message about the image: no control characters in it, and no more
    // bytes than a path can have (a longer one could not be opened anyway).
    const auto control = std::find_if(image->scalar.begin(), image->scalar.end(), [](char c) {
      return static_cast<unsigned char>(c) < 0x20 || c == 0x7f;
    });
    if (control != image->scalar.end()) {
      fields.fail(
          line_error(yaml_path, image->line,
                     "image name " + quote(image->scalar) + " contains control characters"));
    } else if (image->scalar.size() > kMaxImagePathBytes) {
      fields.fail(line_error(yaml_path, image->line,
                             "image name " + quote(image->scalar) + " is " +
                                 std::to_string(image->scalar.size()) +
                                 " bytes long, more than a path can have (" +
                                 std::to_string(kMaxImagePathBytes) + ")"));
    }
    const std::filesystem::path image_path(image->scalar);
    d.image_path = image_path.is_absolute()
                       ? image_path.string()
                       : (std::filesystem::path(yaml_path).parent_path() / image_path).string();
  }
  const auto inf = std::numeric_limits<double>::infinity();
  if (const auto r = fields.number("resolution", -inf, inf)) {
    if (*r <= 0.0) {
      fields.fail(line_error(yaml_path, map.find("resolution")->second.line,
                             "resolution must be a positive number of metres, got " +
                                 quote(map.find("resolution")->second.scalar)));
    }
    d.resolution_m = *r;
  }

  if (const auto origin = map.find("origin"); origin == map.end()) {
    fields.fail(file_error(yaml_path, "missing key 'origin'"));
  } else {
    const YamlValue& o = origin->second;
    if (!o.is_list || o.items.size() != 3) {
      fields.fail(line_error(yaml_path, o.line, "origin must be a list [x, y, yaw]"));
    } else {
      double xyz[3] = {0.0, 0.0, 0.0};
      for (int i = 0; i < 3; ++i) {
        const std::optional<double> v = detail::parse_double(o.items[i]);
        if (!v) {
          fields.fail(line_error(yaml_path, o.line,
                                 "origin element " + quote(o.items[i]) + " is not a number"));
        } else {
          xyz[i] = *v;
        }
      }
      if (xyz[2] != 0.0) {
        fields.fail(line_error(
            yaml_path, o.line,
            "origin yaw " + quote(o.items[2]) + " is not 0: rotated maps are not supported"));
      }
      d.origin_x = xyz[0];
      d.origin_y = xyz[1];
    }
  }

  if (const YamlValue* negate = fields.scalar("negate")) {
    const std::string& v = negate->scalar;
    if (v == "0" || v == "false" || v == "False") {
      d.negate = false;
    } else if (v == "1" || v == "true" || v == "True") {
      d.negate = true;
    } else {
      fields.fail(line_error(yaml_path, negate->line, "negate must be 0 or 1, got " + quote(v)));
    }
  }
  if (const auto t = fields.number("occupied_thresh", 0.0, 1.0)) {
    d.occupied_thresh = *t;
  }
  if (const auto t = fields.number("free_thresh", 0.0, 1.0)) {
    d.free_thresh = *t;
  }
  if (fields.error().empty() && d.free_thresh > d.occupied_thresh) {
    fields.fail(file_error(yaml_path, "free_thresh (" + std::to_string(d.free_thresh) +
                                          ") is greater than occupied_thresh (" +
                                          std::to_string(d.occupied_thresh) + ")"));
  }
  if (!fields.error().empty()) {
    return Result<RosMapDescription>::failure(fields.error());
  }
  return d;
}

// ---- PGM ---------------------------------------------------------------------------------------

bool is_pgm_space(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

/// Reads whitespace-separated tokens of a PGM file, skipping `#` comments.
class PgmTokens {
 public:
  PgmTokens(std::string_view data, std::size_t pos) : data_(data), pos_(pos) {}

  /// The next token, or an empty view at the end of the data.
  std::string_view next() {
    while (pos_ < data_.size()) {
      if (is_pgm_space(data_[pos_])) {
        ++pos_;
      } else if (data_[pos_] == '#') {
        while (pos_ < data_.size() && data_[pos_] != '\n' && data_[pos_] != '\r') {
          ++pos_;
        }
      } else {
        break;
      }
    }
    const std::size_t begin = pos_;
    while (pos_ < data_.size() && !is_pgm_space(data_[pos_]) && data_[pos_] != '#') {
      ++pos_;
    }
    return data_.substr(begin, pos_ - begin);
  }
  [[nodiscard]] std::size_t position() const { return pos_; }

 private:
  std::string_view data_;
  std::size_t pos_;
};

Result<OccupancyGrid> pgm_unguarded(const std::string& image_path, std::string_view data,
                                    const RosMapDescription& d, const ReadOptions& options) {
  using R = Result<OccupancyGrid>;
  if (data.size() < 2 || data[0] != 'P' || (data[1] != '5' && data[1] != '2')) {
    return R::failure(file_error(image_path, "not a PGM image (expected magic 'P5' or 'P2', got " +
                                                 quote(data.substr(0, 2)) + ")"));
  }
  const bool binary = data[1] == '5';
  if (data.size() > 2 && !is_pgm_space(data[2]) && data[2] != '#') {
    return R::failure(
        file_error(image_path, "not a PGM image (bad magic " + quote(data.substr(0, 3)) + ")"));
  }
  PgmTokens tokens(data, 2);
  std::int64_t header[3] = {0, 0, 0};
  static constexpr const char* kNames[3] = {"width", "height", "maxval"};
  static constexpr std::int64_t kHi[3] = {std::numeric_limits<std::int32_t>::max(),
                                          std::numeric_limits<std::int32_t>::max(), 65535};
  for (int i = 0; i < 3; ++i) {
    const std::string_view token = tokens.next();
    if (token.empty()) {
      return R::failure(
          file_error(image_path, std::string("truncated PGM header: no ") + kNames[i]));
    }
    const std::optional<std::int64_t> v = detail::parse_int_in(token, 1, kHi[i]);
    if (!v) {
      return R::failure(file_error(image_path, std::string("bad PGM ") + kNames[i] + " " +
                                                   quote(token) + " (expected an integer in [1, " +
                                                   std::to_string(kHi[i]) + "])"));
    }
    header[i] = *v;
  }
  const auto [width, height, maxval] = header;
  if (const auto problem =
          detail::grid_size_problem("the image is", "pixels", width, height, 1, false, options)) {
    return R::failure(file_error(image_path, *problem));
  }
  const auto count = static_cast<std::size_t>(width * height);

  // Check the raster is all there before allocating the grid.
  std::size_t raster = tokens.position();
  const std::size_t bytes_per_sample = maxval > 255 ? 2 : 1;
  if (binary) {
    // Exactly one whitespace byte separates maxval from the raster.
    if (raster >= data.size()) {
      return R::failure(file_error(image_path, "truncated pixel data: no raster after header"));
    }
    if (!is_pgm_space(data[raster])) {
      return R::failure(file_error(
          image_path, "bad PGM header: maxval must be followed by one whitespace byte, got " +
                          quote(data.substr(raster, 1))));
    }
    ++raster;
    const std::size_t needed = count * bytes_per_sample;
    const std::size_t available = data.size() - raster;
    if (available < needed) {
      return R::failure(
          file_error(image_path, "truncated pixel data: " + std::to_string(available) +
                                     " bytes, expected " + std::to_string(needed)));
    }
  } else if ((data.size() - raster) / 2 + 1 < count) {
    // Every ASCII sample takes at least one digit and one separator.
    return R::failure(file_error(image_path, "truncated pixel data: too few samples for " +
                                                 std::to_string(width) + " x " +
                                                 std::to_string(height) + " pixels"));
  }

  GridGeometry geometry;
  geometry.size_x = static_cast<std::int32_t>(width);
  geometry.size_y = static_cast<std::int32_t>(height);
  geometry.size_z = 1;
  geometry.resolution_m = d.resolution_m;
  geometry.origin_m = Point{d.origin_x, d.origin_y, 0.0};
  if (!geometry.valid()) {
    return R::failure(file_error(image_path, "invalid grid geometry"));
  }
  // The origin and the resolution are finite, but the far edge of the map may not be.
  const double far_x = d.origin_x + static_cast<double>(width) * d.resolution_m;
  const double far_y = d.origin_y + static_cast<double>(height) * d.resolution_m;
  if (!std::isfinite(far_x) || !std::isfinite(far_y)) {
    return R::failure(file_error(image_path, "the map's far edge (origin + " +
                                                 std::to_string(width) + " x " +
                                                 std::to_string(height) +
                                                 " cells x the yaml's resolution) is beyond the "
                                                 "range of a double"));
  }

  // One state per possible sample value.
  std::vector<CellState> state_of(static_cast<std::size_t>(maxval) + 1);
  for (std::int64_t v = 0; v <= maxval; ++v) {
    const double p = d.negate ? static_cast<double>(v) / static_cast<double>(maxval)
                              : static_cast<double>(maxval - v) / static_cast<double>(maxval);
    state_of[static_cast<std::size_t>(v)] = p > d.occupied_thresh ? CellState::occupied
                                            : p < d.free_thresh   ? CellState::free
                                                                  : CellState::unknown;
  }

  std::vector<CellState> grid(geometry.cell_count(), CellState::unknown);
  const auto w = static_cast<std::size_t>(width);
  const auto h = static_cast<std::size_t>(height);
  // Image row r holds the cells of grid row h - 1 - r (nav_msgs/OccupancyGrid: y = 0 at the
  // bottom of the image).
  for (std::size_t r = 0; r < h; ++r) {
    const std::size_t grid_row = (h - 1 - r) * w;
    for (std::size_t x = 0; x < w; ++x) {
      std::size_t v = 0;
      if (binary) {
        const std::size_t at = raster + (r * w + x) * bytes_per_sample;
        v = static_cast<unsigned char>(data[at]);
        if (bytes_per_sample == 2) {
          v = (v << 8) | static_cast<unsigned char>(data[at + 1]);
        }
      } else {
        const std::string_view token = tokens.next();
        if (token.empty()) {
          return R::failure(
              file_error(image_path, "truncated pixel data: " + std::to_string(r * w + x) +
                                         " samples, expected " + std::to_string(count)));
        }
        const std::optional<std::int64_t> s = detail::parse_int(token);
        if (!s || *s < 0) {
          return R::failure(file_error(image_path, "bad pixel value " + quote(token) + " at row " +
                                                       std::to_string(r) + ", column " +
                                                       std::to_string(x)));
        }
        v = static_cast<std::size_t>(std::min<std::int64_t>(*s, maxval + 1));
      }
      if (v > static_cast<std::size_t>(maxval)) {
        return R::failure(file_error(
            image_path, "pixel value above maxval " + std::to_string(maxval) + " at row " +
                            std::to_string(r) + ", column " + std::to_string(x)));
      }
      grid[grid_row + x] = state_of[v];
    }
  }
  return OccupancyGrid(geometry, grid);
}

Result<RosMapDescription> ros_yaml_unguarded(std::string_view text, const std::string& yaml_path) {
  Result<YamlMap> yaml = parse_yaml(yaml_path, text);
  if (!yaml) {
    return Result<RosMapDescription>::failure(yaml.error());
  }
  return describe(yaml_path, yaml.value());
}

Result<OccupancyGrid> load_ros_map(const std::string& yaml_path, const ReadOptions& options) {
  Result<std::string> yaml_text = detail::read_file(yaml_path);
  if (!yaml_text) {
    return Result<OccupancyGrid>::failure(yaml_text.error());
  }
  Result<RosMapDescription> description = detail::parse_ros_yaml(yaml_text.value(), yaml_path);
  if (!description) {
    return Result<OccupancyGrid>::failure(description.error());
  }
  const RosMapDescription& d = description.value();
  Result<std::string> image = detail::read_file(d.image_path);
  if (!image) {
    return Result<OccupancyGrid>::failure(image.error() + " (the image of " + yaml_path + ")");
  }
  return detail::parse_pgm(image.value(), d.image_path, d, options);
}

}  // namespace

namespace detail {

Result<RosMapDescription> parse_ros_yaml(std::string_view text, const std::string& yaml_path) {
  return guarded<RosMapDescription>(yaml_path, [&] { return ros_yaml_unguarded(text, yaml_path); });
}

Result<OccupancyGrid> parse_pgm(std::string_view data, const std::string& image_name,
                                const RosMapDescription& description, const ReadOptions& options) {
  return guarded<OccupancyGrid>(
      image_name, [&] { return pgm_unguarded(image_name, data, description, options); });
}

}  // namespace detail

Result<OccupancyGrid> read_ros_map(const std::string& yaml_path, const ReadOptions& options) {
  return detail::guarded<OccupancyGrid>(yaml_path,
                                        [&] { return load_ros_map(yaml_path, options); });
}

}  // namespace dsp::io
