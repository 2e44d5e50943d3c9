#pragma once
// Exact-enough predicates for "do two triangles of one mesh cross": shared by the
// self-intersection count and the guard that keeps moves from creating crossings.
#include "refine/core/vec3.h"
#include "refine/mesh/triangle_soup.h"

namespace refine {

// Does segment pq meet triangle abc (touching counts)? Coplanar configurations do not count:
// they are folds, which the inversion checks see.
inline bool segment_hits_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b,
                                  const Vec3& c) {
  const Vec3 n = cross(b - a, c - a);
  const double dp = dot(p - a, n), dq = dot(q - a, n);
  if ((dp > 0 && dq > 0) || (dp < 0 && dq < 0) || dp == dq) return false;
  const double t = dp / (dp - dq);
  const Vec3 x = p + (q - p) * t;
  const double s1 = dot(cross(b - a, x - a), n);
  const double s2 = dot(cross(c - b, x - b), n);
  const double s3 = dot(cross(a - c, x - c), n);
  return (s1 >= 0 && s2 >= 0 && s3 >= 0) || (s1 <= 0 && s2 <= 0 && s3 <= 0);
}

// Do triangles s and t of a mesh with positions P cross? Triangles sharing an edge cross
// only when coplanar (a fold: not counted here). Sharing one vertex v, they cross beyond v
// exactly when the edge of one opposite v meets the other (the intersection is a segment
// from v whose far end lies on such an edge). Disjoint ones cross when any edge of either
// meets the other.
// Is every corner of t not in s strictly on one side of s's plane? Then t meets that plane
// at most in the corners they share, and the two cannot cross (Moeller's first rejection).
template <class Positions>
bool one_side_of_plane(const Positions& P, const Triangle& s, const Triangle& t) {
  const Vec3 n = cross(P[s[1]] - P[s[0]], P[s[2]] - P[s[0]]);
  int above = 0, below = 0;
  for (int c : t) {
    if (c == s[0] || c == s[1] || c == s[2]) continue;
    const double d = dot(P[c] - P[s[0]], n);
    above += d > 0;
    below += d < 0;
    if (!(d > 0) && !(d < 0)) return false;  // on the plane (or NaN): decide the long way
  }
  return above == 0 || below == 0;
}

template <class Positions>
bool triangles_cross(const Positions& P, const Triangle& s, const Triangle& t) {
  int shared = 0, sv = -1, tv = -1;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (s[i] == t[j]) ++shared, sv = i, tv = j;
  if (shared >= 2) return false;
  if (one_side_of_plane(P, s, t) || one_side_of_plane(P, t, s)) return false;
  if (shared == 1)
    return segment_hits_triangle(P[s[(sv + 1) % 3]], P[s[(sv + 2) % 3]], P[t[0]], P[t[1]],
                                 P[t[2]]) ||
           segment_hits_triangle(P[t[(tv + 1) % 3]], P[t[(tv + 2) % 3]], P[s[0]], P[s[1]], P[s[2]]);
  for (int e = 0; e < 3; ++e)
    if (segment_hits_triangle(P[s[e]], P[s[(e + 1) % 3]], P[t[0]], P[t[1]], P[t[2]]) ||
        segment_hits_triangle(P[t[e]], P[t[(e + 1) % 3]], P[s[0]], P[s[1]], P[s[2]]))
      return true;
  return false;
}

}  // namespace refine
