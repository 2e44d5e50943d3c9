// One libFuzzer target per reader (tests/fuzz/CMakeLists.txt): the input is written to a file
// with the reader's extension and read. refine-mesh's own errors (InvalidInput, IoError) are
// the expected outcome of a malformed file; a crash, a sanitizer report, a hang or any other
// exception is a finding.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "refine/core/errors.h"
#include "refine/core/log.h"
#ifdef FUZZ_VOLUME
#include "refine/volume/header_check.h"
#include "refine/volume/nrrd_ascii.h"
#else
#include "refine/mesh/mesh_io.h"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string dir = [] {
    refine::logger()->set_level(spdlog::level::off);
    const auto d = std::filesystem::temp_directory_path() /
                   ("refine-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d.string();
  }();
  std::string ext = FUZZ_EXTENSION;
  if (ext == ".nii" && size >= 2 && data[0] == 0x1f && data[1] == 0x8b) ext = ".nii.gz";
  const std::string path = dir + "/input" + ext;
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
#ifdef FUZZ_VOLUME
    refine::VolumeReadOptions options;
    options.max_voxels = 1 << 20;  // keeps each run fast; the checks scale with it
    if (const auto ascii = refine::check_volume_header(path, options))
      refine::read_nrrd_ascii(*ascii);
#else
    refine::read_mesh(path);
#endif
  } catch (const refine::InvalidInput&) {
  } catch (const refine::IoError&) {
  }
  return 0;
}
