#pragma once
// A small, quick ring for the simulator tests.
#include "tslam/hal/sim/sim_config.hpp"

namespace tslam::test {

inline hal::sim::SimConfig smallRing() {
  hal::sim::SimConfig c;
  c.ring.circumference_m = 600;
  c.ring.straight_length_m = 20;
  c.ring.door_spacing_m = 150;
  c.ring.door_spacing_jitter_m = 20;
  c.ring.monitor_spacing_m = 40;
  c.ring.gallery_count = 1;
  c.ring.wide_area_count = 1;
  c.ring.featureless_stretch_count = 1;
  c.ring.featureless_stretch_length_m = 60;
  c.ring.texture_poor_stretch_count = 1;
  c.ring.texture_poor_stretch_length_m = 40;
  c.duration_s = 5;
  return c;
}

}  // namespace tslam::test
