#pragma once
// What the studies' scenes share.
#include <vrquad/raycast/problem/camera.hpp>

namespace vrquad::studies {

// The paper's camera on the unit cube (section 6.2): parallel rays along +z over the window
// [0.5 - half, 0.5 + half]^2 of the front face, or perspective from the eye (0.5, 0.5, -2) through
// the window [-half, half]^2 about the face's centre (focal distance 2). half = 0.5 is the whole
// face; a smaller window keeps every ray entering through it.
inline Camera paper_camera(Projection projection, double half = 0.5) {
  Camera c;
  if (projection == Projection::parallel) {
    c.u_lo = c.v_lo = 0.5 - half;
    c.u_hi = c.v_hi = 0.5 + half;
  } else {
    c.projection = Projection::perspective;
    c.center = Vec3(0.5, 0.5, 0);
    c.u_lo = c.v_lo = -half;
    c.u_hi = c.v_hi = half;
    c.focal = 2;
  }
  return c;
}

}  // namespace vrquad::studies
