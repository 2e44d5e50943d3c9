#pragma once
// PNG encoding for the QC pictures, by libpng.
#include <cstdint>
#include <string>
#include <vector>

namespace refine {

// `pixels` row-major, width * height * channels bytes; channels 1 (grey) or 3 (RGB).
// Returns the PNG file's bytes.
std::string encode_png(const std::vector<std::uint8_t>& pixels, int width, int height,
                       int channels);

}  // namespace refine
