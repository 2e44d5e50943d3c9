#pragma once
// Reading and writing volumes. The implementations (volume_io_itk.cpp, volume_write_itk.cpp)
// are the only translation units that include ITK; everything else sees refine::Volume.
#include <cstdint>
#include <string>

#include "refine/volume/volume.h"

namespace refine {

struct VolumeReadOptions {
  // Refuse headers claiming more voxels than this (2^30 = 1.07e9 voxels, 2.1 GB as 16-bit):
  // a guard against corrupt or hostile headers, not a limit of the method.
  std::uint64_t max_voxels = std::uint64_t{1} << 30;
  // A detached header's data file (NRRD `data file`, MetaImage `ElementDataFile`) must lie
  // in the header's directory or below it (symbolic links resolved), so that a header cannot
  // make refine-mesh read /etc/passwd or another user's files; this lifts that rule.
  bool allow_data_file_anywhere = false;
};

// Reads NRRD (.nrrd/.nhdr), NIfTI-1 (.nii/.nii.gz), MetaImage (.mha/.mhd) or a DICOM series
// directory with spacing, origin and direction kept. Voxels stay in the type the IO delivers
// when it is float, 16- or 8-bit (rescaled NIfTI arrives as float, rescaled DICOM in the type
// GDCM rescales into); other types (32-bit integers, double, ASCII NRRD) become float.
// Throws InvalidInput or IoError with the path and the problem.
Volume read_volume(const std::string& path, const VolumeReadOptions& options = {});

// Writes a single-file volume (.nrrd, .nii, .nii.gz, .mha) as Float32 or Int16 (others:
// InvalidParameter) through a temporary file that is renamed onto `path` only after ITK
// reports success. A volume already stored in `type` is written without a copy.
void write_volume(const Volume& volume, const std::string& path,
                  VoxelType type = VoxelType::Float32);

// RescaleSlope / RescaleIntercept for write_dicom_series: the slices store
// (value - intercept) / slope, and readers apply value = slope * stored + intercept.
struct DicomRescale {
  double slope = 1, intercept = 0;
};

// Writes one 16-bit CT slice per file (slice00000.dcm, ...) into `directory` (created if
// missing) with ImagePositionPatient / ImageOrientationPatient per slice, values rounded.
// For tests and phantoms; DICOM cannot hold a left-handed direction matrix (InvalidInput).
void write_dicom_series(const Volume& volume, const std::string& directory,
                        const DicomRescale& rescale = {});

}  // namespace refine
