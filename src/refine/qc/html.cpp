#include "refine/qc/html.h"

#include <cmath>
#include <cstdio>

namespace refine {

std::string html_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  return out;
}

std::string base64(const std::string& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v =
        (unsigned char)in[i] << 16 | (unsigned char)in[i + 1] << 8 | (unsigned char)in[i + 2];
    out += {k[v >> 18], k[(v >> 12) & 63], k[(v >> 6) & 63], k[v & 63]};
  }
  if (i + 1 == in.size()) {
    const unsigned v = (unsigned char)in[i] << 16;
    out += {k[v >> 18], k[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == in.size()) {
    const unsigned v = (unsigned char)in[i] << 16 | (unsigned char)in[i + 1] << 8;
    out += {k[v >> 18], k[(v >> 12) & 63], k[(v >> 6) & 63], '='};
  }
  return out;
}

std::string png_img(const std::string& png, int display_width, int display_height,
                    const std::string& alt, bool pixelated, const std::string& attributes) {
  const std::string size = display_width > 0
                               ? "width=\"" + std::to_string(display_width) + "\" height=\"" +
                                     std::to_string(display_height) + "\" "
                               : "";
  return "<img " + size + "alt=\"" + html_escape(alt) + "\"" +
         (pixelated ? " class=\"pixelated\"" : "") + (attributes.empty() ? "" : " ") + attributes +
         " src=\"data:image/png;base64," + base64(png) + "\">";
}

std::string format_number(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string html_page(const std::string& title, const std::string& extra_css,
                      const std::string& body) {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
         html_escape(title) +
         "</title>\n<style>\n"
         "body { font-family: sans-serif; margin: 1.5em; color: #202020; }\n"
         "table { border-collapse: collapse; font-size: 0.9em; }\n"
         "th, td { border: 1px solid #c0c0c0; padding: 2px 6px; text-align: right; }\n"
         "th { background: #eeeeee; }\n"
         "td.text, th.text { text-align: left; }\n"
         "img.pixelated { image-rendering: pixelated; }\n"
         "figure { display: inline-block; margin: 0 1em 1em 0; vertical-align: top; }\n"
         "figcaption { font-size: 0.85em; max-width: 640px; }\n"
         ".status-ok { color: #106010; } .status-failed { color: #b00000; }\n"
         "tr.failed td { background: #ffe0e0; }\n" +
         extra_css + "</style>\n</head>\n<body>\n" + body + "</body>\n</html>\n";
}

}  // namespace refine
