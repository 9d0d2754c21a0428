#include <catch2/catch.hpp>
#include <cmath>

#include "test_support.hpp"
#include "tslam/app/export/monitor_check.hpp"

using namespace tslam::app::exports;
namespace ev = tslam::app::eval;
using Catch::Contains;
using tslam::hal::timeFromSeconds;

namespace {

// Readings every metre along x from 0 to 200 m, 1 s each, with exactly the
// mean counts of `dose(x)` (100 counts per second per uSv/h): no counting
// scatter, so the expected values are known exactly.
template <class Dose>
RadiationMap lineOfReadings(Dose dose, double ekf_shift_m = 0.0) {
  RadiationMap map;
  for (int i = 0; i <= 200; ++i) {
    PlacedReading p;
    const auto counts = static_cast<std::uint32_t>(std::lround(dose(i) * 100.0));
    p.reading = {double(i), counts, 1.0, counts / 100.0, std::size_t(i + 2)};
    p.p_world = Eigen::Vector3d(i, 0, 0);
    p.p_world_ekf = Eigen::Vector3d(i + ekf_shift_m, 0, 0);
    p.chainage_m = i;
    p.chainage_ekf_m = i + ekf_shift_m;
    map.readings.push_back(p);
  }
  return map;
}

MonitorRow monitorAt(const std::string& id, double x, double reading) {
  MonitorRow m;
  m.id = id;
  m.p_world = Eigen::Vector3d(x, 0.0, 0.6);  // beside the line: horizontal distance is along x
  m.reading_uSv_h = reading;
  return m;
}

const ev::Trajectory kLine{{timeFromSeconds(0), Eigen::Isometry3d::Identity()},
                           {timeFromSeconds(1), Eigen::Isometry3d(Eigen::Translation3d(200, 0, 0))}};

}  // namespace

TEST_CASE("each monitor status on a uniform field with known expected value and sigma") {
  const RadiationMap map = lineOfReadings([](double) { return 2.0; });  // 200 counts per reading
  const ChainageModel chainage = ChainageModel::alongTrajectory(kLine);
  const MonitorCriterion criterion;  // within 5 m: 11 readings, 2200 counts >= target
  const double N = 11 * 200.0, T = 11.0;
  const double expected = N / T / 100.0;
  const double sigma = std::hypot(std::sqrt(N) / T / 100.0, criterion.relative_tolerance * expected);
  // The default false-alarm rate, 1 %: flagged beyond 2.576 sigma, disagrees beyond 3.891 (0.01 %).
  const std::vector<MonitorRow> monitors{monitorAt("healthy", 50, 2.06), monitorAt("high", 100, expected + 3 * sigma),
                                         monitorAt("dead", 150, 0.0), monitorAt("far", 400, 2.0)};
  const auto v = judgeMonitors(monitors, map, chainage, criterion);
  REQUIRE(v.size() == 4);
  CHECK(v[0].readings == 11);
  CHECK(v[0].expected_uSv_h == Approx(expected));
  CHECK(v[0].sigma_field_uSv_h == Approx(0.0).margin(1e-9));
  CHECK(v[0].sigma_uSv_h == Approx(sigma));
  CHECK(v[0].status == MonitorStatus::agrees);
  CHECK(v[1].z == Approx(3.0));
  CHECK(v[1].status == MonitorStatus::suspect);
  CHECK(v[1].z_threshold == Approx(2.5758).margin(1e-4));
  CHECK(v[1].margin == Approx(3.0 - 2.5758).margin(1e-4));
  CHECK(v[1].flagged());
  CHECK_FALSE(v[0].flagged());
  CHECK(v[0].evidence.size() == 11);
  CHECK(v[2].z == Approx(-expected / sigma));
  CHECK(v[2].status == MonitorStatus::disagrees);
  CHECK(v[3].status == MonitorStatus::not_surveyed);
  CHECK(v[3].readings == 0);
  CHECK(std::string(toString(v[1].status)) == "suspect");
}

TEST_CASE("the threshold follows the operator's false-alarm rate") {
  CHECK(zThreshold(0.05) == Approx(1.95996).margin(1e-5));
  CHECK(zThreshold(0.01) == Approx(2.57583).margin(1e-5));
  CHECK(zThreshold(1e-6) == Approx(4.89164).margin(1e-4));
  CHECK_THROWS_WITH(zThreshold(0.0), Contains("false-alarm rate") && Contains("(0, 1)"));
  CHECK_THROWS_AS(zThreshold(std::nan("")), std::invalid_argument);
  // A reading 3 sigma off is flagged at 1 %, not at 0.1 % (3.29 sigma).
  const RadiationMap map = lineOfReadings([](double) { return 2.0; });
  const ChainageModel chainage = ChainageModel::alongTrajectory(kLine);
  MonitorCriterion criterion;
  const double sigma = judgeMonitors({monitorAt("m", 100, 2.0)}, map, chainage, criterion)[0].sigma_uSv_h;
  const MonitorRow off = monitorAt("m", 100, 2.0 + 3 * sigma);
  CHECK(judgeMonitors({off}, map, chainage, criterion)[0].status == MonitorStatus::suspect);
  criterion.false_alarm_rate = 0.001;
  CHECK(judgeMonitors({off}, map, chainage, criterion)[0].status == MonitorStatus::agrees);
}

TEST_CASE("the placement's marginal sigma along the tunnel widens sigma by the field's slope") {
  // dose = 1 + 0.05 x uSv/h, every reading placed with sigma 2 m along the chainage.
  RadiationMap map = lineOfReadings([](double x) { return 1.0 + 0.05 * x; });
  for (auto& r : map.readings) r.sigma_chainage_m = 2.0;
  const auto v = judgeMonitors({monitorAt("m", 100, 6.0)}, map, ChainageModel::alongTrajectory(kLine), {});
  CHECK(v[0].slope_uSv_h_per_m == Approx(0.05).epsilon(0.02));
  CHECK(v[0].sigma_chainage_m == Approx(2.0));
  CHECK(v[0].sigma_placement_uSv_h == Approx(0.1).epsilon(0.02));
  // The evidence: each used reading's signed offset along the chainage and its dose.
  REQUIRE(v[0].evidence.size() == v[0].readings);
  double lowest = 1e9, highest = -1e9;
  for (const auto& e : v[0].evidence) lowest = std::min(lowest, e.offset_m), highest = std::max(highest, e.offset_m);
  CHECK(lowest == Approx(-highest));
  CHECK(highest >= 5.0);
  // The EKF placement has no marginals: no placement share.
  CHECK(judgeMonitors({monitorAt("m", 100, 6.0)}, map, ChainageModel::alongTrajectory(kLine), {}, Placement::ekf)[0]
            .sigma_placement_uSv_h == 0.0);
}

TEST_CASE("a weak field widens the window until the target counts, up to the radius") {
  const RadiationMap map = lineOfReadings([](double) { return 0.1; });  // 10 counts per reading
  MonitorCriterion criterion;
  criterion.target_counts = 150;
  const auto v = judgeMonitors({monitorAt("m", 100, 0.1)}, map, ChainageModel::alongTrajectory(kLine), criterion);
  // 11 readings within 5 m hold 110 counts; the next two (+-6 m) reach 130, +-7 m 150.
  CHECK(v[0].readings == 15);
  CHECK(v[0].counts == 150);
  criterion.radius_m = 6.0;
  const auto capped = judgeMonitors({monitorAt("m", 100, 0.1)}, map, ChainageModel::alongTrajectory(kLine), criterion);
  CHECK(capped[0].readings == 13);
}

TEST_CASE("a varying field widens sigma by its spread beyond counting noise") {
  // Alternating 1 and 3 uSv/h: mean 2, spread 1 (sample variance over 11 readings: 1.1).
  const RadiationMap map = lineOfReadings([](double x) { return int(x) % 2 ? 3.0 : 1.0; });
  const auto v = judgeMonitors({monitorAt("m", 100, 2.0)}, map, ChainageModel::alongTrajectory(kLine), {});
  const double E = v[0].expected_uSv_h;  // 95..105: six odd (3) and five even (1)
  CHECK(E == Approx((6 * 3.0 + 5 * 1.0) / 11));
  double spread2 = 0.0;
  for (int x = 95; x <= 105; ++x) spread2 += std::pow((x % 2 ? 3.0 : 1.0) - E, 2);
  const double poisson2 = E / 100.0;  // one reading's variance at rate E (uSv/h per count/s = 0.01)
  CHECK(v[0].sigma_field_uSv_h == Approx(std::sqrt(spread2 / 10 - poisson2)));
}

TEST_CASE("a monitor known only by chainage is compared along the line, the EKF placement can miss it") {
  const RadiationMap map = lineOfReadings([](double) { return 2.0; }, 30.0);
  MonitorRow m;
  m.id = "by-chainage";
  m.chainage_m = 20.0;
  m.reading_uSv_h = 2.0;
  const ChainageModel chainage = ChainageModel::alongTrajectory(kLine);
  CHECK(judgeMonitors({m}, map, chainage, {}, Placement::ggo)[0].status == MonitorStatus::agrees);
  // The EKF puts every reading 30 m further: the nearest to chainage 20 are 10 m away, beyond the
  // 5 m core; the nearest five (30..34 m) give 5 s of counting and 1000 counts.
  const auto ekf = judgeMonitors({m}, map, chainage, {}, Placement::ekf);
  CHECK(ekf[0].readings == 5);
  CHECK(ekf[0].status == MonitorStatus::agrees);
  m.chainage_m = 5.0;  // 25 m from the nearest EKF placement
  CHECK(judgeMonitors({m}, map, chainage, {}, Placement::ekf)[0].status == MonitorStatus::not_surveyed);
}

TEST_CASE("monitor tables: a missing column or a bad value is an error naming file and line") {
  tslam::test::TempDir dir;
  tslam::test::writeFile(dir / "monitors.csv", "id,x,y,z,chainage_m\nmon-001,1,2,0.5,10\n");
  CHECK_THROWS_WITH(readMonitors(dir / "monitors.csv"), Contains("monitors.csv:1:") && Contains("'reading_uSv_h'"));
  tslam::test::writeFile(dir / "no_place.csv", "id,reading_uSv_h\nmon-001,0.1\n");
  CHECK_THROWS_WITH(readMonitors(dir / "no_place.csv"), Contains("no_place.csv:1:") && Contains("chainage_m"));
  tslam::test::writeFile(dir / "bad.csv", "id,chainage_m,reading_uSv_h\nmon-001,10,0.1\nmon-002,20,lots\n");
  CHECK_THROWS_WITH(readMonitors(dir / "bad.csv"),
                    Contains("bad.csv:3:") && Contains("'reading_uSv_h'") && Contains("'lots'"));
  tslam::test::writeFile(dir / "short.csv", "id,chainage_m,reading_uSv_h\nmon-001,10\n");
  CHECK_THROWS_WITH(readMonitors(dir / "short.csv"), Contains("short.csv:2:") && Contains("2 fields"));
  CHECK_THROWS_WITH(readMonitors(dir / "absent.csv"), Contains("absent.csv") && Contains("cannot open"));
  tslam::test::writeFile(dir / "good.csv", "# fixed monitors\nid,chainage_m,reading_uSv_h,note\nm1,10,0.1,wall\n");
  const auto rows = readMonitors(dir / "good.csv");
  REQUIRE(rows.size() == 1);
  CHECK(rows[0].chainage_m == Approx(10.0));
  CHECK_FALSE(rows[0].p_world);
  CHECK(rows[0].line == 3);
}
