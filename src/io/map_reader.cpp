// read_map: picks the reader from the file extension.
#include "dsp/io/map_reader.hpp"

#include <string>

#include "text_util.hpp"

namespace dsp::io {

Result<OccupancyGrid> read_map(const std::string& path, const ReadOptions& options) {
  return detail::guarded<OccupancyGrid>(path, [&]() -> Result<OccupancyGrid> {
    const std::string ext = detail::lower_extension(path);
    if (ext == ".map") {
      return read_movingai_map(path, options);
    }
    if (ext == ".3dmap") {
      return read_movingai_3dmap(path, options);
    }
    if (ext == ".yaml" || ext == ".yml") {
      return read_ros_map(path, options);
    }
    if (ext == ".bt" || ext == ".ot") {
      return read_octomap(path, options);
    }
    return Result<OccupancyGrid>::failure(detail::file_error(
        path, "unsupported map format " +
                  (ext.empty() ? std::string("(no extension)") : detail::quote(ext)) +
                  " (supported: .map, .3dmap, .yaml, .yml, .bt, .ot)"));
  });
}

}  // namespace dsp::io
