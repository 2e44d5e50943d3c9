#pragma once
// The typed failures of refine-mesh. Library code throws them; only main() maps them to exit
// codes (see apps/refine-mesh/main.cpp and the README).
#include <stdexcept>
#include <string>

namespace refine {

// The input is readable but not acceptable (wrong dimension, non-manifold mesh, NaN voxels).
struct InvalidInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// A file could not be opened, read or written.
struct IoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// A parameter is outside its documented range.
struct InvalidParameter : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// A computation produced something impossible (a NaN position): a bug or a degenerate case.
struct NumericalError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace refine
