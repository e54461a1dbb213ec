// Batch query readers: plain query lists, Moving AI `.scen` and Warframe `.3dscen` files
// (https://movingai.com/benchmarks/formats.html).
#include "dsp/io/scenario.hpp"

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "parse.hpp"
#include "text_util.hpp"

namespace dsp::io {

namespace {

using detail::file_error;
using detail::line_error;
using detail::quote;
using Queries = std::vector<Query>;

constexpr std::int64_t kInt32Min = std::numeric_limits<std::int32_t>::min();
constexpr std::int64_t kInt32Max = std::numeric_limits<std::int32_t>::max();

/// Parses `token` as an integer in [lo, hi]; on failure stores "line N: <name> ..." in `error`.
std::optional<std::int32_t> field_int(const std::string& path, std::size_t line,
                                      std::string_view name, std::string_view token,
                                      std::int64_t lo, std::int64_t hi, std::string& error) {
  const std::optional<std::int64_t> v = detail::parse_int(token);
  if (!v) {
    error = line_error(path, line, std::string(name) + " is not an integer: " + quote(token));
    return std::nullopt;
  }
  if (*v < lo || *v > hi) {
    error = line_error(path, line,
                       std::string(name) + " = " + std::to_string(*v) + " is out of range [" +
                           std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return std::nullopt;
  }
  return static_cast<std::int32_t>(*v);
}

/// Parses `token` as a finite number >= 0; on failure stores the error.
std::optional<double> field_length(const std::string& path, std::size_t line, std::string_view name,
                                   std::string_view token, std::string& error) {
  const std::optional<double> v = detail::parse_double(token);
  if (!v || *v < 0.0) {
    error = line_error(path, line,
                       std::string(name) + " must be a non-negative number, got " + quote(token));
    return std::nullopt;
  }
  return v;
}

/// Checks that the first line is `version 1` (or `version 1.0`).
std::optional<std::string> check_version(const std::string& path, detail::LineCursor& lines) {
  std::string_view line;
  if (!lines.next(line)) {
    return file_error(path, "empty file, no queries (expected a first line 'version 1')");
  }
  const std::vector<std::string_view> fields = detail::split_fields(line);
  if (fields.size() != 2 || fields[0] != "version") {
    return line_error(path, 1, "expected 'version 1', got " + quote(line));
  }
  const std::optional<double> version = detail::parse_double(fields[1]);
  if (!version || *version != 1.0) {
    return line_error(path, 1,
                      "unsupported scenario version " + quote(fields[1]) + " (only version 1)");
  }
  return std::nullopt;
}

Result<Queries> no_queries(const std::string& path) {
  return Result<Queries>::failure(file_error(path, "no queries"));
}

Result<Queries> queries_unguarded(const std::string& path, std::string_view text) {
  detail::LineCursor lines(text);
  Queries queries;
  std::size_t arity = 0;
  std::size_t arity_line = 0;
  std::string error;
  std::string_view line;
  while (lines.next(line)) {
    const std::size_t n = lines.line_number();
    const std::string_view content = detail::trim(line);
    if (content.empty() || content.front() == '#') {
      continue;
    }
    const std::vector<std::string_view> fields = detail::split_fields(content);
    if (fields.size() != 4 && fields.size() != 6) {
      return Result<Queries>::failure(
          line_error(path, n,
                     "expected 'sx sy gx gy' or 'sx sy sz gx gy gz', got " +
                         std::to_string(fields.size()) + " fields"));
    }
    if (arity == 0) {
      arity = fields.size();
      arity_line = n;
    } else if (fields.size() != arity) {
      return Result<Queries>::failure(line_error(
          path, n,
          std::to_string(fields.size()) + " values, but line " + std::to_string(arity_line) +
              " has " + std::to_string(arity) + " (all queries must have the same dimension)"));
    }
    static constexpr const char* kNames2d[4] = {"sx", "sy", "gx", "gy"};
    static constexpr const char* kNames3d[6] = {"sx", "sy", "sz", "gx", "gy", "gz"};
    std::int32_t v[6] = {0, 0, 0, 0, 0, 0};
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const char* name = arity == 4 ? kNames2d[i] : kNames3d[i];
      const std::optional<std::int32_t> c =
          field_int(path, n, name, fields[i], kInt32Min, kInt32Max, error);
      if (!c) {
        return Result<Queries>::failure(error);
      }
      v[i] = *c;
    }
    Query q;
    q.three_d = arity == 6;
    if (arity == 4) {
      q.start = Cell{v[0], v[1], 0};
      q.goal = Cell{v[2], v[3], 0};
    } else {
      q.start = Cell{v[0], v[1], v[2]};
      q.goal = Cell{v[3], v[4], v[5]};
    }
    queries.push_back(q);
  }
  if (queries.empty()) {
    return no_queries(path);
  }
  return queries;
}

Result<Queries> scen_unguarded(const std::string& path, std::string_view text) {
  detail::LineCursor lines(text);
  if (const std::optional<std::string> bad = check_version(path, lines)) {
    return Result<Queries>::failure(*bad);
  }
  Queries queries;
  std::string error;
  std::string_view line;
  while (lines.next(line)) {
    const std::size_t n = lines.line_number();
    const std::vector<std::string_view> f = detail::split_fields(line);
    if (f.empty()) {
      continue;
    }
    // bucket, map, width, height, sx, sy, gx, gy, optimal. The map name is everything between
    // the first field and the last seven, so a name containing a space still reads.
    if (f.size() < 9) {
      return Result<Queries>::failure(
          line_error(path, n,
                     "expected 'bucket map width height sx sy gx gy optimal', got " +
                         std::to_string(f.size()) + " fields"));
    }
    const std::size_t k = f.size() - 7;  // index of width
    const auto bucket = field_int(path, n, "bucket", f[0], 0, kInt32Max, error);
    const auto width =
        bucket ? field_int(path, n, "width", f[k], 1, kInt32Max, error) : std::nullopt;
    const auto height =
        width ? field_int(path, n, "height", f[k + 1], 1, kInt32Max, error) : std::nullopt;
    if (!height) {
      return Result<Queries>::failure(error);
    }
    std::int32_t c[4] = {0, 0, 0, 0};
    static constexpr const char* kNames[4] = {"sx", "sy", "gx", "gy"};
    for (std::size_t i = 0; i < 4; ++i) {
      const std::int32_t limit = (i % 2 == 0 ? *width : *height) - 1;
      const auto v = field_int(path, n, kNames[i], f[k + 2 + i], 0, limit, error);
      if (!v) {
        return Result<Queries>::failure(error);
      }
      c[i] = *v;
    }
    const auto optimal = field_length(path, n, "optimal length", f[k + 6], error);
    if (!optimal) {
      return Result<Queries>::failure(error);
    }
    queries.push_back(Query{Cell{c[0], c[1], 0}, Cell{c[2], c[3], 0}, *optimal, false});
  }
  if (queries.empty()) {
    return no_queries(path);
  }
  return queries;
}

Result<Queries> scen3d_unguarded(const std::string& path, std::string_view text) {
  detail::LineCursor lines(text);
  if (const std::optional<std::string> bad = check_version(path, lines)) {
    return Result<Queries>::failure(*bad);
  }
  std::string_view line;
  if (!lines.next(line) || detail::trim(line).empty()) {
    return Result<Queries>::failure(
        file_error(path, "missing the map name on line 2 (after 'version 1')"));
  }
  Queries queries;
  std::string error;
  while (lines.next(line)) {
    const std::size_t n = lines.line_number();
    const std::vector<std::string_view> f = detail::split_fields(line);
    if (f.empty()) {
      continue;
    }
    if (f.size() != 8) {
      return Result<Queries>::failure(
          line_error(path, n,
                     "expected 'sx sy sz gx gy gz optimal ratio', got " + std::to_string(f.size()) +
                         " fields"));
    }
    static constexpr const char* kNames[6] = {"sx", "sy", "sz", "gx", "gy", "gz"};
    std::int32_t c[6] = {0, 0, 0, 0, 0, 0};
    for (std::size_t i = 0; i < 6; ++i) {
      const auto v = field_int(path, n, kNames[i], f[i], 0, kInt32Max, error);
      if (!v) {
        return Result<Queries>::failure(error);
      }
      c[i] = *v;
    }
    const auto optimal = field_length(path, n, "optimal length", f[6], error);
    const auto ratio = optimal ? field_length(path, n, "ratio", f[7], error) : std::nullopt;
    if (!ratio) {
      return Result<Queries>::failure(error);
    }
    queries.push_back(Query{Cell{c[0], c[1], c[2]}, Cell{c[3], c[4], c[5]}, *optimal, true});
  }
  if (queries.empty()) {
    return no_queries(path);
  }
  return queries;
}

template <class Parse>
Result<Queries> read_with(const std::string& path, Parse parse) {
  return detail::guarded<Queries>(path, [&]() -> Result<Queries> {
    Result<std::string> text = detail::read_file(path);
    if (!text) {
      return Result<Queries>::failure(text.error());
    }
    return parse(text.value(), path);
  });
}

}  // namespace

namespace detail {

Result<std::vector<Query>> parse_queries(std::string_view text, const std::string& name) {
  return guarded<Queries>(name, [&] { return queries_unguarded(name, text); });
}

Result<std::vector<Query>> parse_movingai_scen(std::string_view text, const std::string& name) {
  return guarded<Queries>(name, [&] { return scen_unguarded(name, text); });
}

Result<std::vector<Query>> parse_movingai_3dscen(std::string_view text, const std::string& name) {
  return guarded<Queries>(name, [&] { return scen3d_unguarded(name, text); });
}

}  // namespace detail

Result<std::vector<Query>> read_queries(const std::string& path) {
  return read_with(path, detail::parse_queries);
}

Result<std::vector<Query>> read_movingai_scen(const std::string& path) {
  return read_with(path, detail::parse_movingai_scen);
}

Result<std::vector<Query>> read_movingai_3dscen(const std::string& path) {
  return read_with(path, detail::parse_movingai_3dscen);
}

Result<std::vector<Query>> read_scenario(const std::string& path) {
  const std::string ext = detail::lower_extension(path);
  if (ext == ".scen") {
    return read_movingai_scen(path);
  }
  if (ext == ".3dscen") {
    return read_movingai_3dscen(path);
  }
  return Result<Queries>::failure(
      file_error(path, "unsupported scenario format " +
                           (ext.empty() ? std::string("(no extension)") : quote(ext)) +
                           " (supported: .scen, .3dscen)"));
}

}  // namespace dsp::io
