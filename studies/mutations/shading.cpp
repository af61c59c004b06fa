// Shading's defects (catalogue.hpp).
#include "catalogue.hpp"

namespace vrquad::studies::mutations {

std::vector<Defect> shading_defects() {
  return {
      {"SH1", "Gradient not normalized (|grad s| scales the lighting)", "normal", "", "",
       "invisible where |grad s| = 1; any other field shows it", render_with<UnnormalizedNormal>},
      {"SH2", "Gradient in voxel units (not divided by the spacing)", "gradient", "", "",
       "on an isotropic grid every component is scaled alike and the normalization removes it: only an anisotropic "
       "grid turns the normal", render_with<VoxelUnitGradient>},
      {"SH3", "Light divided by its largest component instead of its length", "light", "", "",
       "a light along an axis is unchanged: only an oblique light shows it", render_with<LightByLargestComponent>},
      {"SH4", "Interpolant differences clamped at the box but divided by 2h'", "gradient at the faces", "", "",
       "only the interpolant-difference estimator is affected, and only within h' of a face", render_with<ClampedDifferences>},
  };
}

}  // namespace vrquad::studies::mutations
