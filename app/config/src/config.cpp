// The schema of the top-level configuration. Each stage's section is
// declared by a describe() beside it in app/config/src/config_*.cpp.
#include "tslam/app/config.hpp"

namespace tslam::app {

namespace {

void describe(ConfigVisitor& v, RunConfig& c) {
  v.field("out_dir", c.out_dir, "folder the run writes its outputs to");
  v.field("duration_s", c.duration_s, "seconds of survey to process; 0 runs until the source ends", Range::atLeast(0));
  v.field("seed", c.seed, "seed of every random choice (simulator, sampling): same seed, same result");
}

}  // namespace

void describe(ConfigVisitor& v, Config& c) {
  v.field("site", c.site,
          "site file: charging station, section doors, fixed monitors (docs/formats.md); relative to this file; "
          "empty: none (the simulator brings its own world's)");
  v.section("run", "what to run and where the outputs go", [&] { describe(v, c.run); });
  v.section("backends", "which backend serves each device", [&] { describe(v, c.backends); });
  v.section("sim", "the simulated world, robot and sensors (backend 'sim')", [&] { describe(v, c.sim); });
  v.section("graph", "pose graph: sparse Levenberg-Marquardt, robust kernels, neighbour search",
            [&] { describe(v, c.graph); });
  v.section("estimation", "the EKF over wheel, inertial and visual odometry", [&] { describe(v, c.estimation); });
  v.section("pipeline", "the SLAM flow: keyframes, fault tolerance, degeneracy, doors",
            [&] { describe(v, c.pipeline); });
  v.section("registration", "scan matching: sampling, normals, ICP", [&] { describe(v, c.registration); });
  v.section("log", "field log: recording every sensor stream to disk (MCAP)", [&] { describe(v, c.log); });
  v.section("service", "onboard service: self-test, status LED, watchdog, resume", [&] { describe(v, c.service); });
}

}  // namespace tslam::app
