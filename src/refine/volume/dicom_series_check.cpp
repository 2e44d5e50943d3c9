// The series as a whole: one size, one pixel format, one orientation and uniformly spaced
// positions along the slice normal, which is what ITK's series reader assumes (it takes the
// spacing from the first and last slice and the slice axis from their difference, and only
// warns, with warnings off, when the slices in between disagree).
#include "refine/volume/dicom_series_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include "refine/core/errors.h"

namespace refine {
namespace {

using Vec = std::array<double, 3>;

double dot(const Vec& a, const Vec& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

std::string mm(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.4g mm", v);
  return s;
}

std::string name_of(const std::string& file) {
  return std::filesystem::path(file).filename().string();
}

[[noreturn]] void refuse(const std::string& dir, const std::string& file, const std::string& why) {
  throw InvalidInput(dir + ": DICOM file '" + file + "': " + why);
}

// A position may be off by this much from where a uniform stack puts it. 3D Slicer's DICOM
// import calls slices irregular beyond 0.01 mm; positions written with two decimals are off
// by up to 0.005 mm each. 1 % of the spacing is a hundredth of a voxel, well below what the
// edge detector resolves, while a missing or doubled slice is off by a whole spacing and
// scanners that change the spacing within a series change it by far more than 1 %.
double position_tolerance_mm(double spacing_mm) {
  return std::max(0.01, 0.01 * std::abs(spacing_mm));
}

// Orientation cosines may differ by this much between slices: the precision decimal strings
// carry at least, and a 512-pixel row of 0.5 mm turned by 1e-4 rad moves its end by 0.03 mm.
constexpr double kOrientationTolerance = 1e-4;

void check_same_format(const std::string& dir, const DicomSliceHeader& first,
                       const DicomSliceHeader& s) {
  const auto differs = [&](const std::string& what, const std::string& here,
                           const std::string& there) {
    refuse(dir, s.file,
           what + (here.empty() ? "" : " " + here) + " differs from " + there + " in '" +
               name_of(first.file) + "': a series' slices must agree");
  };
  const auto size = [](const DicomSliceHeader& h) {
    return std::to_string(h.columns) + " x " + std::to_string(h.rows);
  };
  if (s.rows != first.rows || s.columns != first.columns)
    differs("size (columns x rows)", size(s), size(first));
  if (s.bits_allocated != first.bits_allocated || s.bits_stored != first.bits_stored ||
      s.pixel_representation != first.pixel_representation) {
    const auto format = [](const DicomSliceHeader& h) {
      return std::to_string(h.bits_stored) + " of " + std::to_string(h.bits_allocated) + " bits, " +
             (h.pixel_representation ? "signed" : "unsigned");
    };
    differs("pixel format", format(s), format(first));
  }
  if (s.modality != first.modality)
    differs("Modality", "'" + s.modality + "'", "'" + first.modality + "'");
  for (int i = 0; i < 6; ++i)
    if (std::abs(s.orientation[i] - first.orientation[i]) > kOrientationTolerance)
      differs("ImageOrientationPatient", "", "that");
  for (int i = 0; i < 2; ++i)
    if (std::abs(s.pixel_spacing[i] - first.pixel_spacing[i]) > 1e-4 * first.pixel_spacing[i])
      differs("PixelSpacing", mm(s.pixel_spacing[i]), mm(first.pixel_spacing[i]));
}

void check_positions(const std::string& dir, const std::vector<const DicomSliceHeader*>& slices) {
  const DicomSliceHeader& first = *slices.front();
  const auto& o = first.orientation;
  const Vec normal{o[1] * o[5] - o[2] * o[4], o[2] * o[3] - o[0] * o[5], o[0] * o[4] - o[1] * o[3]};
  const std::size_t n = slices.size();
  std::vector<double> along(n);
  for (std::size_t k = 0; k < n; ++k) along[k] = dot(normal, slices[k]->position);
  const double spacing = (along.back() - along.front()) / static_cast<double>(n - 1);
  const double tolerance = position_tolerance_mm(spacing);
  // Doubled positions first: GDCM orders such a series by instance number instead.
  std::vector<std::size_t> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return along[a] < along[b]; });
  for (std::size_t k = 1; k < n; ++k)
    if (along[order[k]] - along[order[k - 1]] <= tolerance)
      refuse(dir, slices[order[k]]->file,
             "lies at the position of '" + name_of(slices[order[k - 1]]->file) + "' (" +
                 mm(along[order[k]] - along[order[k - 1]]) +
                 " apart along the slice normal): a slice spacing would be made up");
  // Each step against the median step, so that a gap is named where it is.
  std::vector<double> steps(n - 1);
  for (std::size_t k = 1; k < n; ++k) steps[k - 1] = along[k] - along[k - 1];
  std::nth_element(steps.begin(), steps.begin() + (n - 1) / 2, steps.end());
  const double typical_step = steps[(n - 1) / 2];
  const double in_plane_tolerance =
      position_tolerance_mm(std::min(first.pixel_spacing[0], first.pixel_spacing[1]));
  for (std::size_t k = 1; k < n; ++k) {
    const double step = along[k] - along[k - 1];
    if (std::abs(step - typical_step) > tolerance)
      refuse(dir, slices[k]->file,
             "lies " + mm(step) + " from '" + name_of(slices[k - 1]->file) +
                 "' along the slice normal, where the series' slices are " + mm(typical_step) +
                 " apart (a missing slice, or a non-uniform spacing)");
  }
  // Small steps can still add up to a slice that ITK, spacing the slices evenly between the
  // first and the last, puts in the wrong place.
  for (std::size_t k = 1; k < n; ++k) {
    const DicomSliceHeader& s = *slices[k];
    const double off = along[k] - (along.front() + static_cast<double>(k) * spacing);
    if (std::abs(off) > tolerance)
      refuse(
          dir, s.file,
          "lies " + mm(off) + " from where a uniform slice spacing of " + mm(spacing) + " puts it");
    Vec shift{};
    for (int i = 0; i < 3; ++i)
      shift[i] = s.position[i] - first.position[i] - (along[k] - along[0]) * normal[i];
    const double sideways = std::sqrt(dot(shift, shift));
    if (sideways > in_plane_tolerance)
      refuse(dir, s.file,
             "sheared stack (gantry tilt?): the slice lies " + mm(sideways) +
                 " beside the normal through '" + name_of(first.file) +
                 "'; refine-mesh needs slices stacked along row x column");
  }
}

}  // namespace

void check_dicom_series(const std::string& dir, const std::vector<std::string>& files,
                        const std::vector<DicomSliceHeader>& headers) {
  std::map<std::string, const DicomSliceHeader*> by_name;
  for (const DicomSliceHeader& h : headers) by_name[name_of(h.file)] = &h;
  std::vector<const DicomSliceHeader*> slices;
  for (const std::string& f : files) {
    const auto it = by_name.find(name_of(f));
    if (it == by_name.end())
      throw InvalidInput(dir + ": DICOM file '" + f + "' was not screened");  // a bug
    slices.push_back(it->second);
  }
  const DicomSliceHeader& first = *slices.front();
  // GDCMSeriesFileNames splits a series whose slices differ in size into several: each of the
  // series' files counts, whichever part it was put in, and each is compared with the one
  // that comes first by name, so that the odd slice is the one named.
  const DicomSliceHeader* reference = nullptr;
  for (const DicomSliceHeader& h : headers) {
    if (h.series_key != first.series_key) continue;
    if (reference == nullptr) reference = &h;
    check_same_format(dir, *reference, h);
  }
  if (first.frames > 1) {
    if (slices.size() > 1)
      refuse(dir, slices[1]->file,
             "a series of several multi-frame files (refine-mesh reads one multi-frame file)");
    return;  // one file holding the volume: GDCM places its frames
  }
  if (slices.size() < 2)
    refuse(dir, first.file,
           "is the only slice of its series; refine-mesh needs a 3D volume (at least 2 slices)");
  check_positions(dir, slices);
}

}  // namespace refine
