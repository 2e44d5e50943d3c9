#include "refine/mask/mask_components.h"

#include <cstdint>
#include <numeric>
#include <vector>

namespace refine {
namespace {

// The voxels of one side as maximal runs along x, row by row, with union-find over the runs:
// one sequential pass over the mask and work in the number of runs, not of voxels (a flood
// fill visiting 134M voxels of a 512^3 scan one by one took seconds per pass).
class SideRuns {
 public:
  SideRuns(const InsideMask& m, bool side) : n_(m.size) {
    const int rows = n_[1] * n_[2];
    row_start_.reserve(rows + 1);
    for (int k = 0; k < n_[2]; ++k)
      for (int j = 0; j < n_[1]; ++j) {
        row_start_.push_back(static_cast<int>(runs_.size()));
        const std::uint8_t* row = &m.inside[m.offset(0, j, k)];
        for (int i = 0; i < n_[0];) {
          if (bool(row[i]) != side) {
            ++i;
            continue;
          }
          const int begin = i;
          while (i < n_[0] && bool(row[i]) == side) ++i;
          runs_.push_back({begin, i - 1});
        }
      }
    row_start_.push_back(static_cast<int>(runs_.size()));
    // One more node: the outside beyond the grid.
    parent_.resize(runs_.size() + 1);
    std::iota(parent_.begin(), parent_.end(), 0);
    // Each row meets the rows at +(0,1,0), +(0,0,1) and +(0,1,1), where a voxel at i touches
    // i and i + 1 (the Kuhn neighbours +(0,1,0), +(1,1,0); +(0,0,1), +(1,0,1); +(0,1,1),
    // +(1,1,1)); the other six neighbours are these seen from the other side.
    for (int k = 0; k < n_[2]; ++k)
      for (int j = 0; j < n_[1]; ++j) {
        if (j + 1 < n_[1]) join_rows(row(j, k), row(j + 1, k));
        if (k + 1 < n_[2]) join_rows(row(j, k), row(j, k + 1));
        if (j + 1 < n_[1] && k + 1 < n_[2]) join_rows(row(j, k), row(j + 1, k + 1));
      }
  }

  int outside_node() const { return static_cast<int>(runs_.size()); }

  // Joins every run that touches the grid's border with the outside beyond it.
  void join_border() {
    for (int k = 0; k < n_[2]; ++k)
      for (int j = 0; j < n_[1]; ++j) {
        const bool border_row = j == 0 || k == 0 || j == n_[1] - 1 || k == n_[2] - 1;
        const int r = row(j, k);
        for (int q = row_start_[r]; q < row_start_[r + 1]; ++q)
          if (border_row || runs_[q].begin == 0 || runs_[q].end == n_[0] - 1)
            unite(q, outside_node());
      }
  }

  // Distinct components among the runs (and the outside node, with `with_outside`).
  int count(bool with_outside) {
    int c = with_outside ? 1 : 0;
    for (int q = 0; q < outside_node(); ++q)
      c += find(q) == q && (!with_outside || find(q) != find(outside_node()));
    return c;
  }

  template <class Fn>
  void for_each_run(Fn&& fn) {  // fn(j, k, begin, end, run index)
    for (int k = 0; k < n_[2]; ++k)
      for (int j = 0; j < n_[1]; ++j) {
        const int r = row(j, k);
        for (int q = row_start_[r]; q < row_start_[r + 1]; ++q)
          fn(j, k, runs_[q].begin, runs_[q].end, q);
      }
  }

  int find(int x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }

 private:
  struct Run {
    int begin, end;  // inclusive
  };

  int row(int j, int k) const { return k * n_[1] + j; }

  // The smaller root becomes the parent: the same forest whatever the order of the unions.
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (a < b)
      parent_[b] = a;
    else
      parent_[a] = b;
  }

  // Unites the runs of row r with those of the next row s that a voxel of r at i touches at i
  // or i + 1: run [a, b] of r meets run [c, d] of s when c <= b + 1 and d >= a.
  void join_rows(int r, int s) {
    int p = row_start_[r], q = row_start_[s];
    const int p_end = row_start_[r + 1], q_end = row_start_[s + 1];
    while (p < p_end && q < q_end) {
      const Run& a = runs_[p];
      const Run& b = runs_[q];
      if (b.begin <= a.end + 1 && b.end >= a.begin) unite(p, q);
      if (a.end + 1 < b.end)
        ++p;
      else
        ++q;
    }
  }

  std::array<int, 3> n_;
  std::vector<Run> runs_;
  std::vector<int> row_start_;
  std::vector<int> parent_;
};

}  // namespace

int count_components(const InsideMask& mask, bool inside) {
  SideRuns runs(mask, inside);
  if (inside) return runs.count(false);
  runs.join_border();
  return runs.count(true);
}

CavityCount fill_cavities(InsideMask& mask) {
  SideRuns runs(mask, false);
  runs.join_border();
  CavityCount out;
  out.cavities = runs.count(true) - 1;
  if (out.cavities == 0) return out;
  const int outside = runs.find(runs.outside_node());
  runs.for_each_run([&](int j, int k, int begin, int end, int q) {
    if (runs.find(q) == outside) return;
    for (int i = begin; i <= end; ++i) mask.inside[mask.offset(i, j, k)] = 1;
    out.voxels += end - begin + 1;
  });
  return out;
}

}  // namespace refine
