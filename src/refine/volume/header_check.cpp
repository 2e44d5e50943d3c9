#include "refine/volume/header_check.h"

#include <filesystem>

#include "refine/core/errors.h"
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

void check_volume_header(const std::string& path, std::uint64_t max_voxels) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(path + ": no such file or directory");
  switch (volume_format_of(path)) {
    case VolumeFormat::Nrrd:
      check_nrrd(path, max_voxels);
      break;
    case VolumeFormat::Nifti:
      check_nifti(path, max_voxels);
      break;
    case VolumeFormat::MetaImage:
      check_metaimage(path, max_voxels);
      break;
    case VolumeFormat::DicomDirectory:
      break;  // checked through GDCM's own parsing
  }
}

}  // namespace refine
