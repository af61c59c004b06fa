#pragma once
// The known solution of a ray through a tetrahedral mesh (issue 33): the exact VRI of the P1 field.
//
// It shares with the walk (problem/tetrahedra.hpp) and the segment rules (quadrature/segment.hpp)
// only the mesh's data, as exact.hpp's known solutions do with the casters:
//   * the pieces: every tetrahedron clipped against its four face planes (Cyrus and Beck), in long
//     double, a plane test per face with the others' points, no adjacency and no Plucker signs;
//     the intervals sorted, and where two overlap (a ray inside a shared face, along an edge, or
//     rounding at a crossing) the part already covered is not taken again;
//   * s at a piece's ends: the barycentric weights solved again here (Cramer's rule, long double),
//     not Tetrahedra::barycentric;
//   * tau and C from reference_functions.hpp.
// On each piece s is linear in l. It is cut where s crosses a breakpoint of tau or C; on each part
//   * tau affine in s (identity, constant, ramp and linear tables between nodes): t = L (tau_a +
//     tau_b) / 2, exactly, and with C affine as well, integrating C d(-e^{-z}) by parts,
//       E = C_a - C_b e^{-t} + (C_b - C_a) / L int_0^L e^{-z(l)} dl,   z = tau_a l + (tau_b - tau_a) l^2 / (2 L),
//     one smooth integral (adaptive Gauss-Kronrod to a relative 1e-12, as exact.hpp and for its
//     reason; none for C constant);
//   * otherwise the nested adaptive reference of quadrature/reference.hpp on the part.
// Then I = sum_k T_k E_k, T_k = e^{-t} before part k.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <vrquad/raycast/problem/camera.hpp>
#include <vrquad/raycast/problem/geometry.hpp>
#include <vrquad/raycast/problem/image.hpp>
#include <vrquad/raycast/problem/tetrahedra.hpp>
#include <vrquad/raycast/problem/transfer.hpp>

namespace vrquad {

struct MeshRayValue {
  double intensity;
  double optical_depth;
};

namespace detail {
struct ReferencePiece {
  double l0, l1;  // arc length along the ray (its direction scaled to unit length), l >= 0
  std::uint32_t tet;
  double s0, s1;
};
// The ray's pieces in the mesh by clipping every tetrahedron (see the header); linear in the
// mesh's size.
std::vector<ReferencePiece> reference_mesh_pieces(const Tetrahedra& mesh, Ray ray);
}  // namespace detail

MeshRayValue exact_mesh_ray(const Tetrahedra& mesh, const TransferFunction& tau, const TransferFunction& color, const Ray& ray);

// The exact image, pixel-centre values through rays derived again from the camera's definition
// (exact.hpp, reference_pixel_ray): R = G = B = I, A = 1 - e^{-t}.
Image exact_mesh_image(const Tetrahedra& mesh, const TransferFunction& tau, const TransferFunction& color, const Camera& camera,
                       std::size_t width, std::size_t height, unsigned threads = 0);

// The exact values at the pixels' corners, a (width + 1) x (height + 1) image, corner (i, j) at
// u = u_lo + i du, v = v_hi - j dv: pixel refinement's truth (verify.hpp, corner_error).
Image exact_mesh_corners(const Tetrahedra& mesh, const TransferFunction& tau, const TransferFunction& color, const Camera& camera,
                         std::size_t width, std::size_t height, unsigned threads = 0);

}  // namespace vrquad
