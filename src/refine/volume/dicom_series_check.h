#pragma once
// Checks of a DICOM series directory before ITK reads its pixels (issue 13). GDCM 3.0 as
// Debian builds it keeps its assertions (a truncated file meta group, SamplesPerPixel 0,
// BitsAllocated 12 or PhotometricInterpretation PALETTE COLOR without a palette abort the
// process), and where it does not abort it reads what it can: a zero or unparsable
// PixelSpacing becomes 1 mm, a slice without pixel data is left out, a gap is averaged into
// the spacing, a sheared stack gets a skewed direction. Only dicom_series_check.cpp and
// volume_io_itk.cpp include GDCM.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace refine {

// What refine-mesh takes from one image file's header, every value checked when it is read.
struct DicomSliceHeader {
  std::string file;        // the path, as `dir / name`
  std::string series_key;  // SeriesInstanceUID, SeriesNumber, SequenceName, SliceThickness
  std::string modality;
  unsigned rows = 0, columns = 0, bits_allocated = 0, bits_stored = 0, pixel_representation = 0;
  unsigned frames = 1;
  std::array<double, 6> orientation{};    // ImageOrientationPatient: row, then column cosines
  std::array<double, 3> position{};       // ImagePositionPatient, mm
  std::array<double, 2> pixel_spacing{};  // PixelSpacing: between rows, between columns, mm
};

// Every regular file of `dir` (subdirectories are not part of the series, as for GDCM) goes
// through GDCM in a child process first: header parsed and checked, pixel data decoded, so
// that an abort inside GDCM becomes InvalidInput naming the file. Files that are not DICOM,
// or DICOM without image attributes (a DICOMDIR, a report), are skipped. Returns the headers
// of the image files. Throws InvalidInput naming `dir` and the file.
std::vector<DicomSliceHeader> screen_dicom_directory(const std::string& dir,
                                                     std::uint64_t max_voxels);

// The series ITK is about to read: `files` in GDCMSeriesFileNames' order, `headers` from
// screen_dicom_directory. Throws InvalidInput naming `dir` and the slice unless every slice of
// the series (also those GDCM split off for another size) has the first slice's size, pixel
// format, modality, orientation and pixel spacing, and the slices are at least two, at
// distinct, uniformly spaced positions along the slice normal, without shear.
void check_dicom_series(const std::string& dir, const std::vector<std::string>& files,
                        const std::vector<DicomSliceHeader>& headers);

}  // namespace refine
