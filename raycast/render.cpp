#include "render.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include <vrquad/quadrature/convergence.hpp>
#include <vrquad/quadrature/rules.hpp>

#include "exact.hpp"
#include "packet.hpp"

namespace vrquad {
namespace {

using Transmittances = std::tuple<ExactExp, ProductTransmittance>;

std::string_view trans_name(std::string_view policy_name) { return policy_name == "taylor1" ? "product" : policy_name; }

template <class List>
std::vector<RuleInfo> infos() {
  std::vector<RuleInfo> out;
  for_each_type<List>([&]<class R>(std::type_identity<R>) {
    if constexpr (Rule<R>) {
      int degree = -1;
      if constexpr (requires { R::exact_degree; }) degree = R::exact_degree;
      out.push_back({std::string(R::name), R::order, R::stochastic, R::exact_for_linear_scalar, degree});
    } else {
      out.push_back({std::string(trans_name(R::name)), R::order, false, false, -1});
    }
  });
  return out;
}

RuleInfo find(const std::vector<RuleInfo>& all, std::string_view name, const char* what) {
  for (const auto& r : all)
    if (r.name == name) return r;
  std::string known;
  for (const auto& r : all) known += (known.empty() ? "" : ", ") + r.name;
  throw std::invalid_argument("unknown " + std::string(what) + " '" + std::string(name) + "' (known: " + known + ")");
}

// Calls f(inner, outer, Trans{}) with the policies the scene names.
template <class F>
auto with_rules(const Scene& scene, F&& f) {
  step_rule(scene.inner);
  step_rule(scene.outer);
  transmittance_rule(scene.transmittance);
  std::optional<std::invoke_result_t<F, Riemann, Riemann, ExactExp>> result;
  for_each_type<StepRules>([&]<class I>(std::type_identity<I>) {
    if (I::name != scene.inner) return;
    for_each_type<StepRules>([&]<class O>(std::type_identity<O>) {
      if (O::name != scene.outer) return;
      for_each_type<Transmittances>([&]<class T>(std::type_identity<T>) {
        if (trans_name(T::name) == scene.transmittance) result.emplace(f(default_rule<I>(scene.seed, 0), default_rule<O>(scene.seed, 0), T{}));
      });
    });
  });
  return std::move(*result);
}

}  // namespace

std::vector<RuleInfo> step_rules() { return infos<StepRules>(); }
std::vector<RuleInfo> transmittance_rules() { return infos<Transmittances>(); }
RuleInfo step_rule(std::string_view name) { return find(step_rules(), name, "rule"); }
RuleInfo transmittance_rule(std::string_view name) { return find(transmittance_rules(), name, "transmittance"); }

double expected_step_order(const Scene& scene, int scalar_degree) {
  constexpr double exact = std::numeric_limits<double>::infinity();
  using K = TransferFunction::Kind;
  const bool linear = scalar_degree >= 0 && scalar_degree <= 1;
  const int tau_degree = scene.tau.kind() == K::constant ? 0 : scene.tau.kind() == K::identity ? scalar_degree : -1;
  const RuleInfo inner = step_rule(scene.inner), outer = step_rule(scene.outer);
  const bool inner_exact = (inner.exact_for_linear_scalar && linear) || (tau_degree >= 0 && tau_degree <= inner.exact_degree);
  const bool outer_exact = outer.exact_for_linear_scalar && linear;
  return std::min({inner_exact ? exact : inner.order, outer_exact ? exact : outer.order,
                   transmittance_rule(scene.transmittance).order, smoothness_order(scene)});
}

Image render(const Scene& scene) {
  if (scene.exact_rays) return exact_image(scene);
  // Grids with the node-end rule pairs take the packet caster (16 rays at a time, packet.hpp); it
  // computes the same quadrature as the generic caster, to a few eps (tests/raycast/test_packet.cpp).
  if (packet_unsupported(scene).empty()) return render_packet(scene);
  return with_rules(scene, [&]<class I, class O, class T>(I inner, O outer, T) {
    return render_image<I, O, T>(scene, inner, outer);
  });
}

Rgba cast(const Scene& scene, const Ray& ray, std::uint64_t stream) {
  if (scene.exact_rays) return exact_ray(scene, ray);
  return with_rules(scene, [&]<class I, class O, class T>(I inner, O outer, T) {
    if (scene.effects.loop_effects())
      return cast_ray<I, O, T>(scene, ray, stream, inner, outer, StandardStages{}, RendererEffects(scene.effects));
    return cast_ray<I, O, T>(scene, ray, stream, inner, outer);
  });
}

}  // namespace vrquad
