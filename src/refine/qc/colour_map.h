#pragma once
// Colour maps for the QC pictures, and their legend as inline SVG.
#include <array>
#include <cstdint>
#include <string>

namespace refine {

using Rgb = std::array<std::uint8_t, 3>;

enum class ColourMap {
  Diverging,   // blue - white - red: signed values around 0 (edge fit)
  Sequential,  // dark blue - green - yellow (viridis-like): 0 to 1 measures (q_area)
};

// `t` in [0, 1] (clamped); NaN maps to mid grey.
Rgb colour_of(ColourMap map, double t);
// A horizontal colour bar from `lo` to `hi` with its label.
std::string colour_bar_svg(ColourMap map, double lo, double hi, const std::string& label);

}  // namespace refine
