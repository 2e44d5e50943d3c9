// ED on one point: the stages of ScaleSpaceEdgeDetector::locate (see edge_detector.h), from
// the capture at sigma_max to the corrected edge position.
#include <algorithm>
#include <cmath>
#include <limits>

#include "refine/ops/edge_detector.h"

namespace refine {
namespace {

// The paper's window: 5 samples 0.5 sigma apart, 2 sigma wide.
constexpr int kWindowHalfSamples = 2;
constexpr double kWindowStepSigmas = 0.5;
// Above this blur times curvature (s H) the blurred-ball shift itself grows unreliable: one
// voxel length localises small objects with a smaller correction (EDGE-LOCALISATION.md).
constexpr double kSmallObjectBlurCurvature = 0.6;
// Relative tolerances on scale and distance comparisons (rounding of 2^(i/n) and sums).
constexpr double kRelativeTolerance = 1e-9;

// A search that ended at `start` with `status` (Outside, Flat) before any edge was found.
EdgeLocation not_found(const Vec3& start, EdgeStatus status) {
  EdgeLocation out;
  out.position = start;
  out.status = status;
  return out;
}

}  // namespace

double ScaleSpaceEdgeDetector::edge_strength(const Vec3& p, const Vec3& dir, double sigma) const {
  const ScaleSpaceJet j = sampler_.sample(p, sigma, 1, window_truncation(sigma));
  if (!j.inside) return -std::numeric_limits<double>::infinity();
  // Paper: the gradient modulus. Accurate: its component along the search line, so that an
  // edge of the opposite polarity (the far side of a thin wall) never wins the window.
  return params_.mode == EdgeMode::Paper ? norm(j.gradient) : dot(j.gradient, dir);
}

// The gradient maximum along the line lies where d|grad L|/dt = (g^T H d)/|g| changes sign;
// the discrete maximum brackets it within half a step on either side.
std::optional<double> ScaleSpaceEdgeDetector::refine_along_line(const Vec3& origin, const Vec3& dir,
                                                                double t, double step,
                                                                double sigma) const {
  auto slope = [&](double s) {
    const ScaleSpaceJet j = sampler_.sample(origin + dir * s, sigma, 2);
    const Vec3 hd = mul(j.hessian, dir);
    return dot(j.gradient, hd);
  };
  double a = t - step, b = t + step;
  double fa = slope(a), fb = slope(b);
  if (!(fa > 0 && fb < 0)) return std::nullopt;
  // Illinois variant of regula falsi: superlinear and always bracketed. 60 iterations are
  // far more than the 1e-5 voxel tolerance needs; they only bound a pathological profile.
  // It stops when the bracket is that narrow or when an estimate moved the last one by less
  // than that: one end of an Illinois bracket can stay put for long after the root is found
  // (6.6 slope samples per vertex on the 512^3 bench before this second test).
  int side = 0;
  const double tol = 1e-5 * voxel_length_;
  double previous = std::numeric_limits<double>::infinity();
  for (int it = 0; it < 60 && b - a > tol; ++it) {
    const double c = (a * fb - b * fa) / (fb - fa);
    if (std::abs(c - previous) < tol) return c;
    previous = c;
    const double fc = slope(c);
    if (fc > 0) {
      a = c;
      fa = fc;
      if (side == -1) fb *= 0.5;
      side = -1;
    } else {
      b = c;
      fb = fc;
      if (side == 1) fa *= 0.5;
      side = 1;
    }
    if (fc == 0) return c;
  }
  return (a * fb - b * fa) / (fb - fa);
}

Vec3 ScaleSpaceEdgeDetector::search_direction(const Vec3& gradient_direction,
                                              const Vec3& bright_side) const {
  // Against the object's polarity the nearest edge up the local gradient is the far side of
  // a wall; search along the normal for an edge that rises the object's way instead.
  if (params_.mode == EdgeMode::Accurate && dot(gradient_direction, bright_side) < 0)
    return bright_side;
  return gradient_direction;
}

ScaleSpaceEdgeDetector::Capture ScaleSpaceEdgeDetector::search_line(const Vec3& start, double sigma,
                                                                    const Vec3& bright_side,
                                                                    Vec3& gradient) const {
  Capture out;
  const ScaleSpaceJet j0 = sampler_.sample(start, sigma, 1, window_truncation(sigma));
  if (!j0.inside) {
    out.status = EdgeStatus::Outside;
    return out;
  }
  const double g0 = norm(j0.gradient);
  if (!(g0 > flat_threshold_)) {
    out.status = EdgeStatus::Flat;
    return out;
  }
  gradient = j0.gradient;
  out.direction = search_direction(j0.gradient / g0, bright_side);
  return out;
}

ScaleSpaceEdgeDetector::Capture ScaleSpaceEdgeDetector::capture(const Vec3& start,
                                                                double capture_mm,
                                                                double start_sigma_mm,
                                                                const Vec3& bright_side) const {
  const auto scales = scales_mm(start_sigma_mm);
  Vec3 g;
  Capture out = search_line(start, scales.front(), bright_side, g);
  if (out.status != EdgeStatus::Found) return out;
  const Vec3 dir = out.direction;
  const double start_strength = params_.mode == EdgeMode::Paper ? norm(g) : dot(g, dir);
  double centre = 0;
  bool first = true;
  for (double sigma : scales) {
    const double half = kWindowHalfSamples * kWindowStepSigmas * sigma;
    // Keep the whole window inside the region of capture [-D, D] along the line.
    if (half <= capture_mm)
      centre = std::clamp(centre, -capture_mm + half, capture_mm - half);
    else
      centre = 0;
    double best_t = centre;
    double best_value = -std::numeric_limits<double>::infinity();
    for (int k = -kWindowHalfSamples; k <= kWindowHalfSamples; ++k) {
      const double t = centre + kWindowStepSigmas * sigma * k;
      // The coarsest window's centre is the start point, sampled already.
      const double m = first && k == 0 && centre == 0 ? start_strength
                                                      : edge_strength(start + dir * t, dir, sigma);
      if (m > best_value) {
        best_value = m;
        best_t = t;
      }
    }
    if (best_value == -std::numeric_limits<double>::infinity()) {  // no sample inside
      out.status = EdgeStatus::Outside;
      return out;
    }
    centre = best_t;
    first = false;
  }
  out.centre = centre;
  return out;
}

ScaleSpaceEdgeDetector::Refinement ScaleSpaceEdgeDetector::refine_maximum(const Vec3& start,
                                                                          const Capture& c,
                                                                          double capture_mm) const {
  Refinement out;
  const double step = kWindowStepSigmas * final_sigma_;
  if (const std::optional<double> t =
          refine_along_line(start, c.direction, c.centre, step, final_sigma_)) {
    out.at = *t;
    return out;
  }
  // The finest window holds no maximum: the edge is beyond the region of capture when the
  // window sits at its end, else the profile has none (a ramp). No correction applies.
  out.at = c.centre;
  out.status = std::abs(c.centre) + step >= capture_mm * (1 - kRelativeTolerance)
                   ? EdgeStatus::CaptureLimit
                   : EdgeStatus::Unbracketed;
  return out;
}

ScaleSpaceEdgeDetector::Correction ScaleSpaceEdgeDetector::correct(const Vec3& start,
                                                                   const Vec3& dir,
                                                                   double at) const {
  Correction out;
  out.at = at;
  Dislocation d = dislocation_correction(start + dir * at, final_sigma_);
  double sigma = final_sigma_;
  // Next to another edge the two maxima push each other apart, and on very small objects the
  // shift is unreliable: one voxel length localises with a smaller push and a smaller
  // correction (a 3-voxel wall went from 0.32 to 0.04 voxel).
  if ((d.s_times_h > kSmallObjectBlurCurvature || d.crowded) &&
      final_sigma_ > voxel_length_ * (1 + kRelativeTolerance)) {
    if (const auto fine =
            refine_along_line(start, dir, at, kWindowStepSigmas * voxel_length_, voxel_length_)) {
      out.at = *fine;
      sigma = voxel_length_;
      d = dislocation_correction(start + dir * out.at, voxel_length_);
    }
  }
  out.shift = d.shift;
  out.parts = d.parts;
  out.parts.sigma = sigma;
  out.crowded = d.crowded;
  return out;
}

ScaleSpaceEdgeDetector::Capture ScaleSpaceEdgeDetector::track(const Vec3& start,
                                                              const Vec3& bright_side,
                                                              std::optional<double>& at) const {
  // The line capture() takes on a ladder of one scale.
  Vec3 g;
  Capture out = search_line(start, final_sigma_, bright_side, g);
  if (out.status != EdgeStatus::Found) return out;
  const Vec3 up = g / norm(g);
  // Against the polarity the window decides which edge along the normal is the object's.
  if (out.direction == up)
    at = refine_along_line(start, up, 0, kWindowStepSigmas * final_sigma_, final_sigma_);
  return out;
}

EdgeLocation ScaleSpaceEdgeDetector::locate(const Vec3& start, double capture_mm,
                                            const Vec3& bright_side,
                                            std::shared_ptr<const WallProfile>* wall,
                                            double start_sigma_mm, bool near_edge) const {
  const double start_sigma = start_sigma_mm > 0 ? std::min(start_sigma_mm, capture_mm) : capture_mm;
  // A start next to its edge at the final scale (a vertex that moved less than half of it
  // since the last ED) tracks the edge: the maximum bracketed within one window step (half a
  // sigma) either side is the bracket the final window gives when the start is within half a
  // step of the maximum, and the same root when it is within the step. The window's four
  // samples are taken only where the bracket holds no maximum (the paper protocol's second ED
  // on the 512^3 bench: 2.04 s with them, 1.81 s without).
  if (near_edge && params_.mode == EdgeMode::Accurate && scales_mm(start_sigma).size() == 1) {
    std::optional<double> at;
    const Capture c = track(start, bright_side, at);
    if (c.status != EdgeStatus::Found) return not_found(start, c.status);
    if (at) {
      EdgeLocation e = finish(start, c, {EdgeStatus::Found, *at}, capture_mm, wall);
      if (e.status == EdgeStatus::Outside) return e;
      // The far side of a wall rises against the line: the window chooses there.
      if (dot(e.normal, c.direction) > 0) {
        e.tracked = on_an_edge(e.status);
        return e;
      }
    }
  }
  const Capture c = capture(start, capture_mm, start_sigma, bright_side);
  if (c.status != EdgeStatus::Found) return not_found(start, c.status);
  const Refinement r =
      params_.mode == EdgeMode::Accurate ? refine_maximum(start, c, capture_mm) : Refinement{};
  return finish(start, c, r, capture_mm, wall);
}

std::shared_ptr<const WallProfile> ScaleSpaceEdgeDetector::probe_wall(const Vec3& p) const {
  return walls_.probe(p, [this](const Vec3& w) {
    return quadratic_form(intrinsic_blur_, w, w);  // PSF and voxel box along w
  });
}

EdgeLocation ScaleSpaceEdgeDetector::finish(const Vec3& start, const Capture& c,
                                            const Refinement& r, double capture_mm,
                                            std::shared_ptr<const WallProfile>* wall) const {
  EdgeLocation out;
  out.position = start;
  Vec3 p = start + c.direction * c.centre;
  if (params_.mode == EdgeMode::Accurate) {
    out.status = r.status;
    if (r.status == EdgeStatus::Found) {
      const Correction k = correct(start, c.direction, r.at);
      if (k.crowded) out.status = EdgeStatus::Crowded;
      p = start + c.direction * k.at + k.shift;
      out.correction = k.parts;
      out.correction.line = c.direction;
    }
  }
  // The region of capture bounds every move: the corrections above may point past it.
  const double moved = norm(p - start);
  if (moved > capture_mm) {
    p = start + (p - start) * (capture_mm / moved);
    out.status = EdgeStatus::CaptureLimit;
  }
  // Thin walls: the profile behind this edge, for the joint fit in apply(). Also at the capture
  // limit: the walls' edges push their maxima apart, beyond D where the edge itself is within.
  if (wall && probes_walls()) *wall = probe_wall(p);
  const ScaleSpaceJet jf = sampler_.sample(p, final_sigma_, 1);
  if (!jf.inside) {
    out.status = EdgeStatus::Outside;
    return out;
  }
  out.position = p;
  out.strength = norm(jf.gradient);
  out.normal = normalized(jf.gradient);
  return out;
}

}  // namespace refine
