#pragma once
// Fault-tolerance rule (g): a cubic smoothing spline over the output
// trajectory's positions. Of all twice-differentiable curves p(t) it is the one
// minimising  sum_i |p_i - p(t_i)|^2 + weight * integral |p''(t)|^2 dt,
// each axis on its own (Reinsch 1967; Green & Silverman 1994, ch. 2).
// Orientations are kept as they are: scan matching's are already smooth.
#include "tslam/app/evaluation.hpp"

namespace tslam::app {

// weight (s^3: squared metres of fit per squared m/s^2 of acceleration over a
// second): larger is smoother; 0 returns the trajectory unchanged. Needs strictly
// increasing stamps (throws std::invalid_argument otherwise); fewer than
// three poses are returned unchanged (a line through two is already smooth).
eval::Trajectory smoothPositions(const eval::Trajectory& trajectory, double weight);

}  // namespace tslam::app
