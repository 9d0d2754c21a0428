#include "tslam/app/survey.hpp"

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unordered_map>

#include "tslam/app/evaluation.hpp"
#include "tslam/app/sim_files.hpp"
#include "tslam/app/trajectory_smoothing.hpp"
#include "tslam/graph/g2o_io.hpp"
#include "tslam/hal/sim/simulator.hpp"

namespace tslam::app {

namespace {

using Clock = std::chrono::steady_clock;

// The map the consistency figure scores: map.ply's voxels.
constexpr double kConsistencyVoxel_m = 0.1;

double secondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

double peakRssMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

// The position errors' statistics are the evaluation's (one computation for
// the summary and `tunnelslam eval`); no alignment: both are in the world frame.
TrajectoryError errorAgainst(const std::vector<Eigen::Vector3d>& truth, const std::vector<Eigen::Vector3d>& estimate) {
  std::vector<double> errors_m;
  for (std::size_t i = 0; i < truth.size(); ++i) errors_m.push_back((truth[i] - estimate[i]).norm());
  TrajectoryError e;
  if (errors_m.empty()) return e;
  e.final_m = errors_m.back();
  const eval::ErrorStats stats = eval::statsOf(std::move(errors_m));
  e.rms_m = stats.rmse;
  e.max_m = stats.max;
  return e;
}

// The keyframes' optimised poses as they stand in the graph.
eval::Trajectory graphTrajectory(const Pipeline& pipeline) {
  eval::Trajectory ggo;
  for (const auto& kf : pipeline.keyframes()) ggo.push_back({kf.stamp, pipeline.graph().estimate(kf.id)});
  return ggo;
}

// The output trajectory: the graph's, through rule (g)'s smoothing spline when it is on.
eval::Trajectory optimisedTrajectory(const Pipeline& pipeline) {
  return smoothPositions(graphTrajectory(pipeline), pipeline.setup().pipeline.fault_tolerance.spline_smoothing);
}

// Keyframe positions of the three stages against the ground truth at their stamps.
// Each edge's claimed information against its error at the true poses.
std::map<std::string, eval::EdgeConsistency> edgeConsistencyOf(
    const Pipeline& pipeline, const std::function<Eigen::Isometry3d(hal::Time)>& T_world_robot_true) {
  std::unordered_map<graph::VertexId, hal::Time> stamps;
  for (const auto& kf : pipeline.keyframes()) stamps[kf.id] = kf.stamp;
  const auto stamp_of = [&](graph::VertexId id) -> std::optional<hal::Time> {
    const auto it = stamps.find(id);
    return it == stamps.end() ? std::nullopt : std::optional<hal::Time>(it->second);
  };
  return eval::edgeConsistency(pipeline.graph(), stamp_of, T_world_robot_true);
}

std::map<std::string, TrajectoryError> scoreAgainstTruth(
    const Pipeline& pipeline, const std::function<Eigen::Isometry3d(hal::Time)>& T_world_robot_true) {
  std::vector<Eigen::Vector3d> truth, ekf, sms, ggo;
  for (const auto& kf : pipeline.keyframes()) {
    truth.push_back(T_world_robot_true(kf.stamp).translation());
    ekf.push_back(kf.T_world_robot_ekf.translation());
    sms.push_back(kf.T_world_robot_sms.translation());
  }
  for (const auto& pose : optimisedTrajectory(pipeline)) ggo.push_back(pose.T_world_robot.translation());
  return {{"ekf", errorAgainst(truth, ekf)}, {"sms", errorAgainst(truth, sms)}, {"ggo", errorAgainst(truth, ggo)}};
}

// The summary's word on the site: which one, from where; or that there is none.
std::string siteNote(const std::optional<SiteInfo>& site, const std::string& source) {
  if (!site) return "none: the survey starts at the identity and anchors nothing (tunnelslam run --site FILE)";
  return (source.empty() ? std::string() : source + ": ") + describeSite(*site);
}

// g2o's core format has no unary priors; a prior is exactly an edge from a
// fixed vertex at the world origin, so graph.g2o carries each door anchor as
// an edge from one extra fixed vertex (id = last keyframe + 1).
graph::PoseGraph graphForExport(const graph::PoseGraph& graph) {
  graph::PoseGraph out(graph.dimension());
  for (const auto& v : graph.vertices()) out.addVertex(v.id, v.T_world_vertex, v.fixed);
  for (const auto& e : graph.edges()) out.addEdge(e);
  if (graph.priors().empty()) return out;
  const graph::VertexId world = graph.vertices().back().id + 1;
  out.addVertex(world, Eigen::Isometry3d::Identity(), true);
  for (const auto& p : graph.priors()) {
    graph::Edge e;
    e.from = world;
    e.to = p.vertex;
    e.T_from_to = p.T_world_vertex;
    e.information = p.information;
    e.kernel = p.kernel;
    out.addEdge(e);
  }
  return out;
}

// keyframes.csv: the optimised positions with their marginal covariance
// (for the radiation map's error bars) and the EKF's beside them.
void writeKeyframeTable(const std::filesystem::path& path, const Pipeline& pipeline) {
  const auto& graph = pipeline.graph();
  std::vector<graph::VertexId> ids;
  for (const auto& kf : pipeline.keyframes()) ids.push_back(kf.id);
  std::vector<Eigen::Matrix3d> covariances(ids.size(), Eigen::Matrix3d::Zero());
  if (ids.size() > 1) covariances = graph.positionCovariancesWorld(ids);
  std::ofstream out(path);
  out << "id,t,x,y,z,cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz,ekf_x,ekf_y,ekf_z,door_id\n" << std::setprecision(10);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const auto& kf = pipeline.keyframes()[i];
    const Eigen::Vector3d p = graph.estimate(kf.id).translation();
    const Eigen::Matrix3d& C = covariances[i];
    const Eigen::Vector3d e = kf.T_world_robot_ekf.translation();
    out << kf.id << ',' << eval::formatStamp(kf.stamp) << ',' << p.x() << ',' << p.y() << ',' << p.z() << ',' << C(0, 0)
        << ',' << C(0, 1) << ',' << C(0, 2) << ',' << C(1, 1) << ',' << C(1, 2) << ',' << C(2, 2) << ',' << e.x() << ','
        << e.y() << ',' << e.z() << ',' << kf.door_id << '\n';
  }
  out.close();  // the last buffer reaches the file here: a full disk fails here
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

void writeRadiationReadings(const std::filesystem::path& path, const std::vector<hal::RadiationReading>& readings) {
  std::ofstream out(path);
  out << "t,counts,interval_s,dose_rate_uSv_h\n" << std::setprecision(12);
  for (const auto& r : readings)
    out << hal::toSeconds(r.stamp) << ',' << r.counts << ',' << r.interval_s << ',' << r.dose_rate_uSv_h << '\n';
  out.close();
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

// Step 14: trajectories of the three stages, the graph, the keyframe table,
// the radiation readings and the effective configuration.
void writeResults(const std::filesystem::path& dir, const Pipeline& pipeline, const Config& config) {
  eval::Trajectory ekf, sms;
  for (const auto& kf : pipeline.keyframes()) {
    ekf.push_back({kf.stamp, kf.T_world_robot_ekf});
    sms.push_back({kf.stamp, kf.T_world_robot_sms});
  }
  eval::writeTumTrajectory(dir / "trajectory_ekf.tum", ekf);
  eval::writeTumTrajectory(dir / "trajectory_sms.tum", sms);
  eval::writeTumTrajectory(dir / "trajectory_ggo.tum", optimisedTrajectory(pipeline));
  graph::writeG2o(dir / "graph.g2o", graphForExport(pipeline.graph()));
  writeKeyframeTable(dir / "keyframes.csv", pipeline);
  writeRadiationReadings(dir / "radiation_readings.csv", pipeline.radiation());
  std::ofstream config_file(dir / "config.yaml");
  config_file << toYaml(config);
  config_file.close();
  if (!config_file) throw std::runtime_error("cannot write " + (dir / "config.yaml").string());
}

// The resume checkpoint: the last keyframe's optimised pose, with the graph
// and the optimised trajectory so far (a crash after it loses nothing before it).
Checkpoint checkpointOf(const Pipeline& pipeline, int segment, double distance_before_m) {
  Checkpoint c;
  c.segment = segment;
  c.keyframes = pipeline.keyframes().size();
  c.odometry_scale = pipeline.odometryScaleSums();
  if (pipeline.keyframes().empty()) return c;
  const auto& last = pipeline.keyframes().back();
  c.stamp = last.stamp;
  c.T_world_robot = pipeline.graph().estimate(last.id);
  c.distance_m = distance_before_m + last.distance_m;
  for (const auto& kf : pipeline.keyframes())
    if (!kf.door_id.empty()) c.last_door = kf.door_id;
  return c;
}

void writeCheckpointFiles(const std::filesystem::path& dir, const Pipeline& pipeline, const Checkpoint& checkpoint) {
  eval::writeTumTrajectory(dir / "trajectory_ggo.tum", graphTrajectory(pipeline));
  graph::writeG2o(dir / "graph.g2o", graphForExport(pipeline.graph()));
  writeCheckpoint(checkpointPath(dir), checkpoint);
}

double pathLength(const graph::PoseGraph& graph) {
  double length = 0.0;
  const auto& v = graph.vertices();
  for (std::size_t i = 1; i < v.size(); ++i)
    length += (v[i].T_world_vertex.translation() - v[i - 1].T_world_vertex.translation()).norm();
  return length;
}

}  // namespace

PipelineSetup pipelineSetup(const Config& config) {
  PipelineSetup setup;
  setup.pipeline = config.pipeline;
  setup.estimation = config.estimation;
  setup.registration = config.registration;
  setup.graph = config.graph;
  return setup;
}

namespace {

// The pipeline of a survey: started at the site's station (or where a resumed
// survey stopped), anchoring at the site's doors.
PipelineSetup surveySetup(const Config& config, const std::optional<SiteInfo>& site, const SurveyOptions& options) {
  PipelineSetup setup = pipelineSetup(config);
  const Eigen::Isometry3d T_world_start = site ? site->T_world_start : Eigen::Isometry3d::Identity();
  setup.T_world_start = options.resume ? options.resume->T_world_robot : T_world_start;
  if (site) setup.doors = site->doors;
  setup.keyframe_folder = options.out_dir / "keyframes";
  if (options.resume) setup.odometry_scale_before = options.resume->odometry_scale;
  return setup;
}

// A finished run's figures from its pipeline and source (duration and
// processing time already in `summary`).
void summariseRun(const Pipeline& pipeline, const SurveyInput& input, SurveySummary& summary) {
  summary.distance_m = pathLength(pipeline.graph());
  summary.keyframes = pipeline.keyframes().size();
  summary.edges = pipeline.graph().edges().size();
  summary.loop_closures = pipeline.stats().loop_closures;
  summary.doors = pipeline.doorStats();
  summary.doors_anchored = summary.doors.anchored;
  summary.pipeline = pipeline.stats();
  summary.timing = pipeline.timing();
  summary.realtime_factor = summary.processing_s > 0 ? summary.duration_s / summary.processing_s : 0.0;
  if (input.ground_truth) {
    summary.error = scoreAgainstTruth(pipeline, input.ground_truth);
    summary.edge_consistency = edgeConsistencyOf(pipeline, input.ground_truth);
  }
  summary.map_consistency = mapConsistency(surveyMap(pipeline, kConsistencyVoxel_m));
  summary.health = input.source->health();
  summary.notes = input.notes;
  summary.peak_rss_mib = peakRssMiB();
}

}  // namespace

SurveySummary runSurvey(const Config& config, const SurveyInput& input, const SurveyOptions& options) {
  if (input.source == nullptr) throw std::invalid_argument("runSurvey: no message source");
  std::filesystem::create_directories(options.out_dir);
  SurveySummary summary;
  summary.source = input.name;

  const std::optional<SiteInfo>& site = options.site ? options.site : input.site;
  summary.site = siteNote(site, options.site ? options.site_source : input.site_source);
  if (site) writeSite(options.out_dir / "site.yaml", *site);
  Pipeline pipeline(surveySetup(config, site, options));
  const int segment = options.resume ? options.resume->segment + 1 : 0;
  const double distance_before_m = options.resume ? options.resume->distance_m : 0.0;
  const double checkpoint_interval_s = config.service.checkpoint_interval_s;

  std::optional<hal::Time> first, last;
  double next_progress = 0.0;
  double next_checkpoint_s = checkpoint_interval_s;
  for (;;) {
    if (options.stop && options.stop->load()) {
      summary.stopped_early = true;
      if (!options.drain_on_stop) break;
    }
    const auto source_start = Clock::now();
    auto message = input.source->next();
    summary.source_s += secondsSince(source_start);
    if (!message) break;
    const hal::Time stamp = hal::stampOf(*message);
    if (options.resume && options.skip_to_checkpoint && stamp <= options.resume->stamp) continue;
    if (options.tap) options.tap(*message);
    if (!first) first = stamp;
    last = stamp;
    const auto start = Clock::now();
    const std::size_t keyframes_before = pipeline.keyframes().size();
    pipeline.process(*message);
    summary.processing_s += secondsSince(start);
    if (options.on_keyframes && pipeline.keyframes().size() > keyframes_before) options.on_keyframes(pipeline, false);
    if (options.heartbeat) options.heartbeat();
    const double elapsed_s = hal::toSeconds(stamp - *first);
    if (options.progress && input.expected_duration_s > 0 && elapsed_s >= next_progress) {
      options.progress(std::min(1.0, elapsed_s / input.expected_duration_s));
      next_progress += input.expected_duration_s / 200;
    }
    if (checkpoint_interval_s > 0 && elapsed_s >= next_checkpoint_s && !pipeline.keyframes().empty()) {
      writeCheckpointFiles(options.out_dir, pipeline, checkpointOf(pipeline, segment, distance_before_m));
      next_checkpoint_s += checkpoint_interval_s;
    }
  }
  // A draining source ends because it was told to stop, often while next()
  // waits: the stop seen only then still makes the survey stopped early.
  if (options.drain_on_stop && options.stop && options.stop->load()) summary.stopped_early = true;
  const auto finish_start = Clock::now();
  pipeline.finish();
  summary.processing_s += secondsSince(finish_start);
  if (options.progress) options.progress(1.0);

  writeResults(options.out_dir, pipeline, config);
  if (options.on_keyframes) options.on_keyframes(pipeline, true);
  if (checkpoint_interval_s > 0 && !pipeline.keyframes().empty()) {
    Checkpoint final_checkpoint = checkpointOf(pipeline, segment, distance_before_m);
    final_checkpoint.complete = !summary.stopped_early;
    writeCheckpoint(checkpointPath(options.out_dir), final_checkpoint);
  }
  if (options.resume) writeSurveyTrajectory(options.out_dir);
  summary.segment = segment;
  summary.duration_s = first ? hal::toSeconds(*last - *first) : 0.0;
  summariseRun(pipeline, input, summary);
  writeSummary(options.out_dir / "summary.json", summary);
  return summary;
}

SurveySummary runSimulatedSurvey(const Config& config, const SurveyOptions& options) {
  const auto source_start = Clock::now();
  hal::sim::Simulator sim(config.sim);
  const double setup_s = secondsSince(source_start);
  writeSimulatorFiles(sim, options.out_dir / "sim");

  SurveyInput input;
  input.name = "sim:" + config.sim.world;
  input.source = &sim;
  input.site = simulatorSite(sim);
  input.site_source = "the simulator's world";
  input.expected_duration_s = hal::toSeconds(sim.endTime());
  input.ground_truth = [&sim](hal::Time t) { return sim.T_world_robot(t); };
  SurveySummary summary = runSurvey(config, input, options);
  summary.source_s += setup_s;
  return summary;
}

void writeSummary(const std::filesystem::path& path, const SurveySummary& s) {
  nlohmann::json j;
  j["source"] = s.source;
  j["duration_s"] = s.duration_s;
  j["distance_m"] = s.distance_m;
  j["keyframes"] = s.keyframes;
  j["edges"] = s.edges;
  j["loop_closures"] = s.loop_closures;
  j["doors_anchored"] = s.doors_anchored;
  j["site"] = s.site;
  j["doors"] = {{"detections", s.doors.detections},
                {"associated", s.doors.associated},
                {"rejected", s.doors.rejected},
                {"anchored", s.doors.anchored},
                {"missed", s.doors.missed}};
  const auto& p = s.pipeline;
  j["sms"] = {{"rejected_failed", p.sms_rejected_failed},
              {"rejected_ekf_disagreement", p.sms_rejected_ekf},
              {"rejected_out_of_plane", p.sms_rejected_plane},
              {"rejected_low_fitness", p.sms_rejected_fitness},
              {"degenerate_matches", p.degenerate_matches},
              {"local_map_rejected", p.sms_map_rejected}};
  j["odometry_scale"] = p.odometry_scale;
  j["neighbours"] = {
      {"attempts", p.neighbour_attempts}, {"edges", p.neighbour_edges}, {"rejected", p.neighbour_rejected}};
  j["feature_fallback"] = {{"tries", p.feature_fallback.tries},
                           {"poor_guess", p.feature_fallback.poor_guess},
                           {"accepted", p.feature_fallback.accepted},
                           {"unreliable", p.feature_fallback.unreliable},
                           {"rejected_aliased", p.feature_fallback.rejected_aliased},
                           {"rejected_ambiguous", p.feature_fallback.rejected_ambiguous}};
  const auto& d = p.distant_loops;
  j["distant_loops"] = {{"searches", d.searches},
                        {"candidates", d.candidates},
                        {"accepted", d.accepted},
                        {"rejected_fitness", d.rejected_fitness},
                        {"rejected_off_place", d.rejected_off_place},
                        {"rejected_gate", d.rejected_gate},
                        {"rejected_ambiguous", d.rejected_ambiguous},
                        {"rejected_no_match", d.rejected_no_match},
                        {"covariance_failures", d.covariance_failures}};
  j["loop_closures_refused"] = p.loop_closures_refused;
  const auto& m = s.map_consistency;
  j["map_consistency"] = {{"mean_entropy", std::isfinite(m.mean_entropy) ? nlohmann::json(m.mean_entropy) : nlohmann::json()},
                          {"points_scored", m.points_scored},
                          {"radius_m", m.radius_m},
                          {"planar", m.planar}};
  j["processing_s"] = s.processing_s;
  j["source_s"] = s.source_s;
  j["realtime_factor"] = s.realtime_factor;
  j["peak_rss_mib"] = s.peak_rss_mib;
  j["stopped_early"] = s.stopped_early;
  j["segment"] = s.segment;
  j["notes"] = s.notes;
  j["health"] = nlohmann::json::object();
  for (const auto& h : s.health)
    j["health"][h.stream] = {{"state", hal::toString(h.health.state)}, {"reason", h.health.reason}};
  const auto& t = s.timing;
  j["stage_ms"] = {{"ekf", t.ekf_ms},     {"deskew", t.deskew_ms},         {"prepare", t.prepare_ms},
                   {"sms", t.sms_ms},     {"neighbours", t.neighbours_ms}, {"loop_closure", t.loop_closure_ms},
                   {"doors", t.doors_ms}, {"optimise", t.optimise_ms},     {"store", t.store_ms}};
  if (s.error)
    for (const auto& [stage, e] : *s.error)
      j["error"][stage] = {{"rms_m", e.rms_m}, {"max_m", e.max_m}, {"final_m", e.final_m}};
  for (const auto& [kind, c] : s.edge_consistency)
    j["edge_consistency"][kind] = {{"edges", c.edges}, {"mean_nees", c.mean_nees}, {"mean_rank", c.mean_rank}};
  std::ofstream out(path);
  out << std::setw(2) << j << "\n";
  out.close();
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

std::string formatSummary(const SurveySummary& s) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(2);
  o << "survey " << s.source << (s.stopped_early ? " (stopped early)" : "")
    << (s.segment > 0 ? " (resumed, segment " + std::to_string(s.segment) + ")" : "") << "\n";
  o << "  distance        " << s.distance_m << " m over " << s.duration_s << " s\n";
  o << "  keyframes       " << s.keyframes << ", edges " << s.edges << " (" << s.pipeline.neighbour_edges
    << " neighbour, " << s.loop_closures << " loop closures)\n";
  const auto& d = s.pipeline.distant_loops;
  o << "  distant loops   " << d.accepted << " closed, " << d.searches << " searches, " << d.candidates
    << " candidates, " << d.rejected_fitness << " poor fit, " << d.rejected_off_place << " off their place, "
    << d.rejected_gate << " outside the gate, " << d.rejected_ambiguous << " ambiguous, " << d.rejected_no_match
    << " no reliable match"
    << (s.loop_closures == 0 ? " (no loop closed: the map holds by odometry, scan matching and doors alone)" : "")
    << "\n";
  if (s.pipeline.loop_closures_refused > 0)
    o << "  loops refused   " << s.pipeline.loop_closures_refused << " of " << s.loop_closures
      << " loop closures switched off as inconsistent with the others\n";
  const auto& m = s.map_consistency;
  if (m.points_scored > 0)
    o << "  map entropy     " << std::setprecision(3) << m.mean_entropy << std::setprecision(2) << " (mean over "
      << m.points_scored << " points, " << m.radius_m << " m neighbourhoods" << (m.planar ? ", in the plane" : "")
      << "; lower is sharper, a map drawn twice raises it)\n";
  o << "  site            " << s.site << "\n";
  o << "  doors           " << s.doors.anchored << " anchored, " << s.doors.detections << " detections, "
    << s.doors.rejected << " rejected, " << s.doors.missed << " missed\n";
  o << "  SMS rejected    " << s.pipeline.sms_rejected_failed << " failed, " << s.pipeline.sms_rejected_ekf
    << " EKF disagreement, " << s.pipeline.sms_rejected_plane << " out of plane, " << s.pipeline.sms_rejected_fitness
    << " low fitness; " << s.pipeline.degenerate_matches << " degenerate";
  if (s.pipeline.sms_map_rejected > 0)
    o << "; " << s.pipeline.sms_map_rejected << " local-map matches retried on the previous keyframe";
  o << "\n";
  o << "  odometry scale  " << std::setprecision(5) << s.pipeline.odometry_scale << std::setprecision(2)
    << " (from the door anchors; 1: none yet)\n";
  o << "  processing      " << s.processing_s << " s (x" << s.realtime_factor << " real time); source " << s.source_s
    << " s\n";
  const auto& t = s.timing;
  o << "  stage ms        ekf " << t.ekf_ms << ", deskew " << t.deskew_ms << ", prepare " << t.prepare_ms << ", sms "
    << t.sms_ms << ", neighbours " << t.neighbours_ms << ", loop closure " << t.loop_closure_ms << ", doors "
    << t.doors_ms << ", optimise " << t.optimise_ms << ", store " << t.store_ms << "\n";
  o << "  peak memory     " << s.peak_rss_mib << " MiB\n";
  for (const auto& note : s.notes) o << "  note            " << note << "\n";
  for (const auto& h : s.health)
    if (h.health.state != hal::HealthState::ok)
      o << "  health          " << h.stream << " " << hal::toString(h.health.state) << ": " << h.health.reason << "\n";
  if (s.error) {
    o << std::setprecision(3);
    for (const char* stage : {"ekf", "sms", "ggo"}) {
      const auto& e = s.error->at(stage);
      o << "  error " << stage << "       rms " << e.rms_m << " m, max " << e.max_m << " m, final " << e.final_m
        << " m\n";
    }
  }
  for (const auto& [kind, c] : s.edge_consistency)
    o << "  edge NEES       " << kind << ": " << c.mean_nees << " over rank " << c.mean_rank << " (x" << c.ratio()
      << ", " << c.edges << " edges; 1: honest, below: underconfident)\n";
  return o.str();
}

}  // namespace tslam::app
