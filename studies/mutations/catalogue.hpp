#pragma once
// The mutation study's catalogue (mutations.cpp): each defect of defects.hpp as a renderer, the
// templated caster with the defective stages. Its instances are compiled in two units, Table 3's
// defects (table3.cpp) and the field's (field.cpp): in one, with the study, they took 50 s.
#include <functional>
#include <string>
#include <type_traits>
#include <vector>

#include <vrquad/quadrature/monte_carlo.hpp>
#include <vrquad/quadrature/riemann.hpp>
#include <vrquad/quadrature/trapezoid.hpp>
#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/cast/tetrahedra_ray.hpp>
#include <vrquad/raycast/verify/verify.hpp>

#include "defects.hpp"

namespace vrquad::studies::mutations {

// The caster with defective stages (and optionally a defective compositing). Only the protocol's
// two compositions are compiled with each defect: riemann/riemann/product (Table 3's, and the R and
// grid tests) and trapezoid/trapezoid/exp (the T and pixel tests).
template <class Defective, class Default>
using OrDefault = std::conditional_t<std::is_void_v<Defective>, Default, Defective>;

template <class Stages, class Trans = void>
Image render_with(const Scene& s) {
  Stages stages = [&] {
    if constexpr (std::is_constructible_v<Stages, const Scene&>) return Stages(s);
    else return Stages{};
  }();
  static const Composition riemann = parse_composition("riemann/riemann/product"),
                           trapezoid = parse_composition("trapezoid/trapezoid/exp"), jittered = parse_composition("jittered/jittered/exp");
  if (s.rules == riemann) return render_image<Riemann, Riemann, OrDefault<Trans, ProductTransmittance>>(s, {}, {}, stages);
  if (s.rules == trapezoid)
    return render_image<Trapezoid, Trapezoid, OrDefault<Trans, ExactExp>>(s, {}, {}, stages);
  // The jittered rule (certify --seeds) for the correct stages only, the control: no other defect
  // renders its scenes (renders() below), and an instance per defect would cost the catalogue's
  // units a third more compile time.
  if constexpr (std::is_same_v<Stages, StandardStages> && std::is_void_v<Trans>)
    if (s.rules == jittered) return render_image<Jittered, Jittered, ExactExp>(s, Jittered(s.seed), Jittered(s.seed), stages);
  throw std::invalid_argument("mutations: the protocol renders riemann/riemann/product and trapezoid/trapezoid/exp, not " +
                              to_string(s.rules));
}

struct Defect {
  std::string id, name, stage;
  std::string paper_detected, paper_k;  // Table 3; empty for the issues of section 6.3
  std::string blind_spot;               // why Table 3's protocol can miss it (the analysis, before the run)
  Renderer render;
  bool in_rule = false;  // the defect is a stochastic rule's: it renders that rule's scenes, and only those
};

// The two correct renderers (the controls), then Table 3's twelve defects.
std::vector<Defect> table3_defects();
// The defects found in the field's renderers (section 6.3) and in vrquad's own stages.
std::vector<Defect> field_defects();
// Shading's defects (issue 13), for shaded scenes only: the shading protocol's.
std::vector<Defect> shading_defects();
// The jitter's defects (issue 38): correct in a deterministic scene, so not in all_defects (the
// mutation study's protocols have no jitter); certify --seeds runs them beside the others.
std::vector<Defect> jitter_defects();
// The three lists in that order, the `controls` correct renderers first, and the defect with this
// id from them or jitter_defects (throws std::invalid_argument naming the ids).
inline constexpr std::size_t controls = 2;
std::vector<Defect> all_defects();
Defect defect(const std::string& id);

// A tetrahedral mesh's defects (issue 33, mesh.cpp): a walk policy for render_mesh, the walk's
// pieces as a defective stage makes them. The mesh protocol of mutations.cpp runs them.
using MeshWalkFunction = std::function<std::vector<TetSegment>(const Tetrahedra&, const Ray&)>;
struct MeshDefect {
  std::string id, name, stage;
  std::string blind_spot;  // which tests cannot see it (the analysis, before the run)
  MeshWalkFunction walk;
};
// The correct walk first (the control, id "walk"), then the defects.
std::vector<MeshDefect> mesh_defects();

// Whether all_defects()[index] renders `scene`: shading's defects break the shaded emission and
// render only shaded scenes, the others only unshaded ones (their stages do not shade); the
// controls render both.
inline bool shades(const Defect& d) { return d.id.starts_with("SH"); }
inline bool stochastic_rule(const Scene& s) { return s.rules.inner.facts().stochastic || s.rules.outer.facts().stochastic; }
inline bool renders(const Defect& d, std::size_t index, const Scene& scene) {
  if (index < controls) return true;
  if (d.in_rule || stochastic_rule(scene)) return d.in_rule && stochastic_rule(scene);
  return shades(d) == scene.shading.has_value();
}

}  // namespace vrquad::studies::mutations
