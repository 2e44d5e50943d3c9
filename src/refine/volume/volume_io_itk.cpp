// The one translation unit that pays for ITK's templates.
#include <gdcmAttribute.h>
#include <gdcmReader.h>
#include <gdcmTrace.h>
#include <itkCastImageFilter.h>
#include <itkGDCMImageIO.h>
#include <itkGDCMImageIOFactory.h>
#include <itkGDCMSeriesFileNames.h>
#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkImageFileWriter.h>
#include <itkImageIOFactory.h>
#include <itkImageSeriesReader.h>
#include <itkMetaImageIOFactory.h>
#include <itkNiftiImageIOFactory.h>
#include <itkNrrdImageIO.h>
#include <itkNrrdImageIOFactory.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <sstream>

#include "refine/core/errors.h"
#include "refine/core/log.h"
#include "refine/volume/header_check.h"
#include "refine/volume/volume_io.h"

namespace refine {
namespace {

using FloatImage = itk::Image<float, 3>;
using ShortImage = itk::Image<short, 3>;

// Explicit registration: only the formats we document, without ITK's CMake-generated manager.
// ITK's and GDCM's warnings (e.g. "No Series were found") go straight to stderr in their own
// format; every problem we act on reaches the user as our own one-line error instead.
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

// ITK's descriptions span lines and start with the object's address; keep one line.
std::string first_line(const itk::ExceptionObject& e) {
  std::string d = e.GetDescription();
  for (char& c : d)
    if (c == '\n' || c == '\r') c = ' ';
  const auto colon = d.find("): ");
  if (d.rfind("itk::ERROR", 0) == 0 && colon != std::string::npos) d = d.substr(colon + 3);
  if (d.size() > 400) d = d.substr(0, 400) + "...";
  return d;
}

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

// Takes the image's geometry and its voxels; when the reader wrote into `voxels` (see
// read_single_file) nothing is copied.
Volume to_volume(const FloatImage* image, std::vector<float>&& voxels = {}) {
  const auto size = image->GetLargestPossibleRegion().GetSize();
  const std::array<int, 3> dims{static_cast<int>(size[0]), static_cast<int>(size[1]),
                                static_cast<int>(size[2])};
  Vec3 spacing{image->GetSpacing()[0], image->GetSpacing()[1], image->GetSpacing()[2]};
  Vec3 origin{image->GetOrigin()[0], image->GetOrigin()[1], image->GetOrigin()[2]};
  Mat3 direction{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) direction[r][c] = image->GetDirection()(r, c);
  const std::size_t count = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  const float* buffer = image->GetBufferPointer();
  if (voxels.size() != count || buffer != voxels.data()) voxels.assign(buffer, buffer + count);
  return Volume(dims, spacing, origin, direction, std::move(voxels));
}

// A voxel buffer backed by transparent huge pages where the kernel offers them: a 512^3
// float volume is 131072 page faults with 4 KB pages, about a second on this machine.
std::vector<float> allocate_voxels(std::size_t count) {
  std::vector<float> voxels;
  voxels.reserve(count);
  const std::uintptr_t huge = 2u << 20;
  const auto begin = (reinterpret_cast<std::uintptr_t>(voxels.data()) + huge - 1) & ~(huge - 1);
  const auto end = reinterpret_cast<std::uintptr_t>(voxels.data() + count) & ~(huge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
  voxels.resize(count);
  return voxels;
}

// GDCM reads a slice whose pixel data is cut short as zeros without a word: each slice file
// must be long enough for everything before its pixel data plus the pixel bytes its header
// declares (uncompressed transfer syntaxes; GDCM's decoders fail on a truncated compressed
// stream themselves). Only the header is parsed here.
void check_dicom_slices(const std::string& dir, const std::vector<std::string>& files) {
  const gdcm::Tag pixel_data(0x7fe0, 0x0010);
  for (const std::string& f : files) {
    gdcm::Reader r;
    r.SetFileName(f.c_str());
    if (!r.ReadUpToTag(pixel_data))
      throw InvalidInput(dir + ": DICOM file '" + f + "' cannot be parsed");
    const gdcm::FileMetaInformation& meta = r.GetFile().GetHeader();
    const gdcm::TransferSyntax ts = meta.GetDataSetTransferSyntax();
    if (ts.IsEncapsulated()) continue;
    gdcm::DataSet ds = r.GetFile().GetDataSet();
    gdcm::Attribute<0x0028, 0x0010> rows{};
    gdcm::Attribute<0x0028, 0x0011> columns{};
    gdcm::Attribute<0x0028, 0x0100> bits{};
    gdcm::Attribute<0x0028, 0x0002> samples{};
    rows.SetFromDataSet(ds);
    columns.SetFromDataSet(ds);
    bits.SetFromDataSet(ds);
    samples.SetFromDataSet(ds);
    std::uint64_t frames = 1;
    if (ds.FindDataElement(gdcm::Tag(0x0028, 0x0008))) {
      gdcm::Attribute<0x0028, 0x0008> n{};
      n.SetFromDataSet(ds);
      frames = n.GetValue() > 0 ? static_cast<std::uint64_t>(n.GetValue()) : 1;
    }
    const std::uint64_t needed = std::uint64_t{rows.GetValue()} * columns.GetValue() *
                                 std::max<unsigned>(samples.GetValue(), 1) * bits.GetValue() / 8 *
                                 frames;
    ds.Remove(pixel_data);
    const bool implicit = ts.GetNegociatedType() == gdcm::TransferSyntax::Implicit;
    // Preamble and meta header, the elements before the pixel data, its element header.
    std::uint64_t before = std::uint64_t{meta.GetFullLength()};
    if (meta.GetPreamble().IsEmpty()) before -= meta.GetPreamble().GetLength();
    before += implicit ? std::uint64_t{ds.GetLength<gdcm::ImplicitDataElement>()} + 8
                       : std::uint64_t{ds.GetLength<gdcm::ExplicitDataElement>()} + 12;
    std::error_code ec;
    const std::uint64_t size = std::filesystem::file_size(f, ec);
    const std::uint64_t held = size > before ? size - before : 0;
    if (ec || held < needed) {
      std::ostringstream m;
      m << dir << ": DICOM file '" << f << "': pixel data is truncated: the header needs " << needed
        << " bytes, the file holds " << held;
      throw InvalidInput(m.str());
    }
  }
}

Volume read_dicom_series(const std::string& dir, std::uint64_t max_voxels) {
  auto names = itk::GDCMSeriesFileNames::New();
  names->SetUseSeriesDetails(true);
  names->SetDirectory(dir);
  const auto& uids = names->GetSeriesUIDs();
  if (uids.empty()) throw InvalidInput(dir + ": directory holds no DICOM series");
  if (uids.size() > 1)
    logger()->warn("{}: holds {} DICOM series; reading the first ({})", dir, uids.size(),
                   uids.front());
  const auto files = names->GetFileNames(uids.front());
  check_dicom_slices(dir, files);
  auto io = itk::GDCMImageIO::New();
  io->SetFileName(files.front());
  io->ReadImageInformation();
  check_io_information(io, dir, max_voxels, files.size());
  using Reader = itk::ImageSeriesReader<FloatImage>;
  auto reader = Reader::New();
  reader->SetImageIO(io);
  reader->SetFileNames(files);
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
  // The reader fills a buffer we own, converting from the file's type as it goes: no second
  // copy of a 512^3 volume (0.5 GB as float) and no time spent making it.
  std::size_t count = 1;
  for (unsigned d = 0; d < 3; ++d) count *= io->GetDimensions(d);
  std::vector<float> voxels = allocate_voxels(count);
  reader->GetOutput()->GetPixelContainer()->SetImportPointer(voxels.data(), count, false);
  reader->Update();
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

void write_volume(const Volume& volume, const std::string& path, VoxelType type) {
  const std::filesystem::path target(path);
  std::string ext = target.extension().string();
  if (ext == ".gz") ext = ".nii.gz";
  if (ext != ".nrrd" && ext != ".nii" && ext != ".nii.gz" && ext != ".mha")
    throw InvalidInput(path + ": volumes are written as .nrrd, .nii, .nii.gz or .mha");
  register_io_factories();
  auto image = FloatImage::New();
  FloatImage::SizeType size;
  FloatImage::SpacingType spacing;
  FloatImage::PointType origin;
  FloatImage::DirectionType direction;
  for (int a = 0; a < 3; ++a) {
    size[a] = static_cast<itk::SizeValueType>(volume.size()[a]);
    spacing[a] = volume.spacing()[a];
    origin[a] = volume.origin()[a];
    for (int c = 0; c < 3; ++c) direction(a, c) = volume.direction()[a][c];
  }
  image->SetRegions(FloatImage::RegionType(size));
  image->SetSpacing(spacing);
  image->SetOrigin(origin);
  image->SetDirection(direction);
  image->Allocate();
  std::copy(volume.data().begin(), volume.data().end(), image->GetBufferPointer());

  std::filesystem::path dir = target.parent_path();
  if (dir.empty()) dir = ".";
  const std::string tmp =
      (dir / ("." + target.filename().string() + ".tmp" + std::to_string(::getpid()) + ext))
          .string();
  try {
    if (type == VoxelType::Int16) {
      auto cast = itk::CastImageFilter<FloatImage, ShortImage>::New();
      cast->SetInput(image);
      auto writer = itk::ImageFileWriter<ShortImage>::New();
      writer->SetInput(cast->GetOutput());
      writer->SetFileName(tmp);
      writer->SetUseCompression(ext == ".nii.gz");
      writer->Update();
    } else {
      auto writer = itk::ImageFileWriter<FloatImage>::New();
      writer->SetInput(image);
      writer->SetFileName(tmp);
      writer->SetUseCompression(ext == ".nii.gz");
      writer->Update();
    }
  } catch (const itk::ExceptionObject& e) {
    std::remove(tmp.c_str());
    throw IoError(path + ": cannot write volume: " + first_line(e));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw IoError(path + ": cannot replace the output file");
  }
}

}  // namespace refine
