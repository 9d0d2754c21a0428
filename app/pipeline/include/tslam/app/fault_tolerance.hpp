#pragma once
// The paper's fault-tolerance rules on a match: whether an SMS increment is
// used (rules (a), (d), (e)) and the information a match gives its edge
// (rule (f), the sigma floor, and the degenerate directions). Rules (b) and
// (c) are the sampling's (registration::SamplingConfig), rule (g) the output
// smoothing's (trajectory_smoothing.hpp).
#include <Eigen/Geometry>

#include "tslam/app/pipeline_config.hpp"
#include "tslam/registration/registration.hpp"

namespace tslam::app {

// Why an SMS increment was not used (the EKF increment was used instead).
enum class SmsVerdict { accepted, failed, ekf_disagreement, out_of_plane, low_fitness, first_keyframe };
const char* toString(SmsVerdict verdict) noexcept;

// Rules (e), (d) and (a), in that order, on the SMS match `result` against the
// EKF increment over the same step. `odometry_information` is that
// increment's information (tangent convention: translation, rotation in
// radians); rule (a)'s chi-square gate uses it. A match from the feature
// fallback has passed the fallback's own gate instead of rule (a).
SmsVerdict judgeSmsIncrement(const registration::RegistrationResult& result, const Eigen::Isometry3d& T_prev_cur_ekf,
                             const registration::Matrix6d& odometry_information, bool from_features,
                             const FaultToleranceConfig& config);

// The information (tangent convention) an accepted match gives its edge: ICP's,
// times the fitness (rule (f)), capped at edge_sigma_floor_m in its strongest
// translation direction; with `handle_degeneracy`, none from the match along its
// degenerate directions and `information_degenerate` there instead.
registration::Matrix6d matchInformation(const registration::RegistrationResult& result,
                                        const FaultToleranceConfig& config, bool handle_degeneracy,
                                        const registration::Matrix6d& information_degenerate);

}  // namespace tslam::app
