#pragma once
// A pseudo-terminal standing in for a serial device: the test holds the
// master (the "device" side) and the backend opens the slave path, exactly
// as it would open /dev/ttyUSB0. A stable symlink to the slave plays the
// udev by-id name, so a "replugged" device (new pty) keeps its path.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace tslam::test {

class PtyPair {
 public:
  PtyPair();  // throws std::runtime_error if no pty can be allocated
  ~PtyPair();
  PtyPair(const PtyPair&) = delete;
  PtyPair& operator=(const PtyPair&) = delete;

  const std::string& slavePath() const noexcept { return slave_path_; }
  // Writes all bytes on the device side.
  void write(std::span<const std::uint8_t> bytes);
  void write(const std::string& text);
  // Bytes the backend sent, waiting up to timeout_ms for the first.
  std::vector<std::uint8_t> read(int timeout_ms);
  // The device goes away (master closed: the backend reads EIO / hang-up).
  void close();

 private:
  int master_ = -1;
  std::string slave_path_;
};

// Points `link` at `target` (replacing it), atomically.
void pointSymlink(const std::filesystem::path& link, const std::string& target);

}  // namespace tslam::test
