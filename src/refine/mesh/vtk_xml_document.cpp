#include "refine/mesh/vtk_xml_document.h"

#include <cctype>

#include "refine/mesh/mesh_read_detail.h"

namespace refine::vtk_xml {

using mesh_read_detail::bad;

// The elements up to the appended data, with where each DataArray sits.
Document scan(const std::string& path, const std::string& text) {
  Document doc;
  std::vector<std::string> open;  // element names from the root
  // How many of each element that places an array are open: looked up per array, where a walk
  // up a deeply nested file's stack would make the scan quadratic.
  std::map<std::string, int> open_count;
  // Per open Piece, whether it is a PolyData's (in doc.pieces): arrays go to that one only.
  std::vector<char> piece_is_polydata;
  std::size_t pos = 0;
  auto in = [&](const char* name) { return open_count[name] > 0; };
  auto skip_space = [&] {
    while (pos < text.size() && std::isspace(static_cast<unsigned char>(text[pos]))) ++pos;
  };
  while ((pos = text.find('<', pos)) != std::string::npos) {
    if (text.compare(pos, 4, "<!--") == 0 || text.compare(pos, 2, "<?") == 0) {
      const bool comment = text[pos + 1] == '!';
      const std::size_t end = text.find(comment ? "-->" : "?>", pos);
      if (end == std::string::npos) bad(path, "an XML comment or declaration never ends");
      pos = end + 2;
      continue;
    }
    ++pos;
    const bool closing = pos < text.size() && text[pos] == '/';
    if (closing) ++pos;
    const std::size_t name_begin = pos;
    while (pos < text.size() && (std::isalnum(static_cast<unsigned char>(text[pos])) ||
                                 text[pos] == '_' || text[pos] == ':'))
      ++pos;
    const std::string name = text.substr(name_begin, pos - name_begin);
    if (name.empty()) bad(path, "'<' that starts no XML element at byte " + std::to_string(pos));
    Attributes attributes;
    bool empty_element = false;
    while (true) {
      skip_space();
      if (pos >= text.size()) bad(path, "XML element <" + name + "> never ends (truncated?)");
      if (text[pos] == '>') break;
      if (text.compare(pos, 2, "/>") == 0) {
        empty_element = true;
        ++pos;
        break;
      }
      const std::size_t key_begin = pos;
      while (pos < text.size() && text[pos] != '=' &&
             !std::isspace(static_cast<unsigned char>(text[pos])) && text[pos] != '>')
        ++pos;
      const std::string key = text.substr(key_begin, pos - key_begin);
      skip_space();
      if (pos >= text.size() || text[pos] != '=')
        bad(path, "XML attribute '" + key + "' of <" + name + "> has no value");
      ++pos;
      skip_space();
      const char quote = pos < text.size() ? text[pos] : '\0';
      const std::size_t end =
          quote == '"' || quote == '\'' ? text.find(quote, pos + 1) : std::string::npos;
      if (end == std::string::npos)
        bad(path, "XML attribute '" + key + "' of <" + name + "> has no quoted value");
      attributes[key] = text.substr(pos + 1, end - pos - 1);
      pos = end + 1;
    }
    ++pos;  // past '>'
    if (closing) {
      if (open.empty() || open.back() != name)
        bad(path, "XML element </" + name + "> closes " +
                      (open.empty() ? std::string("nothing") : "<" + open.back() + ">"));
      --open_count[name];
      open.pop_back();
      if (name == "Piece") piece_is_polydata.pop_back();
      continue;
    }
    if (name == "VTKFile") doc.vtk_file = true, doc.file = attributes;
    if (name == "Piece" && in("PolyData")) doc.pieces.push_back({attributes, {}, {}, {}});
    if (name == "Piece" && !empty_element) piece_is_polydata.push_back(in("PolyData"));
    if (name == "AppendedData") {
      // The XML ends here but for the closing tags: only the root may still be open.
      if (open.size() != 1 || open.front() != "VTKFile")
        bad(path, "<AppendedData> inside <" +
                      (open.empty() ? std::string("nothing") : open.back()) +
                      ">, an element not closed before it");
      const std::size_t mark = text.find('_', pos);
      if (mark == std::string::npos) bad(path, "<AppendedData> has no '_' before its data");
      doc.appended = std::string_view(text).substr(mark + 1);
      doc.appended_encoding = attributes.count("encoding") ? attributes["encoding"] : "raw";
      return doc;
    }
    // VTK writes string arrays (the field data's SPACE) as <Array>.
    if (name == "DataArray" || name == "Array") {
      const std::size_t next = std::min(text.find('<', pos), text.size());
      DataArray a{attributes, empty_element ? std::string_view()
                                            : std::string_view(text).substr(pos, next - pos)};
      if (in("FieldData")) doc.field.push_back(a);
      const bool in_polydata_piece = !piece_is_polydata.empty() && piece_is_polydata.back();
      if (in_polydata_piece && !in("PointData") && !in("CellData")) {
        if (in("Points")) doc.pieces.back().points.push_back(a);
        if (in("Polys")) doc.pieces.back().polys.push_back(a);
        if (in("Strips")) doc.pieces.back().strips.push_back(a);
      }
    }
    if (!empty_element) {
      open.push_back(name);
      ++open_count[name];
    }
  }
  // Without appended data the file is all XML: a cut one leaves elements open.
  if (!open.empty()) bad(path, "<" + open.back() + "> is never closed (truncated?)");
  return doc;
}

}  // namespace refine::vtk_xml
