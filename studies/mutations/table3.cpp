// The controls and Table 3's defects (catalogue.hpp).
#include "catalogue.hpp"

#include <stdexcept>

namespace vrquad::studies::mutations {

std::vector<Defect> table3_defects() {
  return {
      {"ok", "correct caster (no defect)", "-", "", "", "",
       [](const Scene& s) { return s.shading ? render_with<ShadedStages>(s) : render_with<StandardStages>(s); }},
      // The production path: render() sends these grid scenes to the packet caster (packet.hpp).
      {"render", "production render() (packet caster)", "-", "", "", "", [](const Scene& s) { return render(s); }},
      {"1", "Incorrect opacity accumulation", "compositing", "Yes", "0.0", "", render_with<StandardStages, AdditiveOpacity>},
      {"2", "Incorrect ray increment", "sample position", "Yes", "0.0", "", render_with<DoubleIncrement>},
      {"3", "Small changes to early ray termination", "termination", "Yes", "0.1", "", render_with<TerminationOnTransmittance>},
      {"4", "Piecewise constant tau", "tau lookup", "Yes", "0.0", "", render_with<TruncatedTauTable>},
      {"5", "Incorrect matrix-point multiplication", "ray to voxels", "Yes", "0.0", "", render_with<PointTransformTypo>},
      {"6", "Incorrect evaluation of trilinear interpolant", "interpolation", "Yes", "0.0", "", render_with<CornerWeightTypo>},
      {"7", "Uninitialized pixel center offset", "pixel centre", "Yes", "0.0", "", render_with<PixelCornerRays>},
      {"8", "Incorrect coefficients computation 1", "coefficients", "Yes", "0.0", "", render_with<CoefficientTypo<1>>},
      {"9", "Incorrect coefficients computation 2", "coefficients", "No", "1.0",
       "on its one cell at the origin S has equal local x and y coefficients, so swapping them changes nothing",
       render_with<CoefficientTypo<2>>},
      {"10", "Incorrect color lookup (G and B)", "colour lookup", "No", "1.0", "only R is checked",
       render_with<RedTableForGreenBlue>},
      {"11", "Incorrect matrix-viewpoint multiplication", "ray to voxels", "No", "1.0",
       "the paper's was dead code; this live one is missed because parallel rays have no viewpoint and the volume "
       "starts at the origin", render_with<ViewpointAsVector>},
      {"12", "Incorrect loop range (one step short)", "loop range", "No", "0.95",
       "the missing step is an O(d) error, the same order as Riemann's", render_with<OneStepShort>},
  };
}

std::vector<Defect> all_defects() {
  auto all = table3_defects();
  for (auto& d : field_defects()) all.push_back(std::move(d));
  for (auto& d : shading_defects()) all.push_back(std::move(d));
  return all;
}

Defect defect(const std::string& id) {
  std::string ids;
  auto all = all_defects();
  for (auto& d : jitter_defects()) all.push_back(std::move(d));
  for (auto& d : all) {
    if (d.id == id) return d;
    ids += (ids.empty() ? "" : ", ") + d.id;
  }
  throw std::invalid_argument("no defect '" + id + "' in the catalogue (its ids: " + ids + ")");
}

}  // namespace vrquad::studies::mutations
