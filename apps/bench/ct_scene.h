#pragma once
// The benchmark's CT-like scene: five non-overlapping objects of different curvature in an
// n^3 volume of 1 mm voxels, blurred, noisy and stored as 16-bit integers, with an initial
// mesh per object whose subdivision level keeps the triangle size (about 0.6 mm^2) the same
// at every volume size: about 14k vertices at 128^3, 55k at 256^3, 220k at 512^3.
#include <string>
#include <vector>

#include "refine/mesh/mesh.h"
#include "refine/volume/volume.h"

namespace refine::bench {

struct CtScene {
  Volume volume;
  Mesh initial;  // all objects' initial meshes in one file, one component each
};

// `level_shift` changes every object's subdivision level: +1 is 4x the vertices of the
// default for this n, -1 a quarter (the scaling rows hold the mesh or the volume fixed).
CtScene make_ct_scene(int n, double max_deviation_mm, int level_shift = 0);

// The scene's objects, blur and noise in an n^3 volume of `spacing_mm` voxels (the objects scaled
// with it): a fine CT whose iso-surface at 500 has about 10.4 n^2 triangles (5.09M at n = 700).
Volume make_fine_ct_volume(int n, double spacing_mm);

// A whole-body-like n x n x `slices` volume: `copies` of the scene's objects (as at n^3)
// stacked along z, evenly spaced; 512 x 512 x 2000 with 2 copies is a 1 GB 16-bit volume
// with about 440k vertices.
CtScene make_whole_body_scene(int n, int slices, int copies, double max_deviation_mm);

}  // namespace refine::bench
