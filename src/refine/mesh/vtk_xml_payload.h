#pragma once
// The bytes of one DataArray of a VTK XML file (mesh_read_vtp.cpp), in any encoding
// vtkXMLWriter has: inline base64 ("binary"), appended raw or base64, each uncompressed or in
// zlib blocks (vtkZLibDataCompressor), with a UInt32 or UInt64 header in either byte order.
// Every size a header claims is checked against what the file holds, and a compressed array
// against the size its element counts give, before anything is allocated or inflated.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace refine::vtk_xml {

struct Encoding {
  bool big_endian = false;
  int header_bytes = 4;     // header_type UInt32 or UInt64
  bool compressed = false;  // vtkZLibDataCompressor
};

// Where an array's payload starts and how it is encoded there: base64 text (inline binary, or
// appended with encoding="base64") or raw bytes (appended, encoding="raw"). `data` runs to the
// end of what may be read.
struct Payload {
  std::string_view data;
  bool base64 = true;
};

// The array's uncompressed bytes. `expected` > 0: the size its element counts give, which the
// header must claim; 0: any size up to `max_bytes`. Throws InvalidInput naming `path` and
// `what` (the array) on a short, corrupt or inconsistent payload.
std::string payload_bytes(const std::string& path, const std::string& what, const Payload& payload,
                          const Encoding& encoding, std::size_t expected,
                          std::size_t max_bytes = 0);

}  // namespace refine::vtk_xml
