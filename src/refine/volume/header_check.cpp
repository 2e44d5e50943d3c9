#include "refine/volume/header_check.h"

#include <filesystem>

#include "refine/core/errors.h"
#include "refine/core/input_file.h"
#include "refine/volume/header_check_detail.h"

namespace fs = std::filesystem;

namespace refine {

using namespace header_check_detail;

VolumeFormat volume_format_of(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return VolumeFormat::DicomDirectory;
  if (ends_with(path, ".nrrd") || ends_with(path, ".nhdr")) return VolumeFormat::Nrrd;
  if (ends_with(path, ".nii") || ends_with(path, ".nii.gz")) return VolumeFormat::Nifti;
  if (ends_with(path, ".mha") || ends_with(path, ".mhd")) return VolumeFormat::MetaImage;
  throw InvalidInput(path +
                     ": unsupported volume format (use .nrrd, .nhdr, .nii, .nii.gz, .mha, "
                     ".mhd or a DICOM series directory)");
}

std::optional<NrrdAsciiData> check_volume_header(const std::string& path,
                                                 const VolumeReadOptions& options) {
  const std::string kind = non_regular_kind(path);  // throws if missing
  if (!kind.empty() && kind != "a directory")
    throw IoError(path + ": is " + kind + ", not a regular file");
  const VolumeFormat format = volume_format_of(path);
  if (format == VolumeFormat::DicomDirectory) {
    // GDCM opens every entry; a FIFO among them would block it. A link to nothing is refused
    // too, not skipped: it is most likely a slice that went missing.
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(path, ec)) {
      std::error_code link_ec;
      if (entry.is_symlink(link_ec) && !fs::exists(entry.path(), link_ec))
        throw IoError(path + ": DICOM directory holds '" + entry.path().filename().string() +
                      "', a symbolic link to nothing (a missing slice?)");
      const std::string k = non_regular_kind(entry.path().string());
      if (!k.empty() && k != "a directory")
        throw IoError(path + ": DICOM directory holds '" + entry.path().filename().string() +
                      "', which is " + k + ", not a regular file");
    }
    if (ec) throw IoError(path + ": cannot list the directory: " + ec.message());
    return std::nullopt;  // the slices are checked through GDCM's own parsing
  }
  switch (format) {
    case VolumeFormat::Nrrd:
      return check_nrrd(path, options);
    case VolumeFormat::Nifti:
      check_nifti(path, options);
      break;
    case VolumeFormat::MetaImage:
      check_metaimage(path, options);
      break;
    case VolumeFormat::DicomDirectory:
      break;
  }
  return std::nullopt;
}

}  // namespace refine
