// The `service` section: the onboard service's self-test, status LED,
// watchdog and resume checkpoints (docs/deployment.md).
#include "tslam/app/config.hpp"

namespace tslam::app {

void describe(ConfigVisitor& v, ServiceConfig& c) {
  v.field("status_led_chip", c.status_led_chip,
          "GPIO chip of the status LED (gpiochip0, a label or a number); empty: no LED");
  v.field("status_led_line", c.status_led_line, "output line of the status LED", Range::between(0, 1023));
  v.field("device_timeout_s", c.device_timeout_s,
          "self-test: each configured live device must deliver data within this", Range::positive());
  v.field("min_free_disk_mb", c.min_free_disk_mb,
          "self-test: free space (MB) needed where the outputs and the field log are written", Range::atLeast(0));
  v.field("clock_not_before", c.clock_not_before,
          "self-test: a wall clock before this date (YYYY-MM-DD) was never set (no RTC battery, no NTP)");
  v.field("failure_blink_s", c.failure_blink_s,
          "a failed self-test shows its blink code this long before the process exits", Range::atLeast(0));
  v.field("checkpoint_interval_s", c.checkpoint_interval_s,
          "survey time between resume checkpoints (resume.json, graph, trajectory); 0: none", Range::atLeast(0));
}

}  // namespace tslam::app
