#include "text_util.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <locale>
#include <sstream>
#include <system_error>

#include "dsp/geometry.hpp"

namespace dsp::io::detail {

namespace {

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

}  // namespace

std::string lower_extension(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  std::string lower;
  lower.reserve(ext.size());
  for (const char c : ext) {
    lower.push_back(c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c);
  }
  return lower;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) {
    s.remove_prefix(1);
  }
  while (!s.empty() && is_space(s.back())) {
    s.remove_suffix(1);
  }
  return s;
}

std::string_view strip_cr(std::string_view s) {
  if (!s.empty() && s.back() == '\r') {
    s.remove_suffix(1);
  }
  return s;
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) {
      ++i;
    }
    const std::size_t begin = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') {
      ++i;
    }
    if (i > begin) {
      fields.push_back(line.substr(begin, i - begin));
    }
  }
  return fields;
}

std::optional<std::int64_t> parse_int(std::string_view s) {
  if (s.empty()) {
    return std::nullopt;
  }
  std::int64_t value = 0;
  const char* const end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, value);
  if (ec != std::errc() || ptr != end) {
    return std::nullopt;
  }
  return value;
}

std::optional<std::int64_t> parse_int_in(std::string_view s, std::int64_t lo, std::int64_t hi) {
  const std::optional<std::int64_t> v = parse_int(s);
  if (!v || *v < lo || *v > hi) {
    return std::nullopt;
  }
  return v;
}

std::optional<double> parse_double(std::string_view s) {
  if (s.empty()) {
    return std::nullopt;
  }
  double value = 0.0;
  const char* const end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, value, std::chars_format::general);
  if (ec != std::errc() || ptr != end || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

std::optional<std::string> grid_size_problem(std::string_view declared, std::string_view unit,
                                             std::int64_t x, std::int64_t y, std::int64_t z,
                                             bool three_d, const ReadOptions& options) {
  // Each factor is below 2^31, so x * y fits in 64 bits; the third factor is compared by
  // division so that nothing overflows.
  const auto xy = static_cast<std::uint64_t>(x) * static_cast<std::uint64_t>(y);
  const auto uz = static_cast<std::uint64_t>(z);
  const std::uint64_t limit = options.max_grid_bytes;
  const bool fits_64 = uz <= std::numeric_limits<std::uint64_t>::max() / xy;
  const bool over_limit = !fits_64 || xy * uz > limit;

  GridGeometry geometry;
  geometry.size_x = static_cast<std::int32_t>(x);
  geometry.size_y = static_cast<std::int32_t>(y);
  geometry.size_z = static_cast<std::int32_t>(z);
  if (!over_limit && geometry.valid()) {
    return std::nullopt;
  }

  std::string text(declared);
  text += ' ';
  text += std::to_string(x) + " x " + std::to_string(y);
  if (three_d) {
    text += " x " + std::to_string(z);
  }
  text += ' ';
  text += unit;
  // Exact below 2^53, where a double would start rounding; "1e+18" style above.
  std::string bytes;
  if (fits_64 && xy * uz < (std::uint64_t{1} << 53)) {
    bytes = std::to_string(xy * uz);
  } else {
    std::ostringstream os;
    os.imbue(std::locale::classic());
    os << static_cast<double>(xy) * static_cast<double>(uz);
    bytes = os.str();
  }
  text += " (" + bytes + " bytes as a grid), ";
  if (over_limit) {
    text += "more than the limit of " + std::to_string(limit) + " bytes";
  } else {
    text +=
        "more than a grid can index (with a one-cell border on every side it must have "
        "fewer than 2^40 cells and at most 2^23 along each axis)";
  }
  return text;
}

Result<std::string> read_file(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (status.type() == fs::file_type::not_found) {
    return Result<std::string>::failure(file_error(path, "cannot open file: no such file"));
  }
  if (ec) {
    return Result<std::string>::failure(file_error(path, "cannot open file: " + ec.message()));
  }
  if (fs::is_directory(status)) {
    return Result<std::string>::failure(file_error(path, "cannot open file: it is a directory"));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return Result<std::string>::failure(
        file_error(path, "cannot open file: permission denied or unreadable"));
  }
  std::string content;
  if (fs::is_regular_file(status)) {
    const std::uintmax_t size = fs::file_size(path, ec);
    if (!ec) {
      if (size > kMaxFileBytes) {
        return Result<std::string>::failure(
            file_error(path, "file too large (" + std::to_string(size) + " bytes, limit " +
                                 std::to_string(kMaxFileBytes) + ")"));
      }
      content.reserve(static_cast<std::size_t>(size));
    }
  }
  // Read in chunks: works for regular files and for pipes or devices whose size is unknown.
  char buffer[1 << 16];
  while (in) {
    in.read(buffer, sizeof buffer);
    content.append(buffer, static_cast<std::size_t>(in.gcount()));
    if (content.size() > kMaxFileBytes) {
      return Result<std::string>::failure(file_error(path, "file too large"));
    }
  }
  if (in.bad()) {
    return Result<std::string>::failure(file_error(path, "read error"));
  }
  return content;
}

std::string quote(std::string_view token) {
  constexpr std::size_t max_shown = 40;
  constexpr char hex[] = "0123456789abcdef";
  std::string out = "'";
  for (std::size_t i = 0; i < token.size() && i < max_shown; ++i) {
    const auto c = static_cast<unsigned char>(token[i]);
    if (c < 0x20 || c >= 0x7f) {
      out += "\\x";
      out.push_back(hex[c >> 4]);
      out.push_back(hex[c & 0xf]);
    } else {
      out.push_back(static_cast<char>(c));
    }
  }
  if (token.size() > max_shown) {
    out += "...";
  }
  out += "'";
  return out;
}

std::string single_line(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      c = ' ';
    }
  }
  return out;
}

std::string file_error(const std::string& path, std::string_view what) {
  std::string message = path;
  message += ": ";
  message += what;
  return message;
}

std::string line_error(const std::string& path, std::size_t line, std::string_view what) {
  std::string message = path;
  message += ": line ";
  message += std::to_string(line);
  message += ": ";
  message += what;
  return message;
}

bool LineCursor::next(std::string_view& line) {
  if (pos_ >= text_.size()) {
    return false;
  }
  const std::size_t newline = text_.find('\n', pos_);
  const std::size_t end = newline == std::string_view::npos ? text_.size() : newline;
  line = strip_cr(text_.substr(pos_, end - pos_));
  pos_ = newline == std::string_view::npos ? text_.size() : newline + 1;
  ++line_number_;
  return true;
}

}  // namespace dsp::io::detail
