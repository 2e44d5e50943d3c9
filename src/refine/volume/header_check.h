#pragma once
// Checks of volume file headers made before ITK sees the file. Debian's ITK 5.2 aborts, loops
// forever, allocates gigabytes or reads zero-filled voxels on some malformed headers (see the
// README), so we parse the few fields that matter ourselves and refuse such files with a
// message naming the file and the field.
#include <cstdint>
#include <optional>
#include <string>

#include "refine/volume/nrrd_ascii.h"
#include "refine/volume/volume_io.h"

namespace refine {

enum class VolumeFormat { Nrrd, Nifti, MetaImage, DicomDirectory };

// The format implied by the path (a directory is a DICOM series); throws InvalidInput for an
// extension refine-mesh does not read.
VolumeFormat volume_format_of(const std::string& path);

// Throws InvalidInput or IoError unless the path is a regular file (or a directory for DICOM)
// whose header describes one 3D scalar volume of at most `options.max_voxels` voxels with
// finite geometry, any detached data file is a regular file in the header's directory tree
// (unless `options.allow_data_file_anywhere`), and the data (compressed streams intact)
// covers it. For an ASCII NRRD it returns where the values are, for read_nrrd_ascii.
std::optional<NrrdAsciiData> check_volume_header(const std::string& path,
                                                 const VolumeReadOptions& options);

}  // namespace refine
