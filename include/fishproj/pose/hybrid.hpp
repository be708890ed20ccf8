// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The paper's hybrid projection H(alpha_t): one crop projection for people spanning a small
/// field of view, another above a threshold angle.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <stdexcept>
#include <string>

#include "fishproj/pose/extent.hpp"
#include "fishproj/warp/crop_camera.hpp"

namespace fishproj {

/// \brief The hybrid rule H(alpha_t): `below` where the angle (MBBA at inference, or MPJA with
/// ground truth) is under `threshold`, `above` from the threshold on.
///
/// The paper uses PH below and DS above, with alpha_t = 110° (best MPJPE) or 135° (best PCK);
/// an angle exactly at the threshold takes `above` (the paper leaves equality open).
struct HybridRule {
  Projection below = Projection::kPinhole;
  Projection above = Projection::kDoubleSphere;
  double threshold = 110.0 * double(EIGEN_PI) / 180.0;  ///< alpha_t in radians

  /// The rule with the threshold given in degrees.
  static HybridRule degrees(double threshold_deg, Projection below_threshold = Projection::kPinhole,
                            Projection above_threshold = Projection::kDoubleSphere) {
    return HybridRule{below_threshold, above_threshold, threshold_deg * double(EIGEN_PI) / 180.0};
  }

  /// The projection for a person whose extent is `angle` radians.
  /// \throws std::invalid_argument when the angle or the threshold is NaN.
  Projection choose(double angle) const {
    if (std::isnan(angle) || std::isnan(threshold)) {
      throw std::invalid_argument("fishproj::HybridRule: the angle and the threshold must be set");
    }
    return angle < threshold ? below : above;
  }
};

/// The hybrid choice at inference: the rule applied to mbba(input, box).
/// \throws std::invalid_argument as mbba() does.
template <class Camera>
Projection choose_projection(const HybridRule& rule, const Camera& input, const Box& box) {
  return rule.choose(double(mbba(input, box)));
}

/// A short name for the rule and the angle it is fed, as in the paper's tables:
/// "H_MBBA_110" for the default rule and `angle_name` "MBBA"; the projections are named when
/// they are not PH and DS ("H_MBBA_110_EF_EC").
inline std::string hybrid_name(const HybridRule& rule, const std::string& angle_name = "MBBA") {
  std::string name = "H_" + angle_name + "_" +
                     std::to_string(long(std::lround(rule.threshold * 180.0 / double(EIGEN_PI))));
  if (rule.below != Projection::kPinhole || rule.above != Projection::kDoubleSphere) {
    name += "_" + std::string(short_name(rule.below)) + "_" + std::string(short_name(rule.above));
  }
  return name;
}

}  // namespace fishproj
