// A program outside vrquad that uses the installed rules: the paper's Riemann/Riemann pair on
// Table 1's ray must be within its first-order error of the closed form.
#include <cmath>
#include <cstdio>
#include <vrquad/quadrature/rules.hpp>
#include <vrquad/quadrature/vri.hpp>

int main() {
  const vrquad::Table1Ray<double> ray(1.0);
  const auto r = vrquad::integrate_vri<vrquad::Riemann, vrquad::Riemann>(ray, 1000);
  const double error = std::abs(r.intensity - ray.exact());
  std::printf("I = %.12f, error %.3g\n", r.intensity, error);
  return error < 1e-3 && error > 0 ? 0 : 1;
}
