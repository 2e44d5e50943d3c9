// Reading volumes: the translation unit that pays for ITK's reader templates (writing is in
// volume_write_itk.cpp, so that the two compile in parallel).
#include <gdcmTrace.h>
#include <itkGDCMImageIO.h>
#include <itkGDCMImageIOFactory.h>
#include <itkGDCMSeriesFileNames.h>
#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkImageIOFactory.h>
#include <itkImageSeriesReader.h>
#include <itkMetaImageIOFactory.h>
#include <itkNiftiImageIOFactory.h>
#include <itkNrrdImageIO.h>
#include <itkNrrdImageIOFactory.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>
#include <variant>

#include "refine/core/errors.h"
#include "refine/core/log.h"
#include "refine/volume/dicom_series_check.h"
#include "refine/volume/header_check.h"
#include "refine/volume/itk_io_support.h"
#include "refine/volume/volume_io.h"

namespace refine {

void register_io_factories() {
  static const bool done = [] {
    itk::Object::GlobalWarningDisplayOff();
    gdcm::Trace::WarningOff();
    itk::NrrdImageIOFactory::RegisterOneFactory();
    itk::NiftiImageIOFactory::RegisterOneFactory();
    itk::MetaImageIOFactory::RegisterOneFactory();
    itk::GDCMImageIOFactory::RegisterOneFactory();
    return true;
  }();
  (void)done;
}

std::string first_line(const itk::ExceptionObject& e) {
  std::string d = e.GetDescription();
  for (char& c : d)
    if (c == '\n' || c == '\r') c = ' ';
  const auto colon = d.find("): ");
  if (d.rfind("itk::ERROR", 0) == 0 && colon != std::string::npos) d = d.substr(colon + 3);
  if (d.size() > 400) d = d.substr(0, 400) + "...";
  return d;
}

namespace {

using FloatImage = itk::Image<float, 3>;

// MetaIO and GDCM report some read failures ("data not read completely", "Uncompress failed")
// only as text on std::cerr or GDCM's error stream, and ITK then returns zero-filled voxels.
// While a reader runs, that text is collected here; any of it fails the read.
class CapturedDiagnostics {
 public:
  CapturedDiagnostics() : saved_(std::cerr.rdbuf(text_.rdbuf())) {
    gdcm::Trace::SetErrorStream(text_);
  }
  ~CapturedDiagnostics() {
    std::cerr.rdbuf(saved_);
    gdcm::Trace::SetErrorStream(std::cerr);
  }
  CapturedDiagnostics(const CapturedDiagnostics&) = delete;
  CapturedDiagnostics& operator=(const CapturedDiagnostics&) = delete;
  // The first non-blank line printed, empty if none.
  std::string first_line() const {
    std::istringstream in(text_.str());
    std::string line;
    while (std::getline(in, line))
      if (line.find_first_not_of(" \t\r") != std::string::npos) return line;
    return {};
  }

 private:
  std::ostringstream text_;
  std::streambuf* saved_;
};

void check_io_information(itk::ImageIOBase* io, const std::string& path, std::uint64_t max_voxels,
                          std::uint64_t slices = 1) {
  if (io->GetNumberOfDimensions() != 3 && !(slices > 1 && io->GetNumberOfDimensions() == 2)) {
    std::ostringstream m;
    m << path << ": has " << io->GetNumberOfDimensions()
      << " dimensions; refine-mesh needs a 3D scalar volume";
    throw InvalidInput(m.str());
  }
  if (io->GetNumberOfComponents() != 1) {
    std::ostringstream m;
    m << path << ": has " << io->GetNumberOfComponents()
      << " components per voxel; refine-mesh needs a scalar volume";
    throw InvalidInput(m.str());
  }
  long double count = slices;
  for (unsigned d = 0; d < io->GetNumberOfDimensions(); ++d) count *= io->GetDimensions(d);
  if (count > static_cast<long double>(max_voxels)) {
    std::ostringstream m;
    m << path << ": holds " << static_cast<double>(count) << " voxels, more than the cap of "
      << max_voxels << " (raise it with --max-voxels)";
    throw InvalidInput(m.str());
  }
}

// The voxel type refine-mesh stores for an ImageIO component type; nothing for the types it
// converts to float (32- and 64-bit integers, double). The component type is the one the IO
// delivers: NIfTI with a scl_slope/scl_inter other than 1/0 reports float (NiftiImageIO
// rescales into float as it reads), DICOM with RescaleSlope/Intercept reports the type GDCM
// rescales into (an integer type for integer slope and intercept, double otherwise).
std::optional<VoxelType> stored_type(itk::IOComponentEnum component) {
  switch (component) {
    case itk::IOComponentEnum::FLOAT:
      return VoxelType::Float32;
    case itk::IOComponentEnum::SHORT:
      return VoxelType::Int16;
    case itk::IOComponentEnum::USHORT:
      return VoxelType::UInt16;
    case itk::IOComponentEnum::UCHAR:
      return VoxelType::UInt8;
    case itk::IOComponentEnum::CHAR:
      return VoxelType::Int8;
    default:
      return std::nullopt;
  }
}

void* bytes_of(VoxelBuffer& voxels) {
  return std::visit([](auto& v) -> void* { return v.data(); }, voxels);
}

// Takes the image's geometry (ITK's reader has flipped negative spacings into the direction)
// and `voxels`, or, when `voxels` is empty, copies the image's own float voxels.
Volume to_volume(const FloatImage* image, VoxelBuffer&& voxels = std::vector<float>{}) {
  const auto size = image->GetLargestPossibleRegion().GetSize();
  const std::array<int, 3> dims{static_cast<int>(size[0]), static_cast<int>(size[1]),
                                static_cast<int>(size[2])};
  Vec3 spacing{image->GetSpacing()[0], image->GetSpacing()[1], image->GetSpacing()[2]};
  Vec3 origin{image->GetOrigin()[0], image->GetOrigin()[1], image->GetOrigin()[2]};
  Mat3 direction{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) direction[r][c] = image->GetDirection()(r, c);
  const std::size_t count = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  if (std::visit([](const auto& v) { return v.empty(); }, voxels)) {
    const float* buffer = image->GetBufferPointer();
    voxels = std::vector<float>(buffer, buffer + count);
  }
  return Volume(dims, spacing, origin, direction, std::move(voxels));
}

// Reads what the IO's file holds, in the IO's component type, straight into `into`.
void read_whole_file(itk::ImageIOBase* io, void* into) {
  itk::ImageIORegion region(io->GetNumberOfDimensions());
  for (unsigned d = 0; d < io->GetNumberOfDimensions(); ++d) {
    region.SetIndex(d, 0);
    region.SetSize(d, io->GetDimensions(d));
  }
  io->SetIORegion(region);
  io->Read(into);
}

std::size_t pixels_in(const itk::ImageIOBase* io) {
  std::size_t count = 1;
  for (unsigned d = 0; d < io->GetNumberOfDimensions(); ++d) count *= io->GetDimensions(d);
  return count;
}

// The type a DICOM series is stored in: the one GDCM delivers, except that 32-bit integers
// become int16. GDCM widens a rescaled 16-bit pixel to 32 bits whenever the stored type's
// whole range, shifted by the intercept, would overflow (16 bits stored, intercept -1024: the
// common CT case), although CT values fit int16; they are narrowed slice by slice (below).
std::optional<VoxelType> series_type(itk::IOComponentEnum component) {
  if (component == itk::IOComponentEnum::INT || component == itk::IOComponentEnum::UINT)
    return VoxelType::Int16;
  return stored_type(component);
}

// One 32-bit slice into `out` as int16; false if a value does not fit.
template <typename Wide>
bool read_narrowed(itk::ImageIOBase* io, std::size_t count, std::int16_t* out) {
  std::vector<Wide> wide(count);
  read_whole_file(io, wide.data());
  for (std::size_t i = 0; i < count; ++i) {
    const std::int64_t x = wide[i];
    if (x < INT16_MIN || x > INT16_MAX) return false;
    out[i] = static_cast<std::int16_t>(x);
  }
  return true;
}

// The slices in `type`, each read by GDCM straight into its place in one buffer (32-bit ones
// through a slice-sized buffer), or nothing when a slice differs from the first in size or
// in type, or holds a value int16 cannot: ITK's series reader then converts all to float.
std::optional<VoxelBuffer> read_slices(itk::GDCMImageIO* io, const std::vector<std::string>& files,
                                       VoxelType type) {
  const std::size_t per_slice = pixels_in(io);
  VoxelBuffer voxels = make_voxel_buffer(type, per_slice * files.size());
  auto* out = static_cast<char*>(bytes_of(voxels));
  const std::size_t voxel_size = std::visit([](const auto& v) { return sizeof(v[0]); }, voxels);
  for (const std::string& f : files) {
    io->SetFileName(f);
    io->ReadImageInformation();
    const itk::IOComponentEnum component = io->GetComponentType();
    if (series_type(component) != type || pixels_in(io) != per_slice) return std::nullopt;
    auto* slice = reinterpret_cast<std::int16_t*>(out);
    if (component == itk::IOComponentEnum::INT) {
      if (!read_narrowed<std::int32_t>(io, per_slice, slice)) return std::nullopt;
    } else if (component == itk::IOComponentEnum::UINT) {
      if (!read_narrowed<std::uint32_t>(io, per_slice, slice)) return std::nullopt;
    } else {
      read_whole_file(io, out);
    }
    out += per_slice * voxel_size;
  }
  return voxels;
}

Volume read_dicom_series(const std::string& dir, std::uint64_t max_voxels) {
  // Before GDCMSeriesFileNames, which parses every file with GDCM's asserting parsers.
  const std::vector<DicomSliceHeader> headers = screen_dicom_directory(dir, max_voxels);
  auto names = itk::GDCMSeriesFileNames::New();
  names->SetUseSeriesDetails(true);
  names->SetDirectory(dir);
  const auto& uids = names->GetSeriesUIDs();
  if (uids.empty()) throw InvalidInput(dir + ": directory holds no DICOM series");
  if (uids.size() > 1)
    logger()->warn("{}: holds {} DICOM series; reading the first ({})", dir, uids.size(),
                   uids.front());
  const auto files = names->GetFileNames(uids.front());
  check_dicom_series(dir, files, headers);
  auto io = itk::GDCMImageIO::New();
  io->SetFileName(files.front());
  io->ReadImageInformation();
  check_io_information(io, dir, max_voxels, files.size());
  using Reader = itk::ImageSeriesReader<FloatImage>;
  auto reader = Reader::New();
  reader->SetImageIO(io);
  reader->SetFileNames(files);
  if (const auto type = series_type(io->GetComponentType())) {
    reader->UpdateOutputInformation();  // the geometry from the slice positions, no pixels
    if (auto voxels = read_slices(io, files, *type))
      return to_volume(reader->GetOutput(), std::move(*voxels));
  }
  reader->Update();
  return to_volume(reader->GetOutput());
}

// ASCII NRRD: ITK reads the header only (it skips the data), refine-mesh the values.
Volume read_nrrd_ascii_volume(const std::string& path, const NrrdAsciiData& ascii,
                              std::uint64_t max_voxels) {
  auto io = itk::NrrdImageIO::New();
  io->SetFileName(path);
  io->ReadImageInformation();
  check_io_information(io, path, max_voxels);
  std::array<int, 3> dims{};
  Vec3 spacing, origin;
  Mat3 direction{};
  for (unsigned a = 0; a < 3; ++a) {
    dims[a] = static_cast<int>(io->GetDimensions(a));
    spacing[a] = io->GetSpacing(a);
    origin[a] = io->GetOrigin(a);
    for (unsigned r = 0; r < 3; ++r) direction[r][a] = io->GetDirection(a)[r];
  }
  std::vector<float> voxels = read_nrrd_ascii(ascii);
  if (voxels.size() != static_cast<std::size_t>(dims[0]) * dims[1] * dims[2])
    throw InvalidInput(path + ": ITK reads other sizes from the header than refine-mesh does");
  return Volume(dims, spacing, origin, direction, std::move(voxels));
}

Volume read_single_file(const std::string& path, std::uint64_t max_voxels) {
  auto io = itk::ImageIOFactory::CreateImageIO(path.c_str(), itk::IOFileModeEnum::ReadMode);
  if (!io) throw InvalidInput(path + ": ITK cannot read this file (unknown or corrupt format)");
  io->SetFileName(path);
  io->ReadImageInformation();
  check_io_information(io, path, max_voxels);
  auto reader = itk::ImageFileReader<FloatImage>::New();
  reader->SetImageIO(io);
  reader->SetFileName(path);
  const std::optional<VoxelType> type = stored_type(io->GetComponentType());
  const std::size_t count = pixels_in(io);
  if (!type) {
    // ITK converts into a float buffer we own: no second float copy of the volume.
    auto voxels = std::get<std::vector<float>>(make_voxel_buffer(VoxelType::Float32, count));
    reader->GetOutput()->GetPixelContainer()->SetImportPointer(voxels.data(), count, false);
    reader->Update();
    const float* buffer = reader->GetOutput()->GetBufferPointer();
    if (buffer != voxels.data()) voxels.assign(buffer, buffer + count);
    return to_volume(reader->GetOutput(), std::move(voxels));
  }
  // The voxels in the file's own type, read by the IO straight into our buffer: a 16-bit
  // 512 x 512 x 2000 CT needs its 1 GB, not that plus 2 GB of float.
  reader->UpdateOutputInformation();
  VoxelBuffer voxels = make_voxel_buffer(*type, count);
  read_whole_file(io, bytes_of(voxels));
  return to_volume(reader->GetOutput(), std::move(voxels));
}

}  // namespace

Volume read_volume(const std::string& path, const VolumeReadOptions& options) {
  const std::optional<NrrdAsciiData> ascii = check_volume_header(path, options);
  register_io_factories();
  Volume v;
  try {
    CapturedDiagnostics diagnostics;
    if (ascii)
      v = read_nrrd_ascii_volume(path, *ascii, options.max_voxels);
    else if (volume_format_of(path) == VolumeFormat::DicomDirectory)
      v = read_dicom_series(path, options.max_voxels);
    else
      v = read_single_file(path, options.max_voxels);
    const std::string message = diagnostics.first_line();
    if (!message.empty()) throw IoError(path + ": cannot read volume: " + message);
  } catch (const itk::ExceptionObject& e) {
    throw IoError(path + ": cannot read volume: " + first_line(e));
  } catch (const std::bad_alloc&) {
    throw IoError(path + ": not enough memory to read the volume");
  }
  validate_volume(v, path);
  return v;
}

}  // namespace refine
