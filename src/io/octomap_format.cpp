#include "octomap_format.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <istream>
#include <streambuf>

#include "text_util.hpp"

namespace dsp::io::detail::octomap_format {

namespace {

/// A read-only stream buffer over bytes it does not own, so the header is parsed with the same
/// stream operations liboctomap uses without copying the file. Supports tellg().
class ViewBuffer : public std::streambuf {
 public:
  explicit ViewBuffer(std::string_view bytes) {
    // The get area is never written through: no putback of a different character is possible
    // (pbackfail() keeps its default, failing).
    char* begin = const_cast<char*>(bytes.data());
    setg(begin, begin, begin + bytes.size());
  }

 protected:
  pos_type seekoff(off_type off, std::ios_base::seekdir dir,
                   std::ios_base::openmode which) override {
    if ((which & std::ios_base::in) == 0) {
      return pos_type(off_type(-1));
    }
    off_type base = 0;
    if (dir == std::ios_base::cur) {
      base = gptr() - eback();
    } else if (dir == std::ios_base::end) {
      base = egptr() - eback();
    }
    const off_type target = base + off;
    if (target < 0 || target > egptr() - eback()) {
      return pos_type(off_type(-1));
    }
    setg(eback(), eback() + target, egptr());
    return pos_type(target);
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
    return seekoff(off_type(pos), std::ios_base::beg, which);
  }
};

/// Skips to just after the next '\n', as liboctomap does.
void skip_line(std::istream& in) {
  int c = 0;
  do {
    c = in.get();
  } while (in.good() && c != '\n');
}

/// Parses the keyword lines after the first line exactly as liboctomap's
/// AbstractOcTree::readHeader does (same stream operations on the same bytes), so a header
/// accepted here is accepted there, with the same values.
std::optional<std::string> parse_keywords(std::istream& in, std::size_t total, Header& header) {
  bool data_seen = false;
  std::string token;
  while (in.good() && !data_seen) {
    in >> token;
    if (token == "data") {
      data_seen = true;
      skip_line(in);
    } else if (token.starts_with('#')) {
      skip_line(in);
    } else if (token == "id") {
      in >> header.id;
    } else if (token == "res") {
      in >> header.resolution;
    } else if (token == "size") {
      in >> header.size;
    } else {
      skip_line(in);  // liboctomap warns and skips unknown keywords
    }
  }
  if (!data_seen) {
    return "the header has no 'data' line (truncated or corrupt header)";
  }
  if (header.id.empty()) {
    return "the header has no 'id' line naming the tree type";
  }
  const std::streampos pos = in.good() ? in.tellg() : std::streampos(-1);
  header.data_offset = pos < 0 ? total : static_cast<std::size_t>(pos);
  return std::nullopt;
}

}  // namespace

std::optional<std::string> parse_header(std::string_view bytes, Header& header) {
  ViewBuffer buffer(bytes);
  std::istream in(&buffer);
  std::string first_line;
  std::getline(in, first_line);
  if (first_line.starts_with(kBinaryFirstLine)) {
    header.encoding = Encoding::binary;
    if (auto error = parse_keywords(in, bytes.size(), header)) {
      return error;
    }
  } else if (first_line.starts_with(kFullFirstLine)) {
    header.encoding = Encoding::full;
    if (auto error = parse_keywords(in, bytes.size(), header)) {
      return error;
    }
  } else {
    // liboctomap's readBinary() falls back to the binary layout of OctoMap < 1.0.
    std::int32_t tree_type = 0;
    constexpr std::size_t kLegacyHeaderBytes = sizeof(std::int32_t) + sizeof(double) + 4;
    if (bytes.size() >= kLegacyHeaderBytes) {
      std::memcpy(&tree_type, bytes.data(), 4);
    }
    if (tree_type != 3) {
      if (bytes.empty()) {
        return "empty file (not an OctoMap file)";
      }
      return "not an OctoMap file (the first line is " + quote(strip_cr(first_line)) +
             ", expected '" + std::string(kBinaryFirstLine) + "' or '" +
             std::string(kFullFirstLine) + "')";
    }
    std::uint32_t size = 0;
    std::memcpy(&header.resolution, bytes.data() + 4, sizeof(double));
    std::memcpy(&size, bytes.data() + 4 + sizeof(double), 4);
    header.encoding = Encoding::binary;
    header.size = size;
    header.data_offset = kLegacyHeaderBytes;
  }
  if (!(std::isfinite(header.resolution) && header.resolution > 0.0)) {
    return "invalid resolution in the header (must be a positive number)";
  }
  return std::nullopt;
}

std::optional<std::size_t> full_payload_bytes(std::string_view id) {
  if (id == "OcTree" || id == "1" || id == "OcTreeStamped") {
    return sizeof(float);  // log-odds only
  }
  if (id == "ColorOcTree") {
    return sizeof(float) + 3;  // log-odds, then red, green, blue
  }
  return std::nullopt;
}

}  // namespace dsp::io::detail::octomap_format
