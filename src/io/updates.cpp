#include "dsp/io/updates.hpp"

#include <cstdint>
#include <limits>
#include <optional>
#include <sstream>

#include "text_util.hpp"

namespace dsp::io {
namespace {

using Batches = std::vector<UpdateBatch>;

std::optional<CellState> state_named(std::string_view s) {
  if (s == "free")
    return CellState::free;
  if (s == "unknown")
    return CellState::unknown;
  if (s == "occupied")
    return CellState::occupied;
  return std::nullopt;
}

}  // namespace

Result<Batches> parse_updates(std::string_view text, const std::string& name,
                              const GridGeometry& geometry) {
  return detail::guarded<Batches>(name, [&]() -> Result<Batches> {
    const bool three_d = !geometry.is_2d();
    const std::size_t arity = three_d ? 4 : 3;
    Batches batches;
    UpdateBatch current;
    bool open = false;  // a batch has begun (a change or a separator was seen)
    detail::LineCursor lines(text);
    std::string_view line;
    while (lines.next(line)) {
      const std::size_t n = lines.line_number();
      const std::string_view content = detail::trim(line);
      if (content.empty() || content.front() == '#')
        continue;
      if (content == "---") {
        batches.push_back(std::move(current));
        current.clear();
        open = false;
        continue;
      }
      const std::vector<std::string_view> fields = detail::split_fields(content);
      if (fields.size() != arity) {
        return Result<Batches>::failure(
            detail::line_error(name, n,
                               std::string("expected '") + (three_d ? "x y z state" : "x y state") +
                                   "' on this " + (three_d ? "3D" : "2D") + " map, or '---', got " +
                                   std::to_string(fields.size()) + " fields"));
      }
      std::int32_t v[3] = {0, 0, 0};
      static constexpr const char* kNames[3] = {"x", "y", "z"};
      const std::int32_t sizes[3] = {geometry.size_x, geometry.size_y, geometry.size_z};
      for (std::size_t i = 0; i + 1 < arity; ++i) {
        const std::optional<std::int64_t> c = detail::parse_int(fields[i]);
        if (!c) {
          return Result<Batches>::failure(detail::line_error(name, n,
                                                             std::string(kNames[i]) + " " +
                                                                 detail::quote(fields[i]) +
                                                                 " is not an integer cell index"));
        }
        if (*c < 0 || *c >= sizes[i]) {
          std::ostringstream os;
          os << kNames[i] << " = " << *c << " is outside the map (0 <= " << kNames[i] << " < "
             << sizes[i] << ")";
          return Result<Batches>::failure(detail::line_error(name, n, os.str()));
        }
        v[i] = static_cast<std::int32_t>(*c);
      }
      const std::optional<CellState> s = state_named(fields[arity - 1]);
      if (!s) {
        return Result<Batches>::failure(
            detail::line_error(name, n,
                               "state " + detail::quote(fields[arity - 1]) +
                                   " is not one of 'free', 'unknown', 'occupied'"));
      }
      current.push_back(CellUpdate{Cell{v[0], v[1], v[2]}, *s});
      open = true;
    }
    if (open)
      batches.push_back(std::move(current));
    return batches;
  });
}

Result<Batches> read_updates(const std::string& path, const GridGeometry& geometry) {
  return detail::guarded<Batches>(path, [&]() -> Result<Batches> {
    Result<std::string> text = detail::read_file(path);
    if (!text)
      return Result<Batches>::failure(text.error());
    return parse_updates(text.value(), path, geometry);
  });
}

}  // namespace dsp::io
