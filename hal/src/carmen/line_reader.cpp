#include "line_reader.hpp"

#include <bzlib.h>

#include <array>
#include <fstream>

#include "tslam/hal/carmen/carmen_log.hpp"

namespace tslam::hal::carmen::detail {

namespace {

class PlainLineReader final : public LineReader {
 public:
  explicit PlainLineReader(const std::filesystem::path& path) : in_(path, std::ios::binary) {
    if (!in_) throw CarmenLogError(path.string() + ": cannot open");
  }
  bool nextLine(std::string& line) override { return static_cast<bool>(std::getline(in_, line)); }

 private:
  std::ifstream in_;
};

// Decompresses chunk by chunk and hands out complete lines. Handles files made
// of several concatenated bzip2 streams (pbzip2 writes those).
class Bzip2LineReader final : public LineReader {
 public:
  explicit Bzip2LineReader(const std::filesystem::path& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) throw CarmenLogError(path.string() + ": cannot open");
    startStream();
  }
  ~Bzip2LineReader() override {
    if (stream_open_) BZ2_bzDecompressEnd(&stream_);
  }
  Bzip2LineReader(const Bzip2LineReader&) = delete;
  Bzip2LineReader& operator=(const Bzip2LineReader&) = delete;

  bool nextLine(std::string& line) override {
    for (;;) {
      const auto newline = text_.find('\n', cursor_);
      if (newline != std::string::npos) {
        line.assign(text_, cursor_, newline - cursor_);
        cursor_ = newline + 1;
        return true;
      }
      text_.erase(0, cursor_);
      cursor_ = 0;
      if (!decompressMore()) break;
    }
    if (text_.empty()) return false;
    line.swap(text_);  // last line without a newline
    text_.clear();
    return true;
  }
  std::string truncation() const override { return truncation_; }

 private:
  void startStream() {
    char* const pending = stream_.next_in;  // input left over from the previous stream
    const unsigned pending_size = stream_.avail_in;
    stream_ = bz_stream{};
    stream_.next_in = pending;
    stream_.avail_in = pending_size;
    if (BZ2_bzDecompressInit(&stream_, 0, 0) != BZ_OK) throw CarmenLogError(path_.string() + ": bzip2 init failed");
    stream_open_ = true;
  }

  bool refillInput() {
    if (stream_.avail_in > 0) return true;
    in_.read(input_.data(), static_cast<std::streamsize>(input_.size()));
    stream_.next_in = input_.data();
    stream_.avail_in = static_cast<unsigned>(in_.gcount());
    return stream_.avail_in > 0;
  }

  // Appends decompressed text; false at the end of the data (or on an error,
  // which is recorded as a truncation).
  bool decompressMore() {
    if (finished_) return false;
    const bool have_input = refillInput();  // without it, output may still be pending
    std::array<char, 1 << 16> output;
    stream_.next_out = output.data();
    stream_.avail_out = static_cast<unsigned>(output.size());
    const int rc = BZ2_bzDecompress(&stream_);
    const std::size_t produced = output.size() - stream_.avail_out;
    text_.append(output.data(), produced);
    if (rc == BZ_STREAM_END) {
      BZ2_bzDecompressEnd(&stream_);
      stream_open_ = false;
      if (!refillInput()) {
        finished_ = true;
        return true;
      }
      startStream();  // another concatenated stream follows
      return true;
    }
    if (rc != BZ_OK) return fail("bzip2 data error " + std::to_string(rc) + " (corrupt file)");
    if (!have_input && produced == 0) return fail("file ends inside a bzip2 stream (truncated)");
    return true;
  }

  bool fail(const std::string& why) {
    truncation_ = why;
    finished_ = true;
    return false;
  }

  std::filesystem::path path_;
  std::ifstream in_;
  bz_stream stream_{};
  bool stream_open_ = false;
  bool finished_ = false;
  std::array<char, 1 << 16> input_{};
  std::string text_;
  std::size_t cursor_ = 0;
  std::string truncation_;
};

bool startsWithBzip2Magic(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CarmenLogError(path.string() + ": cannot open");
  std::array<char, 3> magic{};
  in.read(magic.data(), magic.size());
  return in.gcount() == 3 && magic[0] == 'B' && magic[1] == 'Z' && magic[2] == 'h';
}

}  // namespace

std::unique_ptr<LineReader> openLineReader(const std::filesystem::path& path) {
  if (std::filesystem::is_directory(path)) throw CarmenLogError(path.string() + ": is a directory, not a log file");
  if (startsWithBzip2Magic(path)) return std::make_unique<Bzip2LineReader>(path);
  return std::make_unique<PlainLineReader>(path);
}

}  // namespace tslam::hal::carmen::detail
