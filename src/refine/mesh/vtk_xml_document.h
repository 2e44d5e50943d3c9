#pragma once
// The structure of a VTK XML PolyData file (mesh_read_vtp.cpp): its root's attributes, the
// arrays of each piece's Points, Polys and Strips and of its FieldData, and where appended
// data starts. A small scanner of the XML up to the appended data, which may hold any bytes:
// enough of XML for what vtkXMLWriter writes (elements, quoted attributes, comments and
// declarations), every element checked to close as it opened.
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace refine::vtk_xml {

using Attributes = std::map<std::string, std::string>;

// An attribute's value; empty where the element has none.
inline std::string attribute(const Attributes& a, const std::string& key) {
  const auto it = a.find(key);
  return it == a.end() ? std::string() : it->second;
}

struct DataArray {
  Attributes attributes;
  std::string_view content;  // between the start tag and the next tag
  std::string get(const std::string& key) const { return attribute(attributes, key); }
};

struct Piece {
  Attributes attributes;
  std::vector<DataArray> points, polys, strips;
};

struct Document {
  bool vtk_file = false;  // a VTKFile element was seen
  Attributes file;        // its attributes
  std::vector<Piece> pieces;
  std::vector<DataArray> field;              // FieldData arrays
  std::optional<std::string_view> appended;  // after AppendedData's '_'
  std::string appended_encoding;
};

// Throws InvalidInput naming `path` where the XML is malformed or, without appended data,
// cut short. The document's views point into `text`.
Document scan(const std::string& path, const std::string& text);

}  // namespace refine::vtk_xml
