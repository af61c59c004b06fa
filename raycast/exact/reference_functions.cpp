// The known solutions' own evaluation of what they integrate (reference_functions.hpp).
#include "reference_functions.hpp"

#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>

namespace vrquad::detail {

Long reference_transfer(const TransferFunction& f, Long s) {
  using K = TransferFunction::Kind;
  const Long scale = f.scale();
  const std::vector<double>& x = f.table_x();
  const std::vector<double>& y = f.table_y();
  switch (f.kind()) {
    case K::identity: return scale * s;
    case K::constant: return scale;
    case K::sin: return scale * std::sin(s);
    case K::cos: return scale * std::cos(s);
    case K::ramp: {
      const Long lo = x[0], hi = x[1];
      if (s <= lo) return 0;
      if (s >= hi) return scale;
      return scale * (s - lo) / (hi - lo);
    }
    case K::piecewise_linear: {
      // Constant beyond the ends; between x_k and x_k+1 the line through their points.
      if (s <= x.front()) return scale * y.front();
      if (s >= x.back()) return scale * y.back();
      for (std::size_t k = 0; k + 1 < x.size(); ++k)
        if (s >= x[k] && s <= x[k + 1]) {
          const Long w = (s - Long(x[k])) / (Long(x[k + 1]) - Long(x[k]));
          return scale * ((1 - w) * Long(y[k]) + w * Long(y[k + 1]));
        }
      return std::numeric_limits<Long>::quiet_NaN();  // s is NaN: the nodes increase and s lies between the ends
    }
    case K::piecewise_constant: {
      // y_k on [x_k, x_k+1): the entry of the last node at or below s, the first below the table.
      std::size_t at = 0;
      for (std::size_t k = 0; k < x.size(); ++k)
        if (x[k] <= s) at = k;
      return scale * Long(y[at]);
    }
    case K::opacity: {
      // tau = -ln(1 - alpha(s)) / d_ref, with 1 / d_ref the function's scale.
      const Long a = reference_transfer(*f.opacity(), s);
      if (!(a >= 0 && a <= 1))
        throw std::domain_error("reference_transfer: an opacity " + std::to_string(double(a)) + " outside [0, 1]");
      return a == 1 ? HUGE_VALL : -std::log1p(-a) * scale;
    }
  }
  throw std::logic_error("reference_transfer: unknown transfer function kind");
}

bool reference_affine_on(const TransferFunction& f, double lo, double hi) {
  using K = TransferFunction::Kind;
  switch (f.kind()) {
    case K::identity:
    case K::constant: return true;
    case K::ramp:
    case K::piecewise_linear:
      if (f.table_x().size() == 1) return true;  // one entry: a constant
      for (const double x : f.table_x())
        if (x > lo && x < hi) return false;
      return true;
    default: return false;
  }
}

std::vector<double> reference_breakpoints(const TransferFunction& f) {
  using K = TransferFunction::Kind;
  switch (f.kind()) {
    case K::opacity: return reference_breakpoints(*f.opacity());
    case K::ramp:
    case K::piecewise_linear:
    case K::piecewise_constant: return f.table_x();
    default: return {};
  }
}

bool reference_same(const TransferFunction& a, const TransferFunction& b) {
  if (a.kind() != b.kind() || a.scale() != b.scale() || a.table_x() != b.table_x() || a.table_y() != b.table_y())
    return false;
  if (!a.opacity() || !b.opacity()) return !a.opacity() && !b.opacity();
  return reference_same(*a.opacity(), *b.opacity());
}

Long reference_field(const TrilinearPolynomial& f, const Vec3& p) {
  const Long x = p.x(), y = p.y(), z = p.z();
  const auto& c = f.coef;
  return Long(c[0]) + Long(c[1]) * x + Long(c[2]) * y + Long(c[3]) * z + Long(c[4]) * x * y + Long(c[5]) * x * z +
         Long(c[6]) * y * z + Long(c[7]) * x * y * z;
}

Long reference_field(const ZCosXY&, const Vec3& p) {
  const Long x = p.x(), y = p.y(), z = p.z();
  return z * std::cos(x * y);
}

std::optional<Cubic> reference_along(const TrilinearPolynomial& f, const Ray& r) {
  const Long ox = r.origin.x(), oy = r.origin.y(), oz = r.origin.z();
  const Long ux = r.direction.x(), uy = r.direction.y(), uz = r.direction.z();
  // k0 + k1 x + k2 y + k3 z + k4 xy + k5 xz + k6 yz + k7 xyz, with (ox + ux l)(oy + uy l) =
  // ox oy + (ox uy + oy ux) l + ux uy l^2 and the triple product alike.
  Long k[8];
  for (int i = 0; i < 8; ++i) k[i] = f.coef[i];
  const Long c0 = k[0] + k[1] * ox + k[2] * oy + k[3] * oz + k[4] * ox * oy + k[5] * ox * oz + k[6] * oy * oz +
                  k[7] * ox * oy * oz;
  const Long c1 = k[1] * ux + k[2] * uy + k[3] * uz + k[4] * (ox * uy + oy * ux) + k[5] * (ox * uz + oz * ux) +
                  k[6] * (oy * uz + oz * uy) + k[7] * (ux * oy * oz + ox * uy * oz + ox * oy * uz);
  const Long c2 = k[4] * ux * uy + k[5] * ux * uz + k[6] * uy * uz + k[7] * (ux * uy * oz + ux * oy * uz + ox * uy * uz);
  const Long c3 = k[7] * ux * uy * uz;
  return Cubic{{double(c0), double(c1), double(c2), double(c3)}};
}

std::optional<Cubic> reference_along(const ZCosXY&, const Ray& r) {
  if (r.direction.x() != 0 || r.direction.y() != 0) return std::nullopt;
  const Long c = std::cos(Long(r.origin.x()) * Long(r.origin.y()));
  return Cubic{{double(c * Long(r.origin.z())), double(c * Long(r.direction.z())), 0, 0}};
}

Vec3 reference_gradient_of(const TrilinearPolynomial& f, const Vec3& p) {
  const Long x = p.x(), y = p.y(), z = p.z();
  const auto& c = f.coef;
  const Long dx = Long(c[1]) + Long(c[4]) * y + Long(c[5]) * z + Long(c[7]) * y * z;
  const Long dy = Long(c[2]) + Long(c[4]) * x + Long(c[6]) * z + Long(c[7]) * x * z;
  const Long dz = Long(c[3]) + Long(c[5]) * x + Long(c[6]) * y + Long(c[7]) * x * y;
  return Vec3(double(dx), double(dy), double(dz));
}

Vec3 reference_gradient_of(const ZCosXY&, const Vec3& p) {
  const Long x = p.x(), y = p.y(), z = p.z(), s = std::sin(x * y);
  return Vec3(double(-z * y * s), double(-z * x * s), double(std::cos(x * y)));
}

double reference_shading_factor(const Shading& sh, const Vec3& g, const Vec3& view) {
  const Long gx = g.x(), gy = g.y(), gz = g.z();
  const Long length = std::sqrt(gx * gx + gy * gy + gz * gz);
  if (!(length > 0)) return sh.ambient;
  const Long scale = sh.normalize ? 1 / length : 1;
  const Long n[3] = {gx * scale, gy * scale, gz * scale};
  const auto lit = [&](Long c) { return sh.two_sided ? std::abs(c) : (c > 0 ? c : Long(0)); };
  const Long L[3] = {sh.light.x(), sh.light.y(), sh.light.z()};
  Long factor = Long(sh.ambient) + Long(sh.diffuse) * lit(n[0] * L[0] + n[1] * L[1] + n[2] * L[2]);
  if (sh.specular > 0) {
    const Long H[3] = {L[0] + Long(view.x()), L[1] + Long(view.y()), L[2] + Long(view.z())};
    const Long h = std::sqrt(H[0] * H[0] + H[1] * H[1] + H[2] * H[2]);
    if (h > 0) factor += Long(sh.specular) * std::pow(lit((n[0] * H[0] + n[1] * H[1] + n[2] * H[2]) / h), Long(sh.shininess));
  }
  return double(factor);
}

}  // namespace vrquad::detail
