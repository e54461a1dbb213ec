// Private helpers shared by the readers in src/io: file loading, line iteration, strict number
// parsing and the formatting of one-line error messages. Not installed, not part of dsp::io's API.
#pragma once

#include <cstddef>
#include <cstdint>
#include <exception>
#include <new>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dsp/io/map_reader.hpp"
#include "dsp/io/result.hpp"

namespace dsp::io::detail {

/// Largest file read_file() loads into memory.
inline constexpr std::uintmax_t kMaxFileBytes = std::uintmax_t{1} << 32;

/// The extension of the last path component, lower-cased, with its dot (".map"); empty when the
/// file name has none. "dir.d/file" has none; ".bashrc" has none.
[[nodiscard]] std::string lower_extension(const std::string& path);

/// `s` without leading and trailing spaces, tabs, '\r', '\n', '\v' and '\f'.
[[nodiscard]] std::string_view trim(std::string_view s);

/// `s` without one trailing '\r' (the rest of a CRLF line end).
[[nodiscard]] std::string_view strip_cr(std::string_view s);

/// Splits on runs of spaces and tabs; empty fields are never produced.
[[nodiscard]] std::vector<std::string_view> split_fields(std::string_view line);

/// The whole of `s` as a decimal integer (optional leading '-', no '+', no spaces), or nullopt
/// when `s` is empty, has other characters or does not fit in 64 bits.
[[nodiscard]] std::optional<std::int64_t> parse_int(std::string_view s);

/// parse_int() restricted to [lo, hi].
[[nodiscard]] std::optional<std::int64_t> parse_int_in(std::string_view s, std::int64_t lo,
                                                       std::int64_t hi);

/// The whole of `s` as a finite decimal floating-point number ("1", "-0.5", "2.5e-3", ".5"), or
/// nullopt. "inf", "nan", a leading '+' and trailing characters are rejected.
[[nodiscard]] std::optional<double> parse_double(std::string_view s);

/// Why a grid of x * y * z cells cannot be built, or nullopt when it can. Precondition: every
/// factor is in [1, INT32_MAX]. A grid is refused when it needs more than
/// options.max_grid_bytes bytes (one per cell), or when GridGeometry::valid() would reject its
/// size. The text reads "<declared> X x Y [x Z] <unit> (N bytes as a grid), more than the limit
/// of L bytes", e.g. declared = "the header declares", unit = "cells"; the Z is shown when
/// `three_d`.
[[nodiscard]] std::optional<std::string> grid_size_problem(std::string_view declared,
                                                           std::string_view unit, std::int64_t x,
                                                           std::int64_t y, std::int64_t z,
                                                           bool three_d,
                                                           const ReadOptions& options);

/// The whole content of a regular file (binary, unmodified), or an error "path: ..." saying why
/// it could not be read (missing, a directory, unreadable, larger than kMaxFileBytes).
[[nodiscard]] Result<std::string> read_file(const std::string& path);

/// `token` in single quotes for an error message: at most 40 characters (then "..."), control
/// and non-ASCII bytes written as \xNN, so the message stays on one line.
[[nodiscard]] std::string quote(std::string_view token);

/// `s` with every control character (newlines included) replaced by a space.
[[nodiscard]] std::string single_line(std::string_view s);

/// "path: what".
[[nodiscard]] std::string file_error(const std::string& path, std::string_view what);

/// "path: line N: what".
[[nodiscard]] std::string line_error(const std::string& path, std::size_t line,
                                     std::string_view what);

/// Iterates over the lines of a text held in memory. A line ends at '\n'; a '\r' just before it
/// is dropped, so LF and CRLF files read alike. A last line without a terminator is returned; a
/// terminator at the very end does not start another (empty) line.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : text_(text) {}

  /// Stores the next line in `line` and returns true, or returns false at the end of the text.
  bool next(std::string_view& line);
  /// 1-based number of the line last returned by next() (0 before the first call).
  [[nodiscard]] std::size_t line_number() const { return line_number_; }
  /// The text after the line last returned.
  [[nodiscard]] std::string_view rest() const { return text_.substr(pos_); }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_number_ = 0;
};

/// Runs `body` (which returns a Result<T>) and turns any exception escaping it into an error
/// naming `path`, so that no reader throws: std::bad_alloc becomes "out of memory".
template <class T, class Body>
[[nodiscard]] Result<T> guarded(const std::string& path, Body&& body) {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return Result<T>::failure(file_error(path, "out of memory while reading"));
  } catch (const std::exception& e) {
    return Result<T>::failure(file_error(path, single_line(e.what())));
  } catch (...) {
    return Result<T>::failure(file_error(path, "unexpected error while reading"));
  }
}

}  // namespace dsp::io::detail
