// The files the HTML page is made of, built into dsp::io from src/io/html/ and
// third_party/three/ by cmake/embed_files.cmake (html_assets.cpp in the build tree). Private to
// dsp::io.
#pragma once

#include <string_view>

namespace dsp::io::detail {

/// three.js as npm's three@0.159.0 ships build/three.min.js (third_party/three; MIT licence).
extern const std::string_view kThreeJs;
inline constexpr std::string_view kThreeVersion = "r159 (npm three@0.159.0)";
/// The viewer (src/io/html/viewer.js), its style sheet (viewer.css) and the body's elements
/// (viewer.html).
extern const std::string_view kViewerJs;
extern const std::string_view kViewerCss;
extern const std::string_view kViewerBody;

}  // namespace dsp::io::detail
