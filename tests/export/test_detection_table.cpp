#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "tslam/app/export/detection_table.hpp"

using namespace tslam::app::exports;
using Catch::Contains;

namespace {

MonitorVerdict verdict(const std::string& id, MonitorStatus status) {
  MonitorVerdict v;
  v.monitor.id = id;
  v.status = status;
  return v;
}

MonitorTruth truth(const std::string& id, const std::string& fault) { return {id, fault != "none", fault}; }

}  // namespace

TEST_CASE("Wilson score intervals: known values, and never outside [0, 1]") {
  // 20 of 20: [0.839, 1]; 0 of 200: [0, 0.0188]; 8 of 10: [0.490, 0.943] (z = 1.96).
  CHECK(Proportion{20, 20}.lower() == Approx(0.8389).margin(1e-3));
  CHECK(Proportion{20, 20}.upper() == 1.0);
  CHECK(Proportion{0, 200}.lower() == 0.0);
  CHECK(Proportion{0, 200}.upper() == Approx(0.01884).margin(1e-4));
  CHECK(Proportion{8, 10}.lower() == Approx(0.4902).margin(1e-3));
  CHECK(Proportion{8, 10}.upper() == Approx(0.9433).margin(1e-3));
  CHECK(Proportion{}.rate() == 0.0);
}

TEST_CASE("the detection table counts flagged monitors per placement and fault kind") {
  const std::vector<MonitorTruth> t{truth("a", "dead"), truth("b", "dead"), truth("c", "misplaced"),
                                    truth("d", "none"), truth("e", "none"), truth("f", "none")};
  DetectionTable table;
  table.add(Placement::ggo,
            {verdict("a", MonitorStatus::disagrees), verdict("b", MonitorStatus::suspect),
             verdict("c", MonitorStatus::disagrees), verdict("d", MonitorStatus::agrees),
             verdict("e", MonitorStatus::agrees), verdict("f", MonitorStatus::not_surveyed)},
            t, "truth.csv");
  table.add(Placement::ekf,
            {verdict("a", MonitorStatus::disagrees), verdict("b", MonitorStatus::disagrees),
             verdict("c", MonitorStatus::agrees), verdict("d", MonitorStatus::suspect),
             verdict("e", MonitorStatus::agrees), verdict("f", MonitorStatus::agrees)},
            t, "truth.csv");
  const auto& ggo = table.tallies(Placement::ggo);
  CHECK(ggo.at("dead").flagged.k == 2);
  CHECK(ggo.at("dead").flagged.n == 2);
  CHECK(ggo.at("none").flagged.n == 2);
  CHECK(ggo.at("none").not_surveyed == 1);
  const auto doc = nlohmann::json::parse(table.json());
  CHECK(doc["GGO"]["misplaced"]["detection_rate"] == 1.0);
  CHECK(doc["EKF"]["misplaced"]["detection_rate"] == 0.0);
  CHECK(doc["EKF"]["dead"]["false_alarm_rate"].get<double>() == Approx(1.0 / 3));
  CHECK(doc["GGO"]["dead"]["false_alarm_rate"] == 0.0);
  CHECK_FALSE(doc.contains("SMS"));
  CHECK_FALSE(doc["GGO"].contains("none"));
  CHECK_THAT(table.text(), Contains("misplaced") && Contains("healthy") && Contains("(1/3)"));
  CHECK_THROWS_WITH(table.add(Placement::sms, {verdict("zz", MonitorStatus::agrees)}, t, "truth.csv"),
                    Contains("truth.csv") && Contains("'zz'"));
}
