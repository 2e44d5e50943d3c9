#pragma once
// A minimal 8-bit greyscale PNG encoder (zlib for the deflate stream and the checksums), for
// the QC pictures; no image library needed.
#include <cstdint>
#include <string>
#include <vector>

namespace refine {

// `pixels` row-major, width * height bytes. Returns the PNG file's bytes.
std::string encode_png_grey(const std::vector<std::uint8_t>& pixels, int width, int height);

}  // namespace refine
