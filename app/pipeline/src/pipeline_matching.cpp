// Steps 5, 8-9 and 9b of the paper: scan matching against the previous
// keyframe, against the graph neighbours from the k-d tree, and the distant
// loop closure; each match guarded by the feature fallback and judged by the
// fault-tolerance rules.
#include <unordered_set>

#include "pipeline_internal.hpp"
#include "tslam/app/pipeline.hpp"
#include "tslam/registration/se3.hpp"

namespace tslam::app {

using detail::priorInformation;
using detail::StopWatch;
using detail::tangentToG2o;

// Step 5: SMS against the previous keyframe, the EKF increment as the guess;
// the verdict of the fault-tolerance rules goes into the record.
Pipeline::Match Pipeline::matchPrevious(KeyframeRecord& record, const registration::PreparedCloud& cloud,
                                        const Eigen::Isometry3d& T_prev_cur_ekf) {
  if (keyframes_.empty()) return {};
  const double step_m = T_prev_cur_ekf.translation().norm();
  Match sms;
  {
    StopWatch watch(timing_.sms_ms);
    sms = matchSms(record.id, cloud, T_prev_cur_ekf, step_m);
  }
  record.sms = judgeSms(sms, T_prev_cur_ekf);
  record.degenerate = sms.result.ok() && sms.result.degenerate();
  stats_.degenerate_matches += record.degenerate;
  switch (record.sms) {
    case SmsVerdict::failed: ++stats_.sms_rejected_failed; break;
    case SmsVerdict::ekf_disagreement: ++stats_.sms_rejected_ekf; break;
    case SmsVerdict::out_of_plane: ++stats_.sms_rejected_plane; break;
    case SmsVerdict::low_fitness: ++stats_.sms_rejected_fitness; break;
    case SmsVerdict::accepted:
    case SmsVerdict::first_keyframe: break;
  }
  return sms;
}

Pipeline::Match Pipeline::matchSms(graph::VertexId id, const registration::PreparedCloud& cloud,
                                   const Eigen::Isometry3d& T_prev_cur_ekf, double step_m) {
  const auto acceptable = [&](const Match& m) { return judgeSms(m, T_prev_cur_ekf) == SmsVerdict::accepted; };
  if (scan_to_map_ && scan_to_map_->ready()) {
    Match match;
    const auto prior = odometryPrior(match, T_prev_cur_ekf, step_m);
    match.result = scan_to_map_->align(cloud, keyframes_.back().T_world_robot_sms, T_prev_cur_ekf, prior);
    if (acceptable(match)) return match;
    ++stats_.sms_map_rejected;
  }
  return matchGuarded(id, cloud, id - 1, *previous_cloud_, T_prev_cur_ekf, step_m,
                      odometryUncertainty(setup_.pipeline.degeneracy, step_m), acceptable);
}

// The map follows the SMS chain: each keyframe joins it at its SMS pose, and
// an accepted match's deviation from the EKF increment sets the threshold.
void Pipeline::updateLocalMap(const registration::PreparedCloud& cloud, const KeyframeRecord& record,
                              const Eigen::Isometry3d& T_prev_cur_ekf, const Eigen::Isometry3d& T_prev_cur) {
  if (!scan_to_map_) return;
  if (record.sms == SmsVerdict::accepted) scan_to_map_->updateThreshold(T_prev_cur_ekf, T_prev_cur);
  const bool lidar = setup_.pipeline.cloud_source == "lidar";
  scan_to_map_->insert(cloud, record.T_world_robot_sms, (lidar ? T_robot_lidar_ : T_robot_camera_).translation());
}

// The odometry's information over the path, and the ICP prior it makes
// when degeneracy handling is on.
std::optional<registration::MotionPrior> Pipeline::odometryPrior(Match& match,
                                                                 const Eigen::Isometry3d& T_target_source_guess,
                                                                 double path_distance_m) const {
  match.prior_information = priorInformation(odometryUncertainty(setup_.pipeline.degeneracy, path_distance_m));
  if (!setup_.pipeline.degeneracy.handle) return std::nullopt;
  return registration::MotionPrior{T_target_source_guess, match.prior_information};
}

Pipeline::Match Pipeline::matchWithPrior(const registration::PreparedCloud& source,
                                         const registration::PreparedCloud& target,
                                         const Eigen::Isometry3d& T_target_source_guess, double path_distance_m) const {
  Match match;
  const auto prior = odometryPrior(match, T_target_source_guess, path_distance_m);
  match.result = registration_->align(source, target, T_target_source_guess, prior);
  return match;
}

Pipeline::Match Pipeline::matchGuarded(graph::VertexId source_id, const registration::PreparedCloud& source,
                                       graph::VertexId target_id, const registration::PreparedCloud& target,
                                       const Eigen::Isometry3d& T_target_source_guess, double path_distance_m,
                                       const GuessUncertainty& guess,
                                       const std::function<bool(const Match&)>& acceptable) {
  const auto features = [&](bool poor) {
    return matchFeatures(source_id, source, target_id, target, T_target_source_guess, path_distance_m, guess, poor);
  };
  const bool poor =
      fallback_ && guessIsPoor(guess, setup_.registration.icp.max_correspondence_distance_m, fallback_->config());
  if (poor)
    if (auto match = features(true)) return *match;
  Match icp = matchWithPrior(source, target, T_target_source_guess, path_distance_m);
  if (!fallback_ || poor || !fallback_->config().on_icp_rejected || acceptable(icp)) return icp;
  if (auto match = features(false)) return *match;
  return icp;
}

std::optional<Pipeline::Match> Pipeline::matchFeatures(
    graph::VertexId source_id, const registration::PreparedCloud& source, graph::VertexId target_id,
    const registration::PreparedCloud& target, const Eigen::Isometry3d& T_target_source_guess, double path_distance_m,
    const GuessUncertainty& guess, bool poor_guess) {
  Match match;
  const auto prior = odometryPrior(match, T_target_source_guess, path_distance_m);
  const auto outcome =
      fallback_->align(source_id, source, target_id, target, T_target_source_guess, guess, prior, poor_guess);
  if (outcome.verdict != FallbackVerdict::accepted) return std::nullopt;
  match.result = outcome.result;
  match.from_features = true;
  return match;
}

SmsVerdict Pipeline::judgeSms(const Match& match, const Eigen::Isometry3d& T_prev_cur_ekf) const {
  return judgeSmsIncrement(match.result, T_prev_cur_ekf, match.prior_information, match.from_features,
                           setup_.pipeline.fault_tolerance);
}

Matrix6d Pipeline::edgeInformation(const Match& match, bool use_match, const Matrix6d& information_degenerate) const {
  if (!use_match) return tangentToG2o(match.prior_information);
  return tangentToG2o(matchInformation(match.result, setup_.pipeline.fault_tolerance, setup_.pipeline.degeneracy.handle,
                                       information_degenerate));
}

int Pipeline::matchNeighbours(graph::VertexId id, const std::shared_ptr<const registration::PreparedCloud>& cloud) {
  const auto& nc = setup_.graph.neighbours;
  std::unordered_set<graph::VertexId> exclude;
  for (int i = 1; i <= std::max(1, nc.exclude_predecessors); ++i) exclude.insert(id - i);
  const Eigen::Vector3d p_world = graph_.estimate(id).translation();
  const auto neighbours = nc.radius_m > 0
                              ? index_.withinRadius(p_world, nc.radius_m, static_cast<std::size_t>(nc.k), exclude)
                              : index_.nearest(p_world, static_cast<std::size_t>(nc.k), exclude);
  const auto& limits = setup_.pipeline.neighbours;
  int loop_closures = 0;
  for (const auto& neighbour : neighbours) {
    ++stats_.neighbour_attempts;
    const auto target = store_.get(neighbour.id);
    const Eigen::Isometry3d guess = graph_.estimate(neighbour.id).inverse() * graph_.estimate(id);
    const auto& earlier = keyframes_[static_cast<std::size_t>(neighbour.id)];
    const double path_m = keyframes_.back().distance_m - earlier.distance_m;
    // The guess's drift: over the path between them, or since their anchors.
    const double drift_path_m =
        std::min(std::abs(path_m), keyframes_.back().distance_since_anchor_m + earlier.distance_since_anchor_m);
    // The feature fallback's gate replaces the correction limits.
    const auto acceptable = [&](const Match& m) {
      const auto& r = m.result;
      const registration::PoseError correction = registration::poseError(r.T_target_source, guess);
      return r.ok() && r.fitness >= limits.min_fitness &&
             (m.from_features || (correction.translation_m <= limits.max_correction_m &&
                                  correction.rotation_deg <= limits.max_correction_deg));
    };
    const Match match = matchGuarded(id, *cloud, neighbour.id, *target, guess, std::abs(path_m),
                                     odometryUncertainty(setup_.pipeline.degeneracy, drift_path_m), acceptable);
    if (!acceptable(match)) {
      ++stats_.neighbour_rejected;
      continue;
    }
    const auto& r = match.result;
    // A neighbour far back along the path is a loop closure: it may be false,
    // so it gets the loop-closure kernel.
    const bool loop_closure = std::abs(path_m) > 3.0 * std::max(neighbour.distance_m, 5.0);
    graph::Edge edge;
    edge.from = neighbour.id;
    edge.to = id;
    edge.T_from_to = r.T_target_source;
    edge.information = edgeInformation(match, true, Matrix6d::Zero());
    edge.kind = loop_closure ? graph::EdgeKind::kLoopClosure : graph::EdgeKind::kOther;
    edge.kernel = loop_closure ? setup_.graph.loop_closure_kernel.kernel() : setup_.graph.odometry_kernel.kernel();
    graph_.addEdge(edge);
    ++stats_.neighbour_edges;
    stats_.loop_closures += loop_closure;
    loop_closures += loop_closure;
    if (loop_closure) tieToEarlier(neighbour.id);
    ++keyframes_.back().neighbour_edges;
  }
  return loop_closures;
}

// A loop closure ties the current keyframe to an earlier one: its drift since
// an anchor is at most that one's.
void Pipeline::tieToEarlier(graph::VertexId earlier) {
  auto& current = keyframes_.back();
  current.distance_since_anchor_m =
      std::min(current.distance_since_anchor_m, keyframes_[static_cast<std::size_t>(earlier)].distance_since_anchor_m);
}

// Earlier keyframes near the estimate (search_radius_m) and far back along
// the path (min_path_m): where a loop could close.
std::vector<LoopCandidate> Pipeline::earlierKeyframesInReach(graph::VertexId id) const {
  const auto& config = setup_.pipeline.loop_closure;
  const auto near = index_.withinRadius(graph_.estimate(id).translation(), config.search_radius_m, keyframes_.size());
  std::vector<LoopCandidate> earlier;
  for (const auto& n : near)
    if (keyframes_.back().distance_m - keyframes_[static_cast<std::size_t>(n.id)].distance_m >= config.min_path_m)
      earlier.push_back({n.id, graph_.estimate(n.id), 0.0});
  return earlier;
}

bool Pipeline::closeDistantLoop(graph::VertexId id, const registration::PreparedCloud& cloud) {
  const auto& config = setup_.pipeline.loop_closure;
  // Only a long stretch without an anchor or a loop closure drifts beyond the
  // neighbours' reach (and elsewhere the marginal covariance is not worth its
  // factorisation).
  if (id < next_loop_search_ || keyframes_.back().distance_since_anchor_m < config.min_path_m) return false;
  const auto earlier = earlierKeyframesInReach(id);
  if (earlier.empty()) return false;
  next_loop_search_ = id + config.every_keyframes;
  // The graph's marginal covariance of this keyframe (relative to the fixed
  // start and the anchors): one factorisation, only where a loop could close.
  Eigen::Matrix3d marginal_world;
  try {
    marginal_world = graph_.positionCovariancesWorld({id}).front();
  } catch (const std::runtime_error&) {
    distant_loops_.countCovarianceFailure();
    return false;
  }
  const Eigen::Isometry3d& T_world_current = graph_.estimate(id);
  auto& current = keyframes_.back();
  const Eigen::Matrix3d gate = gateCovariance(marginal_world, T_world_current, current.distance_since_anchor_m, config);
  if (!beyondNeighbourReach(gate, setup_.registration.icp.max_correspondence_distance_m, config)) return false;
  const auto candidates = gateCandidates(T_world_current, gate, earlier, config);
  const auto closure = distant_loops_.search(
      T_world_current, gate, cloud, candidates, [this](graph::VertexId k) { return store_.get(k); },
      [this](graph::VertexId k) { return submapPoints(k); });
  if (!closure) return false;
  tieToEarlier(closure->target);
  graph::Edge edge;
  edge.from = closure->target;
  edge.to = id;
  edge.T_from_to = closure->result.T_target_source;
  // In degenerate directions no information: the place hypothesis is held there.
  edge.information = edgeInformation(Match{closure->result, Matrix6d::Zero(), false}, true, Matrix6d::Zero());
  edge.kind = graph::EdgeKind::kLoopClosure;
  // Plain least squares: its outlier rejection is the gate. A robust kernel
  // on the edge's own sigma would refuse the very correction it is for (DCS
  // at 10 m against 5 cm: weight 5e-5).
  edge.kernel = graph::RobustKernel{};
  graph_.addEdge(edge);
  ++stats_.loop_closures;
  return true;
}

// One scan sees a corridor; with its path neighbours' it sees the doors and
// corners that tell one corridor from the next.
std::vector<Eigen::Vector2d> Pipeline::submapPoints(graph::VertexId centre) {
  const int n = setup_.pipeline.loop_closure.submap_keyframes;
  const Eigen::Isometry3d T_centre_world = graph_.estimate(centre).inverse();
  std::vector<Eigen::Vector2d> points;
  for (graph::VertexId k = centre - n; k <= centre + n; ++k) {
    if (!graph_.hasVertex(k)) continue;
    const auto cloud = store_.get(k);
    if (!cloud) continue;
    const Eigen::Isometry3d T_centre_k = T_centre_world * graph_.estimate(k);
    for (const auto& p : cloud->positions()) points.push_back((T_centre_k * p.cast<double>()).head<2>());
  }
  return points;
}

}  // namespace tslam::app
