#include "tslam/app/export/export_run.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "canvas.hpp"
#include "csv_table.hpp"
#include "report_html.hpp"
#include "tslam/app/config.hpp"
#include "tslam/app/export/plots.hpp"
#include "tslam/hal/sim/world.hpp"

namespace tslam::app::exports {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const char* const kStages[] = {"ekf", "sms", "ggo"};

eval::Trajectory readTrajectory(const fs::path& path) {
  if (!fs::exists(path)) throw ExportError(path.string() + ": missing");
  try {
    return eval::readTumTrajectory(path);
  } catch (const eval::EvaluationError& e) {
    throw ExportError(e.what());
  }
}

json readSummary(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw ExportError(path.string() + ": missing");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw ExportError(path.string() + ": not valid JSON: " + e.what());
  }
}

// The simulated world, when the run was simulated and kept its configuration.
std::unique_ptr<hal::sim::World> simulatedWorld(const fs::path& run_dir, const json& summary) {
  const fs::path config_file = run_dir / "config.yaml";
  const bool simulated = fs::exists(run_dir / "sim") || summary.value("source", std::string()).rfind("sim:", 0) == 0;
  if (!simulated || !fs::exists(config_file)) return nullptr;
  try {
    return std::make_unique<hal::sim::World>(loadConfig(config_file).sim);
  } catch (const std::exception& e) {
    throw ExportError(config_file.string() + ": cannot rebuild the simulated world: " + e.what());
  }
}

std::vector<DoorMark> doorMarks(const hal::sim::World* world, const std::vector<KeyframeRow>& keyframes,
                                const ChainageModel& chainage) {
  std::vector<DoorMark> doors;
  auto anchored = [&](const std::string& id) {
    return std::any_of(keyframes.begin(), keyframes.end(), [&](const KeyframeRow& k) { return k.door_id == id; });
  };
  if (world) {
    for (const auto& d : world->doors())
      doors.push_back({d.id, d.chainage_m, d.T_world_door.translation(), anchored(d.id)});
    return doors;
  }
  for (const auto& k : keyframes)
    if (!k.door_id.empty()) doors.push_back({k.door_id, chainage.chainage(k.p_world), k.p_world, true});
  return doors;
}

DetectionScore scoreVerdicts(const std::vector<MonitorVerdict>& verdicts, const std::vector<MonitorTruth>& truth,
                             const std::string& truth_source) {
  DetectionScore s;
  for (const auto& v : verdicts) {
    const auto t =
        std::find_if(truth.begin(), truth.end(), [&](const MonitorTruth& m) { return m.id == v.monitor.id; });
    if (t == truth.end()) throw ExportError(truth_source + ": no row for monitor '" + v.monitor.id + "'");
    const bool surveyed = v.status != MonitorStatus::not_surveyed;
    const bool flagged = v.status == MonitorStatus::suspect || v.status == MonitorStatus::disagrees;
    if (!surveyed) {
      ++(t->faulty ? s.faulty_not_surveyed : s.healthy_not_surveyed);
    } else if (t->faulty) {
      ++s.faulty_surveyed;
      if (flagged)
        ++s.faulty_flagged;
      else
        s.missed.push_back(v.monitor.id);
    } else {
      ++s.healthy_surveyed;
      if (flagged) ++s.healthy_flagged, s.false_alarms.push_back(v.monitor.id);
    }
  }
  return s;
}

std::string keyframeCloudName(std::int64_t id) {
  char name[32];
  std::snprintf(name, sizeof name, "kf_%06lld.ply", static_cast<long long>(id));
  return name;
}

std::string fixed(double v, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

std::string fileDate(const fs::path& path) {
  const auto when = std::chrono::file_clock::to_sys(fs::last_write_time(path));
  const std::time_t t = std::chrono::system_clock::to_time_t(when);
  std::tm local{};
  localtime_r(&t, &local);
  std::ostringstream out;
  out << std::put_time(&local, "%Y-%m-%d %H:%M %Z");
  return out.str();
}

std::string jsonValue(const json& j, const char* key, int digits) {
  if (!j.contains(key)) return "-";
  const json& v = j.at(key);
  if (v.is_number_float()) return fixed(v.get<double>(), digits);
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  return v.is_string() ? v.get<std::string>() : v.dump();
}

std::vector<std::pair<std::string, std::string>> summaryRows(const fs::path& run_dir, const json& s,
                                                             const ExportResult& r) {
  std::vector<std::pair<std::string, std::string>> rows{
      {"run folder", fs::absolute(run_dir).lexically_normal().string()},
      {"date (results written)", fileDate(run_dir / "summary.json")},
      {"source", jsonValue(s, "source", 0)},
      {"duration [s]", jsonValue(s, "duration_s", 1)},
      {"distance travelled [m]", jsonValue(s, "distance_m", 1)},
      {"keyframes", jsonValue(s, "keyframes", 0)},
      {"graph edges", jsonValue(s, "edges", 0)},
      {"loop closures", jsonValue(s, "loop_closures", 0)},
      {"doors anchored", jsonValue(s, "doors_anchored", 0)},
      {"processing [s]", jsonValue(s, "processing_s", 1)},
      {"real-time factor", jsonValue(s, "realtime_factor", 1)},
      {"peak memory [MiB]", jsonValue(s, "peak_rss_mib", 0)},
      {"stopped early", jsonValue(s, "stopped_early", 0)},
      {"radiation readings placed",
       std::to_string(r.readings) +
           (r.readings_unplaced ? " (" + std::to_string(r.readings_unplaced) + " in trajectory gaps, not placed)"
                                : "")}};
  if (s.contains("doors") && s["doors"].is_object())
    rows.emplace_back("doors missed / rejected detections",
                      jsonValue(s["doors"], "missed", 0) + " / " + jsonValue(s["doors"], "rejected", 0));
  return rows;
}

json statsJson(const eval::ErrorStats& e) {
  return {{"count", e.count}, {"rmse", e.rmse}, {"mean", e.mean}, {"median", e.median}, {"max", e.max}};
}

struct Evaluation {
  json document;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::pair<std::string, std::vector<eval::DistanceBin>>> bins;
};

// ATE (world frame, no alignment: the map is anchored), RPE, error vs distance, per stage.
Evaluation evaluate(const eval::Trajectory& truth, const std::map<std::string, eval::Trajectory>& stages,
                    const ExportOptions& options) {
  Evaluation e;
  for (const char* stage : kStages) {
    try {
      const auto ate = eval::computeAte(truth, stages.at(stage), eval::Alignment::none);
      const auto rpe = eval::computeRpe(truth, stages.at(stage), options.rpe_delta_m, eval::DeltaUnit::metres);
      const auto bins = eval::errorVersusDistance(ate, options.error_bin_m);
      json by_distance = json::array();
      for (const auto& b : bins)
        by_distance.push_back({{"from_m", b.from_m}, {"to_m", b.to_m}, {"translation_m", statsJson(b.translation_m)}});
      e.document[stage] = {{"ate",
                            {{"alignment", "none"},
                             {"translation_m", statsJson(ate.translation_m)},
                             {"rotation_deg", statsJson(ate.rotation_deg)}}},
                           {"rpe",
                            {{"delta_m", options.rpe_delta_m},
                             {"translation_m", statsJson(rpe.translation_m)},
                             {"rotation_deg", statsJson(rpe.rotation_deg)},
                             {"drift_percent", rpe.drift_percent.value_or(0.0)}}},
                           {"error_vs_distance", by_distance}};
      e.rows.push_back({stage, fixed(ate.translation_m.rmse, 3), fixed(ate.translation_m.max, 3),
                        fixed(ate.rotation_deg.rmse, 2), fixed(rpe.translation_m.rmse, 3),
                        rpe.drift_percent ? fixed(*rpe.drift_percent, 2) : "-"});
      e.bins.emplace_back(stage, bins);
    } catch (const eval::EvaluationError& error) {
      throw ExportError(std::string("evaluation of trajectory_") + stage + ".tum: " + error.what());
    }
  }
  return e;
}

void writeErrorVsDistance(const fs::path& path, const Evaluation& e) {
  std::ostringstream out;
  out << "stage,from_m,to_m,count,rmse_m,mean_m,max_m\n";
  for (const auto& [stage, bins] : e.bins)
    for (const auto& b : bins)
      out << stage << "," << formatNumber(b.from_m) << "," << formatNumber(b.to_m) << "," << b.translation_m.count
          << "," << formatNumber(b.translation_m.rmse) << "," << formatNumber(b.translation_m.mean) << ","
          << formatNumber(b.translation_m.max) << "\n";
  writeText(path, out.str());
}

// The paper's figure 6 (the stages from above against the truth) and the
// error against the distance since the last anchored door.
template <class Wrote>
void addTruthFigures(const fs::path& out, const eval::Trajectory& truth,
                     const std::map<std::string, eval::Trajectory>& stages, const std::vector<KeyframeRow>& keyframes,
                     ReportContent& report, Wrote wrote) {
  std::vector<StagePath> paths{{"truth", {}}};
  for (const auto& pose : truth) paths[0].p_world.push_back(pose.T_world_robot.translation());
  std::vector<std::pair<std::string, std::vector<SinceDoorSample>>> since_door;
  for (const char* stage : kStages) {
    StagePath path{stage, {}};
    for (const auto& pose : stages.at(stage)) path.p_world.push_back(pose.T_world_robot.translation());
    paths.push_back(std::move(path));
    since_door.emplace_back(stage, errorSinceDoor(truth, stages.at(stage), keyframes));
  }
  const Plot trajectories = plotTrajectories(paths);
  const Plot door_error = plotErrorSinceDoor(since_door, 25.0);
  for (const auto& [name, plot] :
       {std::pair{"trajectories", &trajectories}, std::pair{"error_since_door", &door_error}}) {
    writePlot(out / name, *plot);
    wrote(out / (std::string(name) + ".svg"));
    wrote(out / (std::string(name) + ".png"));
  }
  report.figures.push_back({"trajectories", "Trajectories against the truth (EKF, SMS, GGO)", trajectories.svg,
                            "The keyframe positions of each stage from above, equal scale on both axes, against the "
                            "simulator's ground truth (black). EKF and SMS are open chains: their small error per "
                            "metre (the drift column above, over 10 m) adds up over the survey; the graph (GGO), "
                            "anchored at the doors, stays on the truth."});
  report.figures.push_back({"error_since_door", "Error against the distance since the last door", door_error.svg,
                            "RMS keyframe position error per 25 m of distance since the last door the graph was "
                            "anchored at: the open-chain stages grow between doors, the graph is reset at each."});
}

// The stages' keyframe poses, paired with keyframes.csv.
std::map<std::string, eval::Trajectory> readStages(const fs::path& run_dir, std::size_t keyframe_count) {
  std::map<std::string, eval::Trajectory> stages;
  for (const char* stage : kStages)
    stages[stage] = readTrajectory(run_dir / (std::string("trajectory_") + stage + ".tum"));
  // A run that places every scan (`run --carmen`) keeps the keyframes' own
  // optimised poses beside the full trajectory: the keyframe table pairs with those.
  fs::path ggo_keyframes = run_dir / "trajectory_ggo_keyframes.tum";
  if (fs::exists(ggo_keyframes))
    stages["ggo"] = readTrajectory(ggo_keyframes);
  else
    ggo_keyframes = run_dir / "trajectory_ggo.tum";
  if (stages["ggo"].size() != keyframe_count)
    throw ExportError(ggo_keyframes.string() + ": " + std::to_string(stages["ggo"].size()) +
                      " poses, keyframes.csv has " + std::to_string(keyframe_count));
  return stages;
}

// Verdicts per placement from the monitors' list, scored when the simulator's truth is there;
// returns the truth as report rows.
std::vector<std::pair<std::string, std::string>> judgeRun(const fs::path& run_dir, const fs::path& out,
                                                          const ExportOptions& options, const RadiationMap& map,
                                                          const ChainageModel& chainage, ExportResult& result) {
  const fs::path monitors_file =
      !options.monitors_file.empty() ? options.monitors_file : run_dir / "sim" / "monitors.csv";
  if (!options.monitors_file.empty() || fs::exists(monitors_file)) {
    const auto monitors = readMonitors(monitors_file);
    result.verdicts = judgeMonitors(monitors, map, chainage, options.criterion, Placement::ggo);
    result.verdicts_ekf = judgeMonitors(monitors, map, chainage, options.criterion, Placement::ekf);
    result.verdicts_sms = judgeMonitors(monitors, map, chainage, options.criterion, Placement::sms);
    writeVerdictsCsv(out / "monitors.csv", result.verdicts, result.verdicts_ekf);
    writeEvidenceCsv(out / "monitor_evidence.csv", result.verdicts);
    result.files.push_back(out / "monitors.csv");
    result.files.push_back(out / "monitor_evidence.csv");
  }
  std::vector<std::pair<std::string, std::string>> truth_rows;
  const fs::path truth_file = run_dir / "sim" / "monitors_truth.csv";
  if (!result.verdicts.empty() && fs::exists(truth_file)) {
    const auto truth = readMonitorTruth(truth_file);
    result.score = scoreVerdicts(result.verdicts, truth, truth_file.string());
    result.score_ekf = scoreVerdicts(result.verdicts_ekf, truth, truth_file.string());
    for (const auto& t : truth) truth_rows.emplace_back(t.id, t.faulty ? "faulty (" + t.fault + ")" : "healthy");
  }
  return truth_rows;
}

// map.ply from the keyframe clouds at their optimised poses; the top view is drawn on the way.
MapImageBuilder writeMap(const fs::path& run_dir, const fs::path& out, const ExportOptions& options,
                         const std::vector<KeyframeRow>& keyframes, const eval::Trajectory& ggo,
                         ExportResult& result) {
  std::vector<fs::path> cloud_files;
  for (const auto& k : keyframes) cloud_files.push_back(run_dir / "keyframes" / keyframeCloudName(k.id));
  MapImageOptions top_view_options;
  top_view_options.trace_free_space = false;
  top_view_options.draw_trajectory = false;
  top_view_options.max_side_px = options.top_view_max_side_px;
  MapImageBuilder top_view(top_view_options);
  const Reconstruction reconstruction = mergeKeyframeClouds(cloud_files, ggo, options.reconstruction, &top_view);
  writeReconstructionPly(out / "map.ply", reconstruction);
  result.files.push_back(out / "map.ply");
  return top_view;
}

void addSurveyFigures(const fs::path& out, const Plot& tunnel, const Plot& dose, const Plot& top,
                      ReportContent& report, ExportResult& result) {
  for (const auto& [name, plot] :
       {std::pair{"tunnel", &tunnel}, std::pair{"dose_vs_chainage", &dose}, std::pair{"top_view", &top}}) {
    writePlot(out / name, *plot);
    result.files.push_back(out / (std::string(name) + ".svg"));
    result.files.push_back(out / (std::string(name) + ".png"));
  }
  report.figures.push_back({"tunnel", "The tunnel straightened along the chainage", tunnel.svg,
                            "The dose rate the robot measured (GGO placement) as a colour band along the chainage, "
                            "one row per stretch; above it the fixed monitors at their listed chainage, coloured by "
                            "verdict (flagged ones labelled); black ticks across it: doors anchored on this run."});
  report.figures.push_back({"dose_vs_chainage", "Dose rate against chainage", dose.svg,
                            "Each probe reading at its chainage on the optimised (GGO, blue) and EKF-only (orange) "
                            "trajectory; markers: the fixed monitors' readings by status, with the robot's expected "
                            "value +- sigma beside them; dashed: section doors (dark: anchored on this run)."});
  report.figures.push_back({"top_view", "Top view of the tunnel", top.svg,
                            "The keyframe clouds from above at their optimised poses, the trajectory coloured by "
                            "dose rate (log scale), monitors by status, doors as squares."});
}

// Accuracy against the simulator's ground truth: table, error against distance and the truth figures.
void addAccuracy(const fs::path& out, const eval::Trajectory& truth, const std::map<std::string, eval::Trajectory>& stages,
                 const std::vector<KeyframeRow>& keyframes, const ExportOptions& options, ReportContent& report,
                 ExportResult& result) {
  auto wrote = [&](const fs::path& p) { result.files.push_back(p); };
  const Evaluation e = evaluate(truth, stages, options);
  writeText(out / "evaluation.json", e.document.dump(2) + "\n");
  writeErrorVsDistance(out / "error_vs_distance.csv", e);
  const Plot error_plot = plotErrorVsDistance(e.bins);
  writePlot(out / "error_vs_distance", error_plot);
  for (const char* f : {"evaluation.json", "error_vs_distance.csv", "error_vs_distance.svg", "error_vs_distance.png"})
    wrote(out / f);
  report.accuracy_header = {"stage",
                            "ATE rmse [m]",
                            "ATE max [m]",
                            "rotation rmse [deg]",
                            "RPE " + fixed(options.rpe_delta_m, 0) + " m rmse [m]",
                            "drift [%]"};
  report.accuracy = e.rows;
  report.figures.push_back({"error_vs_distance", "Error against distance travelled", error_plot.svg,
                            "RMS keyframe position error against the simulator's ground truth per " +
                                fixed(options.error_bin_m, 0) + " m of distance travelled, for each stage."});
  addTruthFigures(out, truth, stages, keyframes, report, wrote);
}

std::vector<std::string> reportNotes(const ChainageModel& chainage, const MonitorCriterion& c, bool with_accuracy) {
  return {
      "Chainage: " + chainage.description() + ".",
      "Monitor criterion: the robot's readings placed nearest a monitor (all within " + fixed(c.min_radius_m, 0) +
          " m, then farther up to " + fixed(c.radius_m, 0) + " m until they hold " + std::to_string(c.target_counts) +
          " counts) give the expected dose rate E = total counts / total counting time; sigma combines "
          "Poisson counting (sqrt of the counts), the field's variation over the window, the placement along the "
          "tunnel (the graph's marginal sigma along the chainage times the field's slope there) and " +
          fixed(100 * c.relative_tolerance, 0) +
          " % of E; z = (reading - E) / sigma. The operator's false-alarm rate " + fixed(100 * c.false_alarm_rate, 2) +
          " % per healthy monitor sets the threshold |z| >= " + fixed(zThreshold(c.false_alarm_rate), 2) +
          " (suspect; disagrees beyond " + fixed(zThreshold(c.false_alarm_rate / 100), 2) +
          "); the margin is |z| minus the threshold; less than " + fixed(c.min_counting_s, 0) +
          " s of counting nearby: not surveyed.",
      "Readings are placed at the middle of their counting interval, interpolated between keyframes.",
      "Files: radiation.csv, monitors.csv, monitor_evidence.csv, map.ply, tunnel.{png,svg}, "
      "dose_vs_chainage.{png,svg}, top_view.{png,svg}" +
          std::string(with_accuracy ? ", evaluation.json, error_vs_distance.{csv,png,svg}, "
                                      "trajectories.{png,svg}, error_since_door.{png,svg}"
                                    : "") +
          "."};
}

}  // namespace

ExportResult exportRun(const fs::path& run_dir, const ExportOptions& options) {
  if (!fs::is_directory(run_dir)) throw ExportError(run_dir.string() + ": not a run folder");
  const fs::path out = options.out_dir.empty() ? run_dir : options.out_dir;
  fs::create_directories(out);
  ExportResult result;

  const auto keyframes = readKeyframes(run_dir / "keyframes.csv");
  const auto stages = readStages(run_dir, keyframes.size());
  const json summary = readSummary(run_dir / "summary.json");
  const fs::path readings_file = run_dir / "radiation_readings.csv";
  const auto readings = readReadings(readings_file);

  const auto world = simulatedWorld(run_dir, summary);
  const eval::Trajectory& ggo = stages.at("ggo");
  const ChainageModel chainage = world ? ChainageModel::ofWorld(*world) : ChainageModel::alongTrajectory(ggo);
  const RadiationMap map = placeReadings(readings, readings_file.string(), ggo, stages.at("ekf"), stages.at("sms"),
                                         keyframes, chainage, options.placement);
  result.readings = map.readings.size();
  result.readings_unplaced = map.unplaced;
  writeRadiationCsv(out / "radiation.csv", map);
  result.files.push_back(out / "radiation.csv");
  const auto truth_rows = judgeRun(run_dir, out, options, map, chainage, result);
  if (options.verdicts_only) return result;

  MapImageBuilder top_view = writeMap(run_dir, out, options, keyframes, ggo, result);
  const auto doors = doorMarks(world.get(), keyframes, chainage);
  ReportContent report;
  report.title = "tunnelslam survey report";
  addSurveyFigures(out, plotStraightenedTunnel(map, result.verdicts, doors, world ? world->referenceLength() : 0.0),
                   plotDoseVsChainage(map, result.verdicts, doors),
                   plotTopView(top_view.render(), map, result.verdicts, doors), report, result);
  const fs::path truth_trajectory = run_dir / "sim" / "groundtruth.tum";
  if (fs::exists(truth_trajectory))
    addAccuracy(out, readTrajectory(truth_trajectory), stages, keyframes, options, report, result);

  report.summary = summaryRows(run_dir, summary, result);
  report.score = result.score;
  report.score_ekf = result.score_ekf;
  report.verdicts = result.verdicts;
  report.verdicts_ekf = result.verdicts_ekf;
  report.truth = truth_rows;
  report.notes = reportNotes(chainage, options.criterion, !report.accuracy.empty());
  writeText(out / "report.html", renderReportHtml(report));
  result.files.push_back(out / "report.html");
  return result;
}

std::string formatExportResult(const ExportResult& r) {
  std::ostringstream out;
  out << "  readings placed " << r.readings
      << (r.readings_unplaced ? " (" + std::to_string(r.readings_unplaced) + " unplaced)" : "") << "\n";
  if (!r.verdicts.empty()) {
    int counts[4] = {0, 0, 0, 0};
    for (const auto& v : r.verdicts) ++counts[static_cast<int>(v.status)];
    out << "  monitors        " << counts[0] << " agree, " << counts[1] << " suspect, " << counts[2] << " disagree, "
        << counts[3] << " not surveyed\n";
  }
  auto score = [&out](const char* what, const DetectionScore& s) {
    out << "  " << what << s.faulty_flagged << "/" << s.faulty_surveyed << " faulty flagged, " << s.healthy_flagged
        << "/" << s.healthy_surveyed << " healthy flagged (not surveyed: " << s.faulty_not_surveyed << " faulty, "
        << s.healthy_not_surveyed << " healthy)\n";
  };
  if (r.score) score("detection GGO   ", *r.score);
  if (r.score_ekf) score("detection EKF   ", *r.score_ekf);
  return out.str();
}

}  // namespace tslam::app::exports
