// Gravity in the channel frame (x down-slope, y across, z normal to the bed) and the reference
// channel's value, the solvers' default (SPEC §1: an 18° slope, |g| = 9.81 m/s^2).
#pragma once

#include <cmath>

#include "src/core_base/types.hpp"

namespace hdz {

/// g (sin θ, 0, -cos θ) of the 18° reference slope, with sin 18° and cos 18° written out.
constexpr double kReferenceGravity[3] = {9.81 * 0.30901699437494745, 0.0, -9.81 * 0.95105651629515353};

/// g (sin θ, 0, -cos θ) for a slope of slope_deg degrees and |g| = g.
inline Vec3 slope_gravity(double g, double slope_deg) {
  const double th = slope_deg * M_PI / 180.0;
  return Vec3{g * std::sin(th), 0.0, -g * std::cos(th)};
}

}  // namespace hdz
