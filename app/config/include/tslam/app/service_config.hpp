#pragma once
// The `service` section: how tunnelslam behaves as the robot's onboard
// service (docs/deployment.md): the start-up self-test, the status LED, the
// systemd watchdog and the resume checkpoints.
#include <string>

namespace tslam::app {

struct ServiceConfig {
  std::string status_led_chip;                  // GPIO chip of the status LED ("gpiochip0"); empty: no LED
  int status_led_line = 22;                     // its output line
  double device_timeout_s = 5.0;                // self-test: each configured device must deliver data within this
  double min_free_disk_mb = 2048.0;             // self-test: free space needed where the outputs and the log go
  std::string clock_not_before = "2026-01-01";  // self-test: a wall clock before this date is unset (no RTC/NTP)
  double failure_blink_s = 10.0;                // a failed self-test shows its blink code this long before exiting
  double checkpoint_interval_s = 30.0;          // survey time between resume checkpoints (resume.json); 0: none
};

}  // namespace tslam::app
