#pragma once
// SHA-256 (FIPS 180-4) for the report's provenance: which exact inputs made a mesh.
#include <cstdint>
#include <string>

namespace refine {

// `use_cpu_extensions` false: the portable rounds even where the CPU has SHA instructions
// (the tests compare both).
std::string sha256_hex(const std::string& bytes, bool use_cpu_extensions = true);

// A file's digest; for a directory (a DICOM series) the digest of its sorted file names and
// their digests. `bytes` receives the total size. Throws IoError when unreadable.
std::string sha256_of_path(const std::string& path, std::uint64_t* bytes = nullptr);

}  // namespace refine
