// Writing volumes: single files in float32 or int16, and a DICOM series (one CT slice per
// file) so that the DICOM reading path can be tested and tried without a scanner. A second
// ITK translation unit, kept apart from the reader (volume_io_itk.cpp) so that the two
// compile in parallel.
#include <gdcmTrace.h>
#include <itkGDCMImageIO.h>
#include <itkImage.h>
#include <itkImageFileWriter.h>
#include <itkMetaDataObject.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>
#include <variant>

#include "refine/core/errors.h"
#include "refine/volume/itk_io_support.h"
#include "refine/volume/volume_io.h"

namespace refine {
namespace {

// An ITK image of `volume` in voxel type Pixel. When the volume already stores Pixel the image
// borrows its buffer (writing is read-only); otherwise each value is converted by static_cast,
// as ITK's CastImageFilter does (callers round first: make-phantom --short).
template <typename Pixel>
typename itk::Image<Pixel, 3>::Pointer image_of(const Volume& volume) {
  using Image = itk::Image<Pixel, 3>;
  auto image = Image::New();
  typename Image::SizeType size;
  typename Image::SpacingType spacing;
  typename Image::PointType origin;
  typename Image::DirectionType direction;
  for (int a = 0; a < 3; ++a) {
    size[a] = static_cast<itk::SizeValueType>(volume.size()[a]);
    spacing[a] = volume.spacing()[a];
    origin[a] = volume.origin()[a];
    for (int c = 0; c < 3; ++c) direction(a, c) = volume.direction()[a][c];
  }
  image->SetRegions(typename Image::RegionType(size));
  image->SetSpacing(spacing);
  image->SetOrigin(origin);
  image->SetDirection(direction);
  if (const auto* own = std::get_if<std::vector<Pixel>>(&volume.voxels())) {
    image->GetPixelContainer()->SetImportPointer(const_cast<Pixel*>(own->data()), own->size(),
                                                 false);
    return image;
  }
  image->Allocate();
  Pixel* out = image->GetBufferPointer();
  std::visit(
      [out](const auto& v) {
        for (std::size_t i = 0; i < v.size(); ++i) out[i] = convert_voxel<Pixel>(v[i]);
      },
      volume.voxels());
  return image;
}

template <typename Image>
void write_image(const Image* image, const std::string& path, bool compress) {
  auto writer = itk::ImageFileWriter<Image>::New();
  writer->SetInput(image);
  writer->SetFileName(path);
  writer->SetUseCompression(compress);
  writer->Update();
}

}  // namespace

void write_volume(const Volume& volume, const std::string& path, VoxelType type) {
  const std::filesystem::path target(path);
  std::string ext = target.extension().string();
  if (ext == ".gz") ext = ".nii.gz";
  if (ext != ".nrrd" && ext != ".nii" && ext != ".nii.gz" && ext != ".mha")
    throw InvalidInput(path + ": volumes are written as .nrrd, .nii, .nii.gz or .mha");
  if (type != VoxelType::Float32 && type != VoxelType::Int16)
    throw InvalidParameter(path + ": volumes are written as float32 or int16");
  register_io_factories();
  // Made before the temporary file exists, so that a failed conversion leaves nothing behind.
  const auto float_image = type == VoxelType::Float32 ? image_of<float>(volume) : nullptr;
  const auto short_image = type == VoxelType::Int16 ? image_of<std::int16_t>(volume) : nullptr;

  std::filesystem::path dir = target.parent_path();
  if (dir.empty()) dir = ".";
  const std::string tmp =
      (dir / ("." + target.filename().string() + ".tmp" + std::to_string(::getpid()) + ext))
          .string();
  try {
    if (short_image)
      write_image(short_image.GetPointer(), tmp, ext == ".nii.gz");
    else
      write_image(float_image.GetPointer(), tmp, ext == ".nii.gz");
  } catch (const itk::ExceptionObject& e) {
    std::remove(tmp.c_str());
    throw IoError(path + ": cannot write volume: " + first_line(e));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw IoError(path + ": cannot replace the output file");
  }
}

void write_dicom_series(const Volume& volume, const std::string& directory,
                        const DicomRescale& rescale) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(directory, ec);
  if (!fs::is_directory(directory, ec))
    throw IoError(directory + ": cannot create the DICOM output directory");
  const Mat3& d = volume.direction();
  // DICOM derives the slice axis as row x column: a left-handed grid cannot be stored.
  const Vec3 row{d[0][0], d[1][0], d[2][0]}, col{d[0][1], d[1][1], d[2][1]},
      slice{d[0][2], d[1][2], d[2][2]};
  if (dot(cross(row, col), slice) < 0)
    throw InvalidInput(directory + ": DICOM cannot store a left-handed (flipped) direction matrix");

  gdcm::Trace::WarningOff();  // its notes on the tags we leave to it are not the user's concern
  using SliceImage = itk::Image<short, 2>;
  const auto& size = volume.size();
  auto io = itk::GDCMImageIO::New();  // one IO object: every slice shares the series UIDs
  auto format = [](std::initializer_list<double> values) {
    std::ostringstream s;
    s.precision(std::numeric_limits<double>::max_digits10);
    bool first = true;
    for (double v : values) {
      s << (first ? "" : "\\") << v;
      first = false;
    }
    return s.str();
  };
  for (int k = 0; k < size[2]; ++k) {
    auto image = SliceImage::New();
    SliceImage::SizeType sz;
    sz[0] = static_cast<itk::SizeValueType>(size[0]);
    sz[1] = static_cast<itk::SizeValueType>(size[1]);
    image->SetRegions(SliceImage::RegionType(sz));
    SliceImage::SpacingType sp;
    sp[0] = volume.spacing().x;
    sp[1] = volume.spacing().y;
    image->SetSpacing(sp);
    image->Allocate();
    short* out = image->GetBufferPointer();
    for (int j = 0; j < size[1]; ++j)
      for (int i = 0; i < size[0]; ++i) {
        const double v = std::round(volume.at(i, j, k));
        out[j * size[0] + i] = static_cast<short>(std::clamp(v, -32768.0, 32767.0));
      }
    itk::MetaDataDictionary& dict = image->GetMetaDataDictionary();
    const Vec3 ipp = volume.index_to_world({0, 0, static_cast<double>(k)});
    itk::EncapsulateMetaData<std::string>(dict, "0020|0032", format({ipp.x, ipp.y, ipp.z}));
    itk::EncapsulateMetaData<std::string>(dict, "0020|0037",
                                          format({row.x, row.y, row.z, col.x, col.y, col.z}));
    itk::EncapsulateMetaData<std::string>(dict, "0018|0050", format({volume.spacing().z}));
    itk::EncapsulateMetaData<std::string>(dict, "0020|0013", std::to_string(k + 1));
    itk::EncapsulateMetaData<std::string>(dict, "0008|0060", "CT");
    itk::EncapsulateMetaData<std::string>(dict, "0008|0008", "DERIVED\\SECONDARY");
    itk::EncapsulateMetaData<std::string>(dict, "0008|103e", "refine-mesh phantom");
    if (rescale.slope != 1 || rescale.intercept != 0) {  // GDCMImageIO stores the inverse
      itk::EncapsulateMetaData<std::string>(dict, "0028|1052", format({rescale.intercept}));
      itk::EncapsulateMetaData<std::string>(dict, "0028|1053", format({rescale.slope}));
    }
    char name[32];
    std::snprintf(name, sizeof name, "slice%05d.dcm", k);
    auto writer = itk::ImageFileWriter<SliceImage>::New();
    writer->SetInput(image);
    writer->SetImageIO(io);
    writer->SetFileName((fs::path(directory) / name).string());
    try {
      writer->Update();
    } catch (const itk::ExceptionObject& e) {
      throw IoError(directory + ": cannot write DICOM slice " + name + ": " + e.GetDescription());
    }
  }
}

}  // namespace refine
