#pragma once
// Text helpers shared by the QC pages: escaping, inline images, numbers, the page frame.
#include <cstdint>
#include <string>
#include <vector>

namespace refine {

// `s` with &, <, >, " and ' replaced by entities: safe in element text and attribute values.
std::string html_escape(const std::string& s);
std::string base64(const std::string& bytes);
// A self-contained <img> (the PNG inline as a data: URI). `pixelated`: shown with nearest-
// neighbour pixels when scaled; a display width of 0 leaves the size to the PNG; `attributes`
// are added as they are.
std::string png_img(const std::string& png, int display_width, int display_height,
                    const std::string& alt, bool pixelated, const std::string& attributes = "");
// `v` with `digits` significant digits; "-" when not finite.
std::string format_number(double v, int digits = 4);
// The frame of a QC page: doctype, title, the shared style sheet, then `body`.
std::string html_page(const std::string& title, const std::string& extra_css,
                      const std::string& body);

}  // namespace refine
