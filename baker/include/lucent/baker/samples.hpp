// lucent baker: the paper's three scenes, generated procedurally.
//
// Each sample is built deterministically (no randomness, no dependence on the
// platform's libm beyond correctly rounded sin/cos of the same arguments) so
// that `lucent sample NAME -o OUT.glb` gives the same bytes on every run.
//
//   cube-cavity  the cube [-0.5, 0.5]^3 with a centred spherical cavity of
//                radius 0.3; the cavity's triangles face into the cavity.
//   torus        major radius 1.0, minor radius 0.4, axis z, 96 x 96 segments
//                (9216 vertices).
//   bottle       a closed glass bottle (outer and inner wall) whose lower half
//                holds liquid, a second medium whose outer surface lies on the
//                glass's inner wall (coincident faces); air above the liquid.
#pragma once

#include "lucent/baker/scene.hpp"

#include <string>
#include <vector>

namespace lucent {

// The names make_sample accepts, in a stable order.
std::vector<std::string> sample_names();

// Builds the named sample. Throws Error(Status::usage) for an unknown name.
Scene make_sample(const std::string& name);

}  // namespace lucent
