// The field's defects (catalogue.hpp).
#include "catalogue.hpp"

namespace vrquad::studies::mutations {

std::vector<Defect> field_defects() {
  return {
      {"FP", "Rays traverse half the volume in perspective (VTK FP)", "step count", "", "", "only perspective rays are affected",
       render_with<HalfTraversal>},
      {"RCM", "Step count a few short from an epsilon (VTK RCM)", "step count", "", "",
       "a fixed number of missing steps is an O(d) error, and on one cell none is missing",
       render_with<StepCountEpsilon>},
      {"ENT", "Ray-box entry 1e-3 inside the box", "clipping", "", "",
       "the lost 1e-3 of each ray is an error that does not shrink with d, about 1e-3 tau = 1e-4 to 5e-4 here, the "
       "size of Riemann's own error at Table 3's finest steps, so its fit sees it only partly",
       render_with<EntryInside>},
      {"DIR", "Perspective directions not normalized", "pixel ray", "", "", "only perspective rays are affected",
       render_with<UnnormalizedDirections>},
      {"ERT", "Early termination at opacity 0.95 (Voreen)", "termination", "", "", "opacity stays below 0.53 in Table 3's scene",
       render_with<TerminationThreshold>},
      {"TEX", "Cell-centred texture coordinates without eq. 51 (Voreen)", "texture coordinates", "", "", "", render_with<CellCentredTexcoords>},
      {"LUT", "Table lookup never returns the last segment (a bisection one node short)", "transfer function", "", "",
       "a table of two nodes has one segment and is read right; it moved the known solution with it while the reference "
       "evaluated the tables through the caster's TransferFunction",
       render_with<LastSegmentMissed>},
      {"EXT", "Opacity per unit of the box's extent (distances in texture coordinates)", "opacity units", "", "",
       "every protocol's box but the scaled one has extent 1, where the defect is exact",
       render_with<BoxExtentOpacity>},
  };
}

std::vector<Defect> jitter_defects() {
  static const Composition jittered = parse_composition("jittered/jittered/exp");
  return {
      {"JOF", "Start jitter over a fixed length, not over the step", "jitter", "", "", "a deterministic scene has no jitter",
       render_with<FixedJitterLength>},
      {"JHS", "Jittered rule drawing its point over the first half of each step", "jitter", "", "",
       "a deterministic scene has no jittered rule",
       [](const Scene& s) {
         if (s.rules != jittered) return render(s);  // only jittered/jittered/exp carries it: the rest is vrquad's
         return render_image<HalfStepJittered, HalfStepJittered, ExactExp>(s, HalfStepJittered(s.seed), HalfStepJittered(s.seed));
       },
       true},
  };
}

}  // namespace vrquad::studies::mutations
