#include "dsp/io/path_reader.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "parse.hpp"
#include "text_util.hpp"

namespace dsp::io {
namespace {

/// A cell from [x, y] or [x, y, z] of 32-bit integers; false when `j` is anything else.
bool to_cell(const nlohmann::json& j, Cell& c, std::size_t& arity) {
  if (!j.is_array() || (j.size() != 2 && j.size() != 3))
    return false;
  std::int32_t v[3] = {0, 0, 0};
  for (std::size_t k = 0; k < j.size(); ++k) {
    const nlohmann::json& e = j[k];
    if (!e.is_number_integer())
      return false;
    constexpr std::int64_t kLo = std::numeric_limits<std::int32_t>::min();
    constexpr std::int64_t kHi = std::numeric_limits<std::int32_t>::max();
    if (e.is_number_unsigned() && e.get<std::uint64_t>() > static_cast<std::uint64_t>(kHi))
      return false;  // also keeps values above INT64_MAX from wrapping below
    const std::int64_t x = e.get<std::int64_t>();
    if (x < kLo || x > kHi)
      return false;
    v[k] = static_cast<std::int32_t>(x);
  }
  c = Cell{v[0], v[1], v[2]};
  arity = j.size();
  return true;
}

/// j[key] when it is a finite number, else NaN.
double number_or_nan(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number())
    return std::numeric_limits<double>::quiet_NaN();
  const double v = it->get<double>();
  return std::isfinite(v) ? v : std::numeric_limits<double>::quiet_NaN();
}

/// The "smoothed" object of a line into p; an error message, or empty.
std::string read_smoothed(const nlohmann::json& j, std::size_t arity, PathLine& p) {
  if (j.is_null())
    return {};
  if (!j.is_object())
    return "\"smoothed\" is not an object";
  const auto kind = j.find("kind");
  if (kind == j.end() || !kind->is_string())
    return "\"smoothed\" without a string \"kind\"";
  const auto cells = j.find("cells_xyz");
  if (cells == j.end() || !cells->is_array())
    return "\"smoothed\" without a \"cells_xyz\" array";
  p.smoothed_kind = kind->get<std::string>();
  p.smoothed_cost = number_or_nan(j, "cost");
  p.smoothed_length_m = number_or_nan(j, "length_m");
  for (std::size_t k = 0; k < cells->size(); ++k) {
    const nlohmann::json& v = (*cells)[k];
    if (!v.is_array() || v.size() != (arity == 0 ? v.size() : arity) ||
        (v.size() != 2 && v.size() != 3))
      return "smoothed vertex " + std::to_string(k) + " is not [x, y] or [x, y, z] like the cells";
    double x[3] = {0.0, 0.0, 0.5};
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
        return "smoothed vertex " + std::to_string(k) + " has a coordinate that is not a number";
      x[i] = v[i].get<double>();
    }
    p.smoothed.push_back({x[0], x[1], x[2]});
  }
  return {};
}

Result<std::vector<PathLine>> parse_unguarded(std::string_view text, const std::string& path) {
  using R = Result<std::vector<PathLine>>;
  std::vector<PathLine> paths;
  detail::LineCursor cursor(text);
  for (std::string_view raw; cursor.next(raw);) {
    const std::size_t n = cursor.line_number();
    const std::string_view line = detail::trim(raw);
    if (line.empty())
      continue;
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded() || !j.is_object())
      return R::failure(detail::line_error(path, n, "not a JSON object"));
    const auto cells = j.find("cells");
    if (cells == j.end())
      continue;
    const auto status = j.find("status");
    if (status == j.end() || !status->is_string())
      return R::failure(detail::line_error(path, n, "\"cells\" without a string \"status\""));
    if (status->get<std::string>() != "ok")
      continue;
    if (!cells->is_array())
      return R::failure(detail::line_error(path, n, "\"cells\" is not an array"));
    PathLine p;
    p.line = n;
    std::size_t arity = 0;
    for (std::size_t k = 0; k < cells->size(); ++k) {
      Cell c;
      std::size_t a = 0;
      if (!to_cell((*cells)[k], c, a)) {
        return R::failure(detail::line_error(
            path, n, "cell " + std::to_string(k) + " is not [x, y] or [x, y, z] integers"));
      }
      if (arity != 0 && a != arity) {
        return R::failure(detail::line_error(
            path, n, "cells mix [x, y] and [x, y, z] (cell " + std::to_string(k) + ")"));
      }
      arity = a;
      p.cells.push_back(c);
    }
    p.three_d = arity == 3;
    p.cost = number_or_nan(j, "cost");
    p.length_m = number_or_nan(j, "length_m");
    if (const auto q = j.find("query");
        q != j.end() && q->is_number_integer() && q->get<std::int64_t>() >= 0)
      p.query = q->get<std::int64_t>();
    if (const auto st = j.find("stage"); st != j.end() && !st->is_null()) {
      if (!st->is_number_integer() || st->get<std::int64_t>() < 0 ||
          st->get<std::int64_t>() > 1'000'000)
        return R::failure(
            detail::line_error(path, n, "\"stage\" is not an integer from 0 to 1000000"));
      p.stage = st->get<std::int64_t>();
    }
    if (const auto sm = j.find("smoothed"); sm != j.end()) {
      if (std::string why = read_smoothed(*sm, arity, p); !why.empty())
        return R::failure(detail::line_error(path, n, why));
    }
    paths.push_back(std::move(p));
  }
  return paths;
}

}  // namespace

namespace detail {

Result<std::vector<PathLine>> parse_path_lines(std::string_view text, const std::string& name) {
  return guarded<std::vector<PathLine>>(name, [&] { return parse_unguarded(text, name); });
}

}  // namespace detail

Result<std::vector<PathLine>> read_path_lines(const std::string& path) {
  using R = Result<std::vector<PathLine>>;
  return detail::guarded<std::vector<PathLine>>(path, [&]() -> R {
    Result<std::string> text = detail::read_file(path);
    if (!text)
      return R::failure(text.error());
    return detail::parse_path_lines(text.value(), path);
  });
}

}  // namespace dsp::io
