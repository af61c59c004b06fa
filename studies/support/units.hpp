#pragma once
// The opacity-units transformations (certify's `units` tests, the mutation study's scaled box): two
// changes of a scene that leave its exact image as it is, so that a renderer whose opacity is tied to
// the box's extent, the grid's size or the number of samples, rather than to distance, shows it,
// where a step refinement alone sees such a renderer converge (to the wrong image).
//
//   scaled(s, lambda)  every length times lambda (the box, the grid's box, the image plane's
//                      position, the window, the focal distance, the step, a sample offset) and tau
//                      divided by lambda. A ray's chord is lambda times as long and its optical depth
//                      int tau / lambda dl the same, so T(D) and I = int C tau T dl are unchanged
//                      (substitute l = lambda l'); a renderer that takes the same steps at the same
//                      relative positions gives the same image to rounding.
//   resampled(s)       the grid refined by the two-scale relation (Grid::refined): the same function
//                      on more samples, at the same step.
#include <stdexcept>
#include <variant>

#include <vrquad/raycast/problem/scene.hpp>

namespace vrquad::studies {

inline Scene scaled(const Scene& s, double lambda) {
  if (!(lambda > 0)) throw std::invalid_argument("scaled: lambda must be > 0");
  const Grid* g = std::get_if<Grid>(&s.field);
  if (!g) throw std::invalid_argument("scaled: the scene's field must be a grid");
  if (s.shading) throw std::invalid_argument("scaled: a shaded scene's gradients change with the lengths");
  Scene out = s;
  out.box = Box{lambda * s.box.lo, lambda * s.box.hi};
  out.field = Grid(Box{lambda * g->box().lo, lambda * g->box().hi}, g->sizes(), g->values(), g->centering());
  out.camera.center = lambda * s.camera.center;
  out.camera.u_lo = lambda * s.camera.u_lo, out.camera.u_hi = lambda * s.camera.u_hi;
  out.camera.v_lo = lambda * s.camera.v_lo, out.camera.v_hi = lambda * s.camera.v_hi;
  out.camera.focal = lambda * s.camera.focal;
  out.step = lambda * s.step;
  out.effects.sample_offset = lambda * s.effects.sample_offset;
  out.tau = s.tau.scaled(1 / lambda);
  return out;
}

inline Scene resampled(const Scene& s) {
  const Grid* g = std::get_if<Grid>(&s.field);
  if (!g) throw std::invalid_argument("resampled: the scene's field must be a grid");
  Scene out = s;
  out.field = g->refined();
  return out;
}

}  // namespace vrquad::studies
