#pragma once
// A whole survey: a message source driven through the pipeline, timed,
// scored against ground truth when there is one, and its results written
// (step 14). `tunnelslam run` is a thin CLI over this.
#include <Eigen/Geometry>
#include <atomic>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tslam/app/config.hpp"
#include "tslam/app/edge_consistency.hpp"
#include "tslam/app/pipeline.hpp"
#include "tslam/app/survey_map.hpp"
#include "tslam/app/resume.hpp"
#include "tslam/app/site.hpp"
#include "tslam/hal/source.hpp"

namespace tslam::app {

struct TrajectoryError {
  double rms_m = 0.0;
  double max_m = 0.0;
  double final_m = 0.0;
};

struct SurveySummary {
  std::string source;       // "sim:ring", a log file, ...
  double duration_s = 0.0;  // survey time covered (first to last message)
  double distance_m = 0.0;  // travelled, from the optimised trajectory
  std::size_t keyframes = 0;
  std::size_t edges = 0;
  std::size_t loop_closures = 0;
  int doors_anchored = 0;
  DoorStats doors;
  std::string site;  // the site the run used ("site.yaml: frame 'x': 3 doors, ..."), or why there is none
  PipelineStats pipeline;
  StageTiming timing;
  double processing_s = 0.0;     // pipeline time (the simulator's is not in it)
  double source_s = 0.0;         // time spent producing the messages (simulation, reading)
  double realtime_factor = 0.0;  // duration_s / processing_s
  double peak_rss_mib = 0.0;
  bool stopped_early = false;             // interrupted (Ctrl-C / SIGTERM); the outputs hold what was computed
  int segment = 0;                        // 0, or the how-manieth resume of an interrupted survey
  std::vector<hal::StreamHealth> health;  // each stream's state at the end
  std::vector<std::string> notes;         // what the source said of its data (SurveyInput::notes)
  std::optional<std::map<std::string, TrajectoryError>> error;  // ekf / sms / ggo, when ground truth exists
  MapConsistency map_consistency;  // of the final map, with or without ground truth
  std::map<std::string, eval::EdgeConsistency> edge_consistency;  // per edge kind, when ground truth exists
};

struct SurveyOptions {
  std::filesystem::path out_dir;
  // Set asynchronously (signal handler) to stop cleanly after the current message.
  const std::atomic<bool>* stop = nullptr;
  // A live source: on a stop, go on reading until the source ends (it ends
  // itself once told to finish), so what is queued is processed; the survey
  // still counts as stopped early (resumable).
  bool drain_on_stop = false;
  // Called now and then with the fraction done (0..1) for a progress bar.
  std::function<void(double)> progress;
  // Called with every message the source serves, before the pipeline sees it (the field-log recorder).
  std::function<void(const hal::SensorMessage&)> tap;
  // Called after every message the pipeline has processed (the watchdog's heartbeat).
  std::function<void()> heartbeat;
  // Called after a message that added keyframes (finished = false) and once
  // after the final optimisation (finished = true): the field log's results.
  std::function<void(const Pipeline&, bool finished)> on_keyframes;
  // Continue an interrupted survey from its checkpoint: its pose is the
  // fixed start vertex. With skip_to_checkpoint (a replayed or simulated
  // source, whose time starts again at its beginning), messages stamped up
  // to the checkpoint are skipped; a live source's messages are all new.
  std::optional<Checkpoint> resume;
  bool skip_to_checkpoint = false;
  // The operator's site (--site, the config's `site:`): it wins over the
  // input's own (a replayed log's recorded site, the simulator's world).
  std::optional<SiteInfo> site;
  std::string site_source;  // where it came from, for the summary (the file)
};

// What a survey runs on besides the configuration: the merged sensor
// streams and what is known of the site.
struct SurveyInput {
  std::string name;  // "sim:ring", a log file, ... (summary.json's `source`)
  hal::MessageSource* source = nullptr;
  // Its site (start pose, doors, monitors) when it knows one; none: the
  // survey starts at the identity and anchors nothing.
  std::optional<SiteInfo> site;
  std::string site_source;           // "the simulator's world", "recorded in the log"
  double expected_duration_s = 0.0;  // for the progress bar; 0: unknown
  // What the source says of its data ("dropped 68,313 no-return readings"),
  // printed in the summary and kept in summary.json.
  std::vector<std::string> notes;
  // T_world_robot at a time, when ground truth exists (the simulator); scores the run.
  std::function<Eigen::Isometry3d(hal::Time)> ground_truth;
};

// Runs the pipeline over input.source until it is exhausted (or
// options.stop), writes every output to options.out_dir (with site.yaml,
// the site used, when there is one) and returns the summary (also written
// as summary.json). Every
// config.service.checkpoint_interval_s of survey time it writes a resume
// checkpoint (resume.json) with the graph and trajectory so far.
SurveySummary runSurvey(const Config& config, const SurveyInput& input, const SurveyOptions& options);

// runSurvey on the simulator configured in config.sim; its ground-truth
// files are kept under <out>/sim/ so the run folder is self-contained.
SurveySummary runSimulatedSurvey(const Config& config, const SurveyOptions& options);

// Writes summary.json.
void writeSummary(const std::filesystem::path& path, const SurveySummary& summary);
// The summary as printed at the end of a run.
std::string formatSummary(const SurveySummary& summary);

// The PipelineSetup a configuration describes (stage configs, extrinsics).
PipelineSetup pipelineSetup(const Config& config);

}  // namespace tslam::app
