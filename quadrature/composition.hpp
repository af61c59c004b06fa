#pragma once
// A composition: the four policies integrate_vri takes (vri.hpp), an inner rule for the optical
// depth, an outer rule for the emission, a transmittance approximation and the summation of the
// running sums. The policies are named here exactly once, by the type lists below and each type's
// own `name`; a composition holds its choice from each list, prints as
// "inner/outer/transmittance" (with "/summation" when it is not the default, compensated) and is
// turned back into the policy types by dispatch. Scene files, CSV files, the command line and the
// report all use these names.
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>

#include "rules.hpp"
#include "summation.hpp"

namespace vrquad {

// A summation policy template as a type, so that it can stand in a type list.
template <template <class> class S>
struct SummationPolicy {
  template <class Real>
  using type = S<Real>;
  static constexpr std::string_view name = S<double>::name;
};

using Summations = std::tuple<SummationPolicy<PlainSum>, SummationPolicy<PairwiseSum>, SummationPolicy<CompensatedSum>>;

// What a policy states about itself (rule.hpp): -1 / false where a kind of policy says nothing.
struct PolicyFacts {
  std::string_view name;
  double order = -1;
  // The order of the mean error E[I_d] - I (the bias), which a stochastic rule's own order, that of
  // its standard deviation, does not give (monte_carlo.hpp); a deterministic rule's error is its bias.
  double bias_order = -1;
  bool stochastic = false;
  bool exact_for_linear_scalar = false;
  int exact_degree = -1;  // node rules: exact for polynomial integrands up to this degree
};

// One policy chosen from the type list List, held as its index.
template <class List>
class PolicyChoice {
 public:
  static constexpr std::size_t size = std::tuple_size_v<List>;

  constexpr PolicyChoice() = default;
  template <class P>
  static constexpr PolicyChoice of() {
    PolicyChoice c;
    c.index_ = find<P>(std::make_index_sequence<size>{});
    return c;
  }
  // The i-th policy of the list.
  static constexpr PolicyChoice at(std::size_t i) {
    if (i >= size) throw std::out_of_range("PolicyChoice::at: index past the list");
    PolicyChoice c;
    c.index_ = i;
    return c;
  }
  // Throws std::invalid_argument naming `what`, the name and the names known.
  static PolicyChoice parse(std::string_view name, std::string_view what) {
    for (std::size_t i = 0; i < size; ++i)
      if (at(i).name() == name) return at(i);
    throw std::invalid_argument("unknown " + std::string(what) + " '" + std::string(name) + "' (known: " + known() + ")");
  }
  static std::string known() {
    std::string out;
    for (std::size_t i = 0; i < size; ++i) out += (i ? ", " : "") + std::string(at(i).name());
    return out;
  }

  constexpr std::size_t index() const { return index_; }
  std::string_view name() const { return facts().name; }
  PolicyFacts facts() const {
    return visit([]<class P>(std::type_identity<P>) {
      PolicyFacts f{P::name};
      if constexpr (requires { P::order; }) f.order = P::order;
      f.bias_order = f.order;
      if constexpr (requires { P::bias_order; }) f.bias_order = P::bias_order;
      if constexpr (requires { P::stochastic; }) f.stochastic = P::stochastic;
      if constexpr (requires { P::exact_for_linear_scalar; }) f.exact_for_linear_scalar = P::exact_for_linear_scalar;
      if constexpr (requires { P::exact_degree; }) f.exact_degree = P::exact_degree;
      return f;
    });
  }
  // f(std::type_identity<P>{}) for the chosen type P; every P must give f the same return type.
  template <class F>
  decltype(auto) visit(F&& f) const {
    return visit_from<0>(f);
  }
  friend constexpr bool operator==(PolicyChoice, PolicyChoice) = default;

 private:
  template <class P, std::size_t... I>
  static constexpr std::size_t find(std::index_sequence<I...>) {
    constexpr bool same[] = {std::is_same_v<P, std::tuple_element_t<I, List>>...};
    static_assert((same[I] || ...), "PolicyChoice::of: not in the list");
    std::size_t at = 0;
    while (!same[at]) ++at;
    return at;
  }
  template <std::size_t I, class F>
  decltype(auto) visit_from(F& f) const {
    if constexpr (I + 1 == size) return f(std::type_identity<std::tuple_element_t<I, List>>{});
    else if (index_ == I) return f(std::type_identity<std::tuple_element_t<I, List>>{});
    else return visit_from<I + 1>(f);
  }
  std::size_t index_ = 0;
};

using RuleChoice = PolicyChoice<StepRules>;
using TransmittanceChoice = PolicyChoice<TransmittanceRules>;
using SummationChoice = PolicyChoice<Summations>;

struct Composition {
  RuleChoice inner = RuleChoice::of<Riemann>(), outer = RuleChoice::of<Riemann>();
  TransmittanceChoice transmittance = TransmittanceChoice::of<ExactExp>();
  SummationChoice summation = SummationChoice::of<SummationPolicy<CompensatedSum>>();
  friend bool operator==(const Composition&, const Composition&) = default;
};

// "inner/outer/transmittance", and "/summation" unless it is compensated.
inline std::string to_string(const Composition& c) {
  std::string out(c.inner.name());  // appended, not concatenated: GCC 12's -Wrestrict misfires on a + b + c
  out.append("/").append(c.outer.name()).append("/").append(c.transmittance.name());
  if (c.summation != Composition{}.summation) out.append("/").append(c.summation.name());
  return out;
}

// The inverse of to_string; throws std::invalid_argument naming the part that is wrong.
inline Composition parse_composition(std::string_view text) {
  std::string_view part[4];
  std::size_t parts = 0;
  for (std::size_t start = 0;;) {
    const std::size_t slash = text.find('/', start);
    if (parts == 4) throw std::invalid_argument("composition '" + std::string(text) + "': at most inner/outer/transmittance/summation");
    part[parts++] = text.substr(start, slash == std::string_view::npos ? std::string_view::npos : slash - start);
    if (slash == std::string_view::npos) break;
    start = slash + 1;
  }
  if (parts < 3) throw std::invalid_argument("composition '" + std::string(text) + "': expected inner/outer/transmittance");
  Composition c;
  c.inner = RuleChoice::parse(part[0], "inner rule");
  c.outer = RuleChoice::parse(part[1], "outer rule");
  c.transmittance = TransmittanceChoice::parse(part[2], "transmittance");
  if (parts == 4) c.summation = SummationChoice::parse(part[3], "summation");
  return c;
}

namespace detail {
// The same policy as a choice from the list Sub, or std::invalid_argument if Sub does not hold it.
template <class Sub, class Full>
PolicyChoice<Sub> narrow(PolicyChoice<Full> choice, std::string_view what, const Composition& c) {
  try {
    return PolicyChoice<Sub>::parse(choice.name(), what);
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument("composition " + to_string(c) + ": the " + std::string(what) + " '" +
                                std::string(choice.name()) + "' is not one this caller compiles (it has: " +
                                PolicyChoice<Sub>::known() + ")");
  }
}
}  // namespace detail

// f(Inner{}, Outer{}, Trans{}, std::type_identity<Sum>{}) with the composition's policy types.
// The lists say which policies the caller compiles (each composition is a template instance); a
// composition outside them is refused with std::invalid_argument. Rules are default-constructed:
// the caller seeds stochastic ones.
template <class Inners = StepRules, class Outers = StepRules, class Transmittances = TransmittanceRules,
          class Sums = Summations, class F>
decltype(auto) dispatch(const Composition& c, F&& f) {
  const auto inner = detail::narrow<Inners>(c.inner, "inner rule", c);
  const auto outer = detail::narrow<Outers>(c.outer, "outer rule", c);
  const auto trans = detail::narrow<Transmittances>(c.transmittance, "transmittance", c);
  const auto sum = detail::narrow<Sums>(c.summation, "summation", c);
  return inner.visit([&]<class I>(std::type_identity<I>) -> decltype(auto) {
    return outer.visit([&]<class O>(std::type_identity<O>) -> decltype(auto) {
      return trans.visit([&]<class T>(std::type_identity<T>) -> decltype(auto) {
        return sum.visit([&]<class S>(std::type_identity<S>) -> decltype(auto) {
          return f(I{}, O{}, T{}, std::type_identity<S>{});
        });
      });
    });
  });
}

}  // namespace vrquad
