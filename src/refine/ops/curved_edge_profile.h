#pragma once
// The gradient profile across a curved, blurred edge, for the detector's bias estimate
// (edge_dislocation.cpp). Along the normal t (towards the bright side) the gradient of a
// Gaussian-blurred step on a paraboloid is g(t) = E[phi_s(t - h)], h = 1/2 sum_i a_i u_i^2
// with u_i standard normal: s is the blur's variance along the normal, a_i = kappa_i s_i the
// principal curvatures (positive where the surface bends towards the bright side) times the
// tangential blur along them. On a convex object the profile is skewed: its tails either side
// of the maximum differ by a few percent, which a probe of the plateaus reads as a bias field.
namespace refine {

// ln g(t0 + k) - ln g(t0 - k), with t0 the profile's maximum, by the saddle-point
// approximation of the density of t = n + h (n ~ N(0, s)): within 9 % of the integrated
// profile while every |a_i| k <= s / 2 (cylinders and saddles included; it falls short where
// one curvature dominates beyond that, by half at |a| k = s). Beyond that bound both a_i are
// scaled down to it, so the result falls short but stays continuous. 0 for a flat edge and
// where an input is not finite.
double curved_edge_tail_asymmetry(double s, double a1, double a2, double k);

}  // namespace refine
