// Volumes in their own voxel type (issue 15, part 4): 8- and 16-bit scans stay 8/16-bit in
// memory, the sampler reads them directly, and every result equals that of a float copy.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>

#include "refine/core/errors.h"
#include "refine/ops/edge_detector.h"
#include "refine/volume/gaussian_sampler.h"
#include "refine/volume/volume_io.h"
#include "test_support.h"

using namespace refine;
using namespace refine::testing;

namespace {

// A NIfTI-1 single file: 352-byte header (no extensions), voxels as given, identity-free
// geometry (qform/sform codes 0: ITK uses the spacing alone).
std::string nifti(std::array<int, 3> dims, std::int16_t datatype, std::int16_t bitpix, float slope,
                  float inter, const std::string& voxels) {
  std::string h(352, '\0');
  auto put = [&h](std::size_t at, auto value) { std::memcpy(&h[at], &value, sizeof value); };
  put(0, std::int32_t{348});
  put(40, std::int16_t{3});
  for (int a = 0; a < 3; ++a) put(42 + 2 * a, static_cast<std::int16_t>(dims[a]));
  for (int a = 3; a < 7; ++a) put(42 + 2 * a, std::int16_t{1});
  put(70, datatype);
  put(72, bitpix);
  put(76, 1.0f);
  for (int a = 0; a < 3; ++a) put(80 + 4 * a, 0.8f + 0.1f * a);
  put(108, 352.0f);
  put(112, slope);
  put(116, inter);
  std::memcpy(&h[344], "n+1", 4);
  return h + voxels;
}

template <typename T>
std::string bytes_of(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

// i - 3 j + 7 k - 20: negative and positive values, distinct per voxel.
std::vector<std::int16_t> ramp_int16(std::array<int, 3> n) {
  std::vector<std::int16_t> v;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) v.push_back(static_cast<std::int16_t>(i - 3 * j + 7 * k - 20));
  return v;
}

// A blurred, noisy sphere with intensities that fill most of `type`'s range.
Volume noisy_sphere(double low, double high) {
  PhantomSpec spec = paper_sphere_spec();
  spec.size = {40, 36, 44};
  spec.objects[0].centre = {19.3, 17.8, 21.6};
  spec.objects[0].semi_axes = {11, 10, 12};
  spec.background = low + 0.1 * (high - low);
  spec.objects[0].intensity = 0.8 * (high - low);
  spec.psf_sigma_mm = 1;
  spec.noise_sigma = 0.02 * (high - low);
  return render_phantom(spec);
}

void expect_jets_equal(const GaussianSampler& a, const GaussianSampler& b, std::uint32_t seed) {
  std::mt19937 rng(seed);
  const auto& n = a.volume().size();
  // Points inside, near and beyond the borders (the replicated-border path).
  std::uniform_real_distribution<double> x(-3, n[0] + 2), y(-3, n[1] + 2), z(-3, n[2] + 2);
  for (int i = 0; i < 200; ++i) {
    const Vec3 p = a.volume().index_to_world({x(rng), y(rng), z(rng)});
    const double sigma = 0.6 + 0.02 * i;
    const ScaleSpaceJet ja = a.sample(p, sigma, 2), jb = b.sample(p, sigma, 2);
    ASSERT_EQ(ja.value, jb.value) << "at sample " << i;
    for (int r = 0; r < 3; ++r) {
      ASSERT_EQ(ja.gradient[r], jb.gradient[r]);
      for (int c = 0; c < 3; ++c) ASSERT_EQ(ja.hessian[r][c], jb.hessian[r][c]);
    }
  }
}

}  // namespace

TEST(VolumeTypes, Int16NrrdIsReadAsInt16) {
  const std::string dir = scratch_dir("int16nrrd");
  const std::array<int, 3> n{9, 7, 5};
  const std::vector<std::int16_t> voxels = ramp_int16(n);
  write_text(dir + "/v.nrrd",
             "NRRD0004\ntype: short\ndimension: 3\nsizes: 9 7 5\nspacings: 0.5 0.75 2\n"
             "endian: little\nencoding: raw\n\n" +
                 bytes_of(voxels));
  const Volume v = read_volume(dir + "/v.nrrd");
  EXPECT_EQ(v.voxel_type(), VoxelType::Int16);
  EXPECT_EQ(v.bytes(), 2 * v.voxel_count());
  ASSERT_EQ(v.voxel_count(), voxels.size());
  for (std::size_t i = 0; i < voxels.size(); ++i) ASSERT_EQ(v.value(i), voxels[i]) << i;
  EXPECT_EQ(v.at(8, 0, 0), -12.0f);
  EXPECT_EQ(v.value_range(), std::make_pair(-38.0f, 16.0f));
  EXPECT_THROW(v.data(), std::logic_error);  // float-only access fails loudly
}

TEST(VolumeTypes, UInt8NiftiIsReadAsUInt8) {
  const std::string dir = scratch_dir("uint8nii");
  std::vector<std::uint8_t> voxels(6 * 5 * 4);
  for (std::size_t i = 0; i < voxels.size(); ++i) voxels[i] = static_cast<std::uint8_t>(i * 37);
  write_text(dir + "/v.nii", nifti({6, 5, 4}, 2, 8, 0.0f, 0.0f, bytes_of(voxels)));
  const Volume v = read_volume(dir + "/v.nii");
  EXPECT_EQ(v.voxel_type(), VoxelType::UInt8);
  EXPECT_EQ(v.bytes(), v.voxel_count());
  ASSERT_EQ(v.voxel_count(), voxels.size());
  for (std::size_t i = 0; i < voxels.size(); ++i) ASSERT_EQ(v.value(i), voxels[i]) << i;
  EXPECT_NEAR(v.spacing().z, 1.0, 1e-6);
}

TEST(VolumeTypes, ScaledNiftiSamplesToScaledValues) {
  // ITK's NIfTI reader applies scl_slope/scl_inter into float: the volume is float, holding
  // 2 x - 1000, and samples as 2 x - 1000 of the stored integers.
  const std::string dir = scratch_dir("scalednii");
  const std::array<int, 3> n{12, 11, 10};
  const std::vector<std::int16_t> stored = ramp_int16(n);
  write_text(dir + "/raw.nii", nifti(n, 4, 16, 1.0f, 0.0f, bytes_of(stored)));
  write_text(dir + "/scaled.nii", nifti(n, 4, 16, 2.0f, -1000.0f, bytes_of(stored)));
  const Volume raw = read_volume(dir + "/raw.nii");
  const Volume scaled = read_volume(dir + "/scaled.nii");
  EXPECT_EQ(raw.voxel_type(), VoxelType::Int16);
  EXPECT_EQ(scaled.voxel_type(), VoxelType::Float32);
  for (std::size_t i = 0; i < stored.size(); ++i)
    ASSERT_EQ(scaled.value(i), 2.0f * stored[i] - 1000.0f) << i;
  const GaussianSampler a(raw), b(scaled);
  for (const Vec3 index : {Vec3{5.3, 4.1, 4.7}, Vec3{0.2, 9.6, 1.1}, Vec3{7.5, 2.5, 8.9}}) {
    const Vec3 p = raw.index_to_world(index);
    const ScaleSpaceJet ja = a.sample(p, 1.3, 2), jb = b.sample(p, 1.3, 2);
    EXPECT_NEAR(jb.value, 2 * ja.value - 1000, 1e-3);
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(jb.gradient[r], 2 * ja.gradient[r], 1e-4);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(jb.hessian[r][c], 2 * ja.hessian[r][c], 1e-4);
    }
  }
}

// The sampler's kernels are exact on ramps (first derivatives) and parabolas (second ones):
// on polynomial volumes its jets must be the polynomial's own, at kernel widths of one vector
// (16 taps), two (17-32), and several blocks of 32 (33 and over), on grids wider and narrower
// than a block, with anisotropic spacing. A column mixed up between blocks or lanes breaks it.
TEST(VolumeTypes, SamplerIsExactOnRampsAndParabolasAtEveryKernelWidth) {
  struct Case {
    std::array<int, 3> size;
    double sigma_voxels;  // along x; taps 8 sigma + 1 or 2
  };
  const Case cases[] = {{{40, 30, 30}, 1.7}, {{40, 30, 30}, 1.9},  {{60, 40, 40}, 3.6},
                        {{60, 40, 40}, 4.0}, {{100, 60, 60}, 8.2}, {{24, 24, 24}, 1.2}};
  std::mt19937 rng(5);
  for (const Case& c : cases) {
    const Vec3 spacing{0.5, 0.8, 0.7};
    const double sigma_mm = c.sigma_voxels * spacing.x;
    const Mat3 identity{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
    Volume ramp(c.size, spacing, {0, 0, 0}, identity), parabola = ramp;
    for (int k = 0; k < c.size[2]; ++k)
      for (int j = 0; j < c.size[1]; ++j)
        for (int i = 0; i < c.size[0]; ++i) {
          const double x = i * spacing.x, y = j * spacing.y, z = k * spacing.z;
          ramp.data()[ramp.offset(i, j, k)] = static_cast<float>(3 * x - 2 * y + 5 * z);
          parabola.data()[parabola.offset(i, j, k)] =
              static_cast<float>(0.5 * x * x + 0.25 * y * y - 0.2 * z * z + 0.3 * x * y);
        }
    const GaussianSampler on_ramp(ramp), on_parabola(parabola);
    // Points whose kernels stay inside the grid (no border replication).
    auto inside = [&](int a) {
      const double reach = 4 * sigma_mm / spacing[a] + 2;
      return std::uniform_real_distribution<double>(reach, c.size[a] - 1 - reach)(rng) * spacing[a];
    };
    SCOPED_TRACE("sigma " + std::to_string(c.sigma_voxels) + " voxels, x size " +
                 std::to_string(c.size[0]));
    for (int n = 0; n < 20; ++n) {
      const Vec3 p{inside(0), inside(1), inside(2)};
      const ScaleSpaceJet r = on_ramp.sample(p, sigma_mm, 1);
      EXPECT_NEAR(r.gradient.x, 3, 1e-4);
      EXPECT_NEAR(r.gradient.y, -2, 1e-4);
      EXPECT_NEAR(r.gradient.z, 5, 1e-4);
      const ScaleSpaceJet q = on_parabola.sample(p, sigma_mm, 2);
      EXPECT_NEAR(q.hessian[0][0], 1.0, 1e-4);
      EXPECT_NEAR(q.hessian[1][1], 0.5, 1e-4);
      EXPECT_NEAR(q.hessian[2][2], -0.4, 1e-4);
      EXPECT_NEAR(q.hessian[0][1], 0.3, 1e-4);
      EXPECT_NEAR(q.hessian[0][2], 0.0, 1e-4);
      EXPECT_NEAR(q.hessian[1][2], 0.0, 1e-4);
    }
  }
}

TEST(VolumeTypes, SamplerOnIntegerVoxelsEqualsTheFloatCopy) {
  // Integer values are exact in float, so the jets must be bit for bit those of a float copy.
  const struct {
    VoxelType type;
    double low, high;
  } cases[] = {{VoxelType::Int16, -1000, 3000},
               {VoxelType::UInt16, 0, 60000},
               {VoxelType::UInt8, 0, 250},
               {VoxelType::Int8, -120, 120}};
  std::uint32_t seed = 1;
  for (const auto& c : cases) {
    const Volume stored = convert_voxels(noisy_sphere(c.low, c.high), c.type);
    ASSERT_EQ(stored.voxel_type(), c.type);
    const Volume copy = convert_voxels(stored, VoxelType::Float32);
    EXPECT_GT(copy.value_range().second - copy.value_range().first, 0.5 * (c.high - c.low));
    SCOPED_TRACE(voxel_type_name(c.type));
    expect_jets_equal(GaussianSampler(stored), GaussianSampler(copy), seed++);
  }
}

TEST(VolumeTypes, EdgeDetectionOnInt16PhantomEqualsTheFloatOne) {
  PhantomSpec spec = paper_sphere_spec();
  spec.objects[0].intensity = 800;
  spec.background = -200;
  spec.psf_sigma_mm = 1;
  spec.noise_sigma = 15;
  const Volume as_int16 = convert_voxels(render_phantom(spec), VoxelType::Int16);
  const Volume as_float = convert_voxels(as_int16, VoxelType::Float32);
  ASSERT_EQ(as_int16.bytes() * 2, as_float.bytes());
  InitialMeshSpec ms;
  ms.max_deviation_mm = 3;
  ms.seed = 11;
  Mesh a = initial_mesh(spec.objects[0], ms), b = a;
  EdgeDetectorParams p;
  p.max_distance_mm = 3;
  ScaleSpaceEdgeDetector(as_int16, p).apply(a);
  ScaleSpaceEdgeDetector(as_float, p).apply(b);
  const Mesh start = initial_mesh(spec.objects[0], ms);
  double moved = 0, differ = 0;
  for (std::size_t v = 0; v < a.vertex_count(); ++v) {
    moved = std::max(moved, norm(a.position(v) - start.position(v)));
    differ = std::max(differ, norm(a.position(v) - b.position(v)));
  }
  EXPECT_GT(moved, 0.5);  // ED did move the vertices
  EXPECT_LE(differ, 1e-9);
}

TEST(VolumeTypes, WritingKeepsOrConvertsTheType) {
  const std::string dir = scratch_dir("typedwrite");
  const Volume stored = convert_voxels(noisy_sphere(-1000, 3000), VoxelType::Int16);
  write_volume(stored, dir + "/same.nrrd", VoxelType::Int16);  // borrows the buffer
  write_volume(stored, dir + "/float.nii.gz", VoxelType::Float32);
  const Volume same = read_volume(dir + "/same.nrrd"),
               as_float = read_volume(dir + "/float.nii.gz");
  EXPECT_EQ(same.voxel_type(), VoxelType::Int16);
  EXPECT_EQ(as_float.voxel_type(), VoxelType::Float32);
  for (std::size_t i = 0; i < stored.voxel_count(); i += 7) {
    ASSERT_EQ(same.value(i), stored.value(i));
    ASSERT_EQ(as_float.value(i), stored.value(i));
  }
  EXPECT_THROW(write_volume(stored, dir + "/u8.nrrd", VoxelType::UInt8), InvalidParameter);
  // A DICOM series (16-bit slices, no rescale) reads back as int16.
  write_dicom_series(stored, dir + "/series");
  const Volume dicom = read_volume(dir + "/series");
  EXPECT_EQ(dicom.voxel_type(), VoxelType::Int16);
  for (std::size_t i = 0; i < stored.voxel_count(); i += 7)
    ASSERT_EQ(dicom.value(i), stored.value(i));
}

// Writing as 16-bit rounds and saturates, as convert_voxels does: a float 40000 is 32767, not
// the wrapped -25536 a plain cast gives (a bright object would read back dark).
TEST(VolumeTypes, WritingAs16BitSaturates) {
  const std::string dir = scratch_dir("saturate");
  Volume v = noisy_sphere(0, 100);
  const float values[] = {40000.0f, -40000.0f, 1.6f, -2.5f};
  for (std::size_t i = 0; i < 4; ++i) v.data()[i] = values[i];
  write_volume(v, dir + "/s.nrrd", VoxelType::Int16);
  const Volume back = read_volume(dir + "/s.nrrd");
  ASSERT_EQ(back.voxel_type(), VoxelType::Int16);
  EXPECT_EQ(back.value(0), 32767.0f);
  EXPECT_EQ(back.value(1), -32768.0f);
  EXPECT_EQ(back.value(2), 2.0f);
  EXPECT_EQ(back.value(3), -3.0f);  // std::round: halves away from zero
}

TEST(VolumeTypes, RescaledDicomIsReadAsInt16WithItsRescaleApplied) {
  // RescaleIntercept -1024 (slope 1 or 2) on 16-bit stored pixels: GDCM widens to 32 bits
  // (the stored range, rescaled, would overflow int16); the values fit, so the series is kept
  // as int16, slice by slice. Slope 2 stores v / 2 + 512: even values stay exact.
  const std::string dir = scratch_dir("rescaleddicom");
  Volume even = convert_voxels(noisy_sphere(-1000, 3000), VoxelType::Float32);
  for (float& x : even.data()) x = 2 * std::round(x / 2);
  write_dicom_series(even, dir + "/intercept", {1, -1024});
  write_dicom_series(even, dir + "/slope", {2, -1024});
  for (const char* name : {"intercept", "slope"}) {
    SCOPED_TRACE(name);
    const Volume v = read_volume(dir + "/" + name);
    EXPECT_EQ(v.voxel_type(), VoxelType::Int16);
    ASSERT_EQ(v.voxel_count(), even.voxel_count());
    for (std::size_t i = 0; i < even.voxel_count(); ++i) ASSERT_EQ(v.value(i), even.value(i)) << i;
  }
}

TEST(VolumeTypes, ReadingInt16NeedsNoFloatCopy) {
  // 256^3 int16 is 32 MiB; read as float with ITK converting it was 32 + 64 MiB. The read runs
  // in a child process so that its peak RSS is its own.
  const std::string dir = scratch_dir("int16rss");
  {
    std::vector<std::int16_t> voxels(std::size_t{256} * 256 * 256);
    for (std::size_t i = 0; i < voxels.size(); ++i) voxels[i] = static_cast<std::int16_t>(i % 4001);
    std::ofstream out(dir + "/big.nrrd", std::ios::binary);
    out << "NRRD0004\ntype: short\ndimension: 3\nsizes: 256 256 256\nendian: little\n"
           "encoding: raw\n\n";
    out.write(reinterpret_cast<const char*>(voxels.data()),
              static_cast<std::streamsize>(voxels.size() * 2));
  }
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    rusage before{};
    getrusage(RUSAGE_SELF, &before);
    const Volume v = read_volume(dir + "/big.nrrd");
    rusage after{};
    getrusage(RUSAGE_SELF, &after);
    const bool typed = v.voxel_type() == VoxelType::Int16 && v.value(4001 + 17) == 17.0f;
    // ru_maxrss is in KiB; exit status: 0 ok, 1 wrong type or value, 2 too much memory.
    _exit(!typed ? 1 : after.ru_maxrss - before.ru_maxrss > 48 * 1024 ? 2 : 0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: not read as int16; 2: peak RSS grew by > 48 MiB";
}
