// report.html rendered by a real browser: Debian's chromium, headless
// (installed by toolchains/install-deps.sh). Skipped, visibly, without it.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>

#include "export_test_util.hpp"
#include "test_support.hpp"
#include "tslam/app/export/export_run.hpp"

using namespace tslam::test::exporting;
using Catch::Contains;
namespace fs = std::filesystem;

namespace {

std::optional<fs::path> findChromium() {
  for (const char* candidate : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
    if (fs::exists(candidate)) return fs::path(candidate);
  return std::nullopt;
}

// Runs chromium headless on a fresh profile, nothing in the background; returns its exit code.
int runChromium(const fs::path& chromium, const fs::path& profile, const std::string& args, const fs::path& out,
                const fs::path& err) {
  const std::string command = "timeout 180 " + chromium.string() +
                              " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
                              " --disable-background-networking --disable-component-update --disable-sync"
                              " --disable-dev-shm-usage --enable-logging=stderr --v=0 --user-data-dir=" +
                              profile.string() + " " + args + " >" + out.string() + " 2>" + err.string();
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::size_t countOf(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t i = text.find(what); i != std::string::npos; i = text.find(what, i + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("report.html loads in headless Chromium without errors and shows the plots") {
  const auto chromium = findChromium();
  if (!chromium) TSLAM_SKIP("chromium not installed (toolchains/install-deps.sh installs it)");
  tslam::test::TempDir dir;
  writeSyntheticRun(dir / "run");
  tslam::app::exports::exportRun(dir / "run");
  const std::string url = "file://" + (dir / "run" / "report.html").string();

  REQUIRE(runChromium(*chromium, dir / "profile-dom", "--dump-dom " + url, dir / "dom.html", dir / "dom.log") == 0);
  const std::string dom = tslam::test::readFile(dir / "dom.html");
  const std::string log = tslam::test::readFile(dir / "dom.log");
  INFO(log.substr(0, 3000));
  CHECK_THAT(dom, Contains("id=\"verdicts\"") && Contains("id=\"summary\""));
  // The operator's answer is the first thing under the title.
  const auto title = dom.find("</h1>"), answer = dom.find("<p id=\"answer\"");
  REQUIRE(answer != std::string::npos);
  CHECK(dom.find_first_not_of(" \n", title + 5) == answer);
  CHECK_THAT(dom.substr(answer, 200), Contains("1 monitor suspected faulty: mon-002"));
  // Each figure has its title, and the legends their entries.
  for (const char* heading :
       {"The tunnel straightened along the chainage", "Dose rate against chainage", "Top view of the tunnel",
        "Trajectories against the truth (EKF, SMS, GGO)", "Error against the distance since the last door"})
    CHECK_THAT(dom, Contains(std::string("<h2>") + heading + "</h2>"));
  for (const char* entry : {">agrees<", ">suspect<", ">disagrees<", ">not surveyed<", ">truth<", ">ggo<",
                            "\xC2\xB5Sv/h", ">GGO placement<"})
    CHECK_THAT(dom, Contains(entry));
  for (const char* figure :
       {"tunnel", "dose_vs_chainage", "top_view", "error_vs_distance", "trajectories", "error_since_door"}) {
    const auto at = dom.find(std::string("<figure id=\"") + figure + "\"");
    REQUIRE(at != std::string::npos);
    const auto inside = dom.find_first_not_of(" \n", dom.find('>', at) + 1);
    CHECK(dom.compare(inside, 5, "<svg ") == 0);  // the plot is inside, parsed as SVG
  }
  CHECK(countOf(dom, "<svg ") == 6);
  CHECK(countOf(dom, "class=\"zoomable\"") == 6);
  for (const char* error : {"Failed to load resource", "net::ERR_", "Uncaught", "SyntaxError"})
    CHECK(log.find(error) == std::string::npos);

  const fs::path shot = dir / "shot.png";
  REQUIRE(runChromium(*chromium, dir / "profile-shot",
                      "--window-size=1300,5200 --screenshot=" + shot.string() + " " + url, dir / "shot.out",
                      dir / "shot.log") == 0);
  const cv::Mat image = cv::imread(shot.string());
  REQUIRE_FALSE(image.empty());
  // The GGO curve's blue (31, 119, 180) and the dead monitor's red (215, 25, 28) are drawn on screen.
  cv::Mat blue, red;
  cv::inRange(image, cv::Scalar(170, 109, 21), cv::Scalar(190, 129, 41), blue);
  cv::inRange(image, cv::Scalar(18, 15, 205), cv::Scalar(38, 35, 225), red);
  CHECK(cv::countNonZero(blue) > 200);
  CHECK(cv::countNonZero(red) > 20);
  if (const char* keep = std::getenv("TSLAM_KEEP_REPORT_SCREENSHOT"))
    fs::copy_file(shot, keep, fs::copy_options::overwrite_existing);
}
