#pragma once
// Checks of volume file headers made before ITK sees the file. Debian's ITK 5.2 aborts, loops
// forever, allocates gigabytes or reads zero-filled voxels on some malformed headers (see the
// README), so we parse the few fields that matter ourselves and refuse such files with a
// message naming the file and the field.
#include <cstdint>
#include <string>

namespace refine {

enum class VolumeFormat { Nrrd, Nifti, MetaImage, DicomDirectory };

// The format implied by the path (a directory is a DICOM series); throws InvalidInput for an
// extension refine-mesh does not read.
VolumeFormat volume_format_of(const std::string& path);

// Throws InvalidInput or IoError unless the header describes one 3D scalar volume of at most
// `max_voxels` voxels with finite geometry, and the data present in the file(s) covers it.
void check_volume_header(const std::string& path, std::uint64_t max_voxels);

}  // namespace refine
