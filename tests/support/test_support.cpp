#include "test_support.hpp"

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <stdexcept>

#include "emulation.hpp"

namespace tslam::test {

namespace fs = std::filesystem;

fs::path sourceDir() { return TSLAM_SOURCE_DIR; }

std::optional<fs::path> dataDir() {
  const char* env = std::getenv("TSLAM_DATA_DIR");
  fs::path dir = env && *env ? fs::path(env) : fs::path(TSLAM_SOURCE_DIR) / ".." / "shared" / "data";
  if (fs::is_directory(dir)) return fs::canonical(dir);
  return std::nullopt;
}

bool underEmulator() { return !std::string(TSLAM_TEST_EMULATOR).empty(); }

void skip(const std::string& reason) { std::cout << "TSLAM-SKIP: " << reason << std::endl; }

TempDir::TempDir() {
  std::random_device rd;
  const fs::path base = fs::temp_directory_path();
  for (int attempt = 0; attempt < 100; ++attempt) {
    fs::path candidate = base / ("tslam-test-" + std::to_string(rd()));
    if (fs::create_directory(candidate)) {
      path_ = candidate;
      return;
    }
  }
  throw std::runtime_error("cannot create a temporary folder in " + base.string());
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::string readFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void writeFile(const fs::path& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary);
  out << content;
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

std::string quoted(const std::filesystem::path& path) { return "'" + path.string() + "'"; }

CommandResult runTunnelslam(const std::string& args) {
  TempDir dir;
  const std::string emulator = TSLAM_TEST_EMULATOR;  // empty natively
  const std::string cmd = (emulator.empty() ? "" : emulator + " ") + "'" + TSLAM_TUNNELSLAM_EXE + "' " + args + " >'" +
                          (dir / "out").string() + "' 2>'" + (dir / "err").string() + "' </dev/null";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = readFile(dir / "out");
  r.err = readFile(dir / "err");
  return r;
}

}  // namespace tslam::test
