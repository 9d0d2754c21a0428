#pragma once
// A synthetic finished run folder (the layout of docs/pipeline.md): a straight
// 100 m corridor along world x, keyframes every metre, two walls as clouds, a
// dose field with one point source, three monitors (one faulty), and the
// simulator-style truth files; plus small readers for checking the exports.
#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace tslam::test::exporting {

struct SyntheticRun {
  int keyframes = 0;
  int readings = 0;
  double speed_m_s = 1.5;
  double source_x_m = 50.0;
};

// The dose rate (uSv/h) of the synthetic field at x along the corridor.
double syntheticDose(double x_m);
// Writes the folder; the EKF trajectory drifts 2 % along x.
SyntheticRun writeSyntheticRun(const std::filesystem::path& dir);

// A CSV file as header -> column of strings.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string at(std::size_t row, const std::string& column) const;
};
Csv readCsv(const std::filesystem::path& path);

// True if `text` is well-formed XML as far as elements, attributes and
// entities go (tags balanced and properly nested, attribute values quoted);
// `problem` says what is wrong otherwise.
bool wellFormedXml(const std::string& text, std::string& problem);

}  // namespace tslam::test::exporting
