#pragma once
// Triangle quality measures of METHOD.md section 3. Read-only.
#include <array>
#include <map>

#include "refine/core/vec3.h"

namespace refine {

class Mesh;

struct TriangleQuality {
  double q_area = 0;    // 4 sqrt(3) A / (|e1|^2 + |e2|^2 + |e3|^2): 1 equilateral, 0 degenerate
  double q_angle = 0;   // smallest / largest angle
  double q_length = 0;  // shortest / longest edge
  double min_angle_deg = 0, max_angle_deg = 0;
};

TriangleQuality triangle_quality(const Vec3& a, const Vec3& b, const Vec3& c);
// TriangleQuality::q_area alone, without the angles (the guards of every collapse need it).
double q_area(const Vec3& a, const Vec3& b, const Vec3& c);
// TriangleQuality::min_angle_deg alone, computed the same way (the same value to the bit, so
// that the operators' tests of a target agree with the rows').
double smallest_angle_deg(const Vec3& a, const Vec3& b, const Vec3& c);

struct Statistic {
  double mean = 0, min = 0, p5 = 0, max = 0;  // p5: 5th percentile
};

struct MeshQuality {
  Statistic q_area, q_angle, q_length, min_angle_deg, max_angle_deg;
  std::array<int, 10> q_area_histogram{};  // bins [0, 0.1), ..., [0.9, 1.0]
  std::map<int, int> valence_histogram;    // valence -> number of vertices
  Statistic edge_mm;                       // edge lengths, mm
};

// `threads` as in parallel_for (1: this thread only); the result does not depend on it.
MeshQuality measure_quality(const Mesh& mesh, int threads = 1);

// What a step's row reports of MeshQuality, the same values to the bit, without the
// percentiles, histograms, valences and largest angles that only the run's first and last
// measurements need (a remeshing run measures 50 rows or more).
struct RowQuality {
  double mean_q_area = 0, min_q_area = 0, mean_min_angle_deg = 0, min_angle_deg = 0;
  double mean_edge_mm = 0;
};
RowQuality measure_row_quality(const Mesh& mesh, int threads = 1);

}  // namespace refine
