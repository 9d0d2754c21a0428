// tunnelslam eval: score a trajectory against reference relations (Kümmerle et
// al. 2009) or a ground-truth trajectory (ATE, RPE), as text or JSON.
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/app/kitti_metric.hpp"

namespace tslam::app::cli {

namespace {

using nlohmann::json;

struct LookupFlags {
  double max_time_difference_s = eval::LookupOptions{}.max_time_difference_s;
  double max_gap_s = eval::LookupOptions{}.max_interpolation_gap_s;
  bool no_interpolation = false;
  eval::LookupOptions options() const { return {max_time_difference_s, !no_interpolation, max_gap_s}; }
};

void addLookupFlags(CLI::App* cmd, LookupFlags& flags) {
  cmd->add_option("--max-time-diff", flags.max_time_difference_s,
                  "seconds: a pose this close to a stamp is taken as it is")
      ->check(kNonNegative)
      ->capture_default_str();
  cmd->add_option("--max-gap", flags.max_gap_s, "seconds: interpolate only between poses at most this far apart")
      ->check(kNonNegative)
      ->capture_default_str();
  cmd->add_flag("--no-interpolation", flags.no_interpolation, "use only poses within --max-time-diff of a stamp");
}

json toJson(const eval::ErrorStats& s) {
  return {{"count", s.count}, {"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median},
          {"std", s.std_dev}, {"min", s.min},   {"max", s.max}};
}

json toJson(const eval::MeanStd& m) { return {{"mean", m.mean}, {"std", m.std_dev}}; }

std::string line(const char* what, const eval::ErrorStats& s) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(4) << what << ": rmse " << s.rmse << "  mean " << s.mean << "  median "
      << s.median << "  std " << s.std_dev << "  min " << s.min << "  max " << s.max << "\n";
  return out.str();
}

std::string meanStdLine(const char* what, const eval::MeanStd& m) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(6) << what << m.mean << " +/- " << m.std_dev << "\n";
  return out.str();
}

// Evaluation failures (bad file, nothing associated) are exit 1, with the cause.
template <class F>
void failingAsCommand(F&& f) {
  try {
    f();
  } catch (const eval::EvaluationError& e) {
    throw CommandFailure(std::string("eval: ") + e.what());
  }
}

void addRelations(CLI::App& eval) {
  struct Args {
    std::string trajectory, relations;
    bool json = false;
    LookupFlags lookup;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = eval.add_subcommand(
      "relations", "relation metric (Kuemmerle et al. 2009) of a TUM trajectory against a Freiburg relations file");
  cmd->add_option("TRAJECTORY", args->trajectory, "estimated trajectory, TUM format")->required();
  cmd->add_option("RELATIONS", args->relations, "relations file: t1 t2 x y z roll pitch yaw per line")->required();
  cmd->add_flag("--json", args->json, "print the result as JSON");
  addLookupFlags(cmd, args->lookup);
  cmd->callback([args] {
    failingAsCommand([&] {
      const auto r = eval::evaluateRelations(eval::readTumTrajectory(args->trajectory),
                                             eval::readRelations(args->relations), args->lookup.options());
      if (args->json) {
        json missing = json::array();
        for (const auto t : r.missing_stamps) missing.push_back(hal::toSeconds(t));
        std::cout << json{{"relations", r.relations},
                          {"used", r.used},
                          {"missing", r.missing},
                          {"missing_stamps_first", missing},
                          {"translation_m", toJson(r.translation_m)},
                          {"translation_squared_m2", toJson(r.translation_squared_m2)},
                          {"rotation_deg", toJson(r.rotation_deg)},
                          {"rotation_squared_deg2", toJson(r.rotation_squared_deg2)},
                          {"max_translation_m", r.max_translation_m},
                          {"max_rotation_deg", r.max_rotation_deg}}
                         .dump(2)
                  << "\n";
        return;
      }
      std::cout << "relations: " << r.used << " of " << r.relations << " used (" << r.missing
                << " without both poses in the trajectory)\n"
                << meanStdLine("translational error [m]:      ", r.translation_m)
                << meanStdLine("translational error^2 [m^2]:  ", r.translation_squared_m2)
                << meanStdLine("rotational error [deg]:       ", r.rotation_deg)
                << meanStdLine("rotational error^2 [deg^2]:   ", r.rotation_squared_deg2);
    });
  });
}

void addAte(CLI::App& eval) {
  struct Args {
    std::string truth, estimate, alignment = "se3";
    bool json = false;
    double bin_m = 0.0;
    LookupFlags lookup;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = eval.add_subcommand("ate", "absolute trajectory error of EST against ground truth GT (TUM files)");
  cmd->add_option("GT", args->truth, "ground-truth trajectory, TUM format")->required();
  cmd->add_option("EST", args->estimate, "estimated trajectory, TUM format")->required();
  cmd->add_option("--align", args->alignment, "none | origin | se2 | se3 | sim3")
      ->check(CLI::IsMember({"none", "origin", "se2", "se3", "sim3"}))
      ->capture_default_str();
  cmd->add_option("--error-vs-distance", args->bin_m, "also report the error in bins of this many metres travelled")
      ->check(kPositive);
  cmd->add_flag("--json", args->json, "print the result as JSON");
  addLookupFlags(cmd, args->lookup);
  cmd->callback([args] {
    failingAsCommand([&] {
      const auto r = eval::computeAte(eval::readTumTrajectory(args->truth), eval::readTumTrajectory(args->estimate),
                                      *eval::parseAlignment(args->alignment), args->lookup.options());
      const auto bins = args->bin_m > 0 ? eval::errorVersusDistance(r, args->bin_m) : std::vector<eval::DistanceBin>{};
      const double travelled = r.samples.back().distance_travelled_m;
      if (args->json) {
        json by_distance = json::array();
        for (const auto& b : bins)
          by_distance.push_back({{"from_m", b.from_m}, {"to_m", b.to_m}, {"translation_m", toJson(b.translation_m)}});
        std::cout << json{{"alignment", eval::toString(r.alignment)},
                          {"poses", r.samples.size()},
                          {"unmatched", r.unmatched},
                          {"distance_travelled_m", travelled},
                          {"scale", r.transform.scale},
                          {"translation_m", toJson(r.translation_m)},
                          {"rotation_deg", toJson(r.rotation_deg)},
                          {"error_vs_distance", by_distance}}
                         .dump(2)
                  << "\n";
        return;
      }
      std::cout << "ATE (" << eval::toString(r.alignment) << " alignment): " << r.samples.size() << " poses, "
                << r.unmatched << " without ground truth, " << travelled << " m travelled\n"
                << line("translation [m]", r.translation_m) << line("rotation [deg]", r.rotation_deg);
      for (const auto& b : bins)
        std::cout << "  " << b.from_m << "-" << b.to_m << " m: " << line("translation [m]", b.translation_m);
    });
  });
}

void addRpe(CLI::App& eval) {
  struct Args {
    std::string truth, estimate, unit = "m";
    double delta = 0.0;
    bool json = false;
    LookupFlags lookup;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = eval.add_subcommand("rpe", "relative pose error of EST against GT over a distance, time or frame delta");
  cmd->add_option("GT", args->truth, "ground-truth trajectory, TUM format")->required();
  cmd->add_option("EST", args->estimate, "estimated trajectory, TUM format")->required();
  cmd->add_option("--delta", args->delta, "how far apart the compared poses are (see --unit)")
      ->required()
      ->check(kPositive);
  cmd->add_option("--unit", args->unit, "m (travelled on GT) | s | frames")
      ->check(CLI::IsMember({"m", "s", "frames"}))
      ->capture_default_str();
  cmd->add_flag("--json", args->json, "print the result as JSON");
  addLookupFlags(cmd, args->lookup);
  cmd->callback([args] {
    failingAsCommand([&] {
      const auto r = eval::computeRpe(eval::readTumTrajectory(args->truth), eval::readTumTrajectory(args->estimate),
                                      args->delta, *eval::parseDeltaUnit(args->unit), args->lookup.options());
      if (args->json) {
        json out{{"delta", r.delta},
                 {"unit", eval::toString(r.unit)},
                 {"unmatched", r.unmatched},
                 {"translation_m", toJson(r.translation_m)},
                 {"rotation_deg", toJson(r.rotation_deg)}};
        if (r.drift_percent) out["drift_percent"] = *r.drift_percent;
        std::cout << out.dump(2) << "\n";
        return;
      }
      std::cout << "RPE over " << r.delta << " " << eval::toString(r.unit) << ": " << r.translation_m.count
                << " pairs, " << r.unmatched << " poses without ground truth\n"
                << line("translation [m]", r.translation_m) << line("rotation [deg]", r.rotation_deg);
      if (r.drift_percent) std::cout << "drift: " << *r.drift_percent << " % of distance\n";
    });
  });
}

// The KITTI odometry benchmark's metric on two KITTI pose files (frame by frame).
void addKitti(CLI::App& eval) {
  struct Args {
    std::string truth, estimate;
    bool json = false;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = eval.add_subcommand(
      "kitti", "KITTI odometry metric: translational % and rotational deg/100 m over 100..800 m segments");
  cmd->add_option("GT", args->truth, "ground truth, KITTI poses (3x4 row-major a line, one per frame)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("EST", args->estimate, "estimate, KITTI poses, as many frames as GT")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_flag("--json", args->json, "print the result as JSON");
  cmd->callback([args] {
    failingAsCommand([&] {
      const auto m = kitti::metric(kitti::readPoses(args->truth), kitti::readPoses(args->estimate));
      if (!args->json) {
        std::cout << kitti::formatMetric(m);
        return;
      }
      json out{{"segments", m.segments},
               {"translation_percent", m.translation_percent},
               {"rotation_deg_per_100m", m.rotation_deg_per_100m},
               {"by_length", json::array()}};
      for (const auto& e : m.by_length)
        out["by_length"].push_back({{"length_m", e.length_m},
                                    {"segments", e.segments},
                                    {"translation_percent", e.translation_percent},
                                    {"rotation_deg_per_100m", e.rotation_deg_per_100m}});
      std::cout << out.dump(2) << "\n";
    });
  });
}

}  // namespace

void addEvalCommand(CLI::App& app) {
  auto* eval = app.add_subcommand("eval", "score trajectories: relation metric, ATE, RPE, KITTI");
  eval->require_subcommand(1);
  addRelations(*eval);
  addAte(*eval);
  addRpe(*eval);
  addKitti(*eval);
}

}  // namespace tslam::app::cli
