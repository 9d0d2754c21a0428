#pragma once
// The adapter side of an slcan link for tests: answers the backend's
// commands on a pty master ('\r', or '\a' for the one it refuses) from a
// thread until the channel is opened.
#include <atomic>
#include <string>
#include <thread>

#include "pty_pair.hpp"

namespace tslam::test {

class FakeSlcanAdapter {
 public:
  explicit FakeSlcanAdapter(PtyPair& pty, std::string refuse = "") : pty_(pty), refuse_(std::move(refuse)) {
    thread_ = std::thread([this] { run(); });
  }
  ~FakeSlcanAdapter() {
    stop_ = true;
    thread_.join();
  }
  const std::string& commands() const { return commands_; }
  bool opened() const { return opened_; }

 private:
  void run() {
    std::string line;
    while (!stop_ && !opened_) {
      for (const std::uint8_t b : pty_.read(20)) {
        if (b != '\r') {
          line.push_back(static_cast<char>(b));
          continue;
        }
        commands_ += line + ";";
        pty_.write(line == refuse_ ? "\a" : "\r");
        if (line == "O") opened_ = true;
        line.clear();
      }
    }
  }
  PtyPair& pty_;
  std::string refuse_;
  std::string commands_;
  std::atomic<bool> stop_{false}, opened_{false};
  std::thread thread_;
};

}  // namespace tslam::test
