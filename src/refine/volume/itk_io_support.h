#pragma once
// What the two ITK translation units (volume_io_itk.cpp, volume_write_itk.cpp) share. No ITK
// header here: the exception type is only named.
#include <string>

namespace itk {
class ExceptionObject;
}

namespace refine {

// Explicit registration: only the formats we document, without ITK's CMake-generated manager.
// ITK's and GDCM's warnings (e.g. "No Series were found") go straight to stderr in their own
// format; every problem we act on reaches the user as our own one-line error instead.
void register_io_factories();

// ITK's descriptions span lines and start with the object's address; keep one line.
std::string first_line(const itk::ExceptionObject& e);

}  // namespace refine
