#pragma once
// Shared pieces of the cloud file readers: scalar field types, the mapping of
// field names to cloud attributes, and a builder that drops non-finite points.
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tslam/registration/cloud_io.hpp"

namespace tslam::registration::detail {

enum class Scalar { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

std::size_t scalarSize(Scalar s);
// Reads one little-endian value of type `s` at `bytes`.
double readScalar(const char* bytes, Scalar s);

// Cloud attribute slots a file field can feed.
enum class Slot { X, Y, Z, NX, NY, NZ, Intensity, Ring, Time, None };
Slot slotOfField(std::string_view name);

// One point's values by slot, filled from a file record, then appended.
struct PointValues {
  double v[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  void set(Slot slot, double value) {
    if (slot != Slot::None) v[static_cast<int>(slot)] = value;
  }
};

class CloudBuilder {
 public:
  // `present` tells which slots the file has; x, y and z are required.
  CloudBuilder(const std::filesystem::path& path, const std::vector<Slot>& present, std::size_t expected);
  void add(const PointValues& values);
  CloudFile finish(std::size_t points_in_file);

 private:
  CloudFile out_;
  bool normals_ = false, intensity_ = false, ring_ = false, time_ = false;
};

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what);
std::string readWholeFile(const std::filesystem::path& path);
// Splits on spaces/tabs.
std::vector<std::string> words(std::string_view line);
// Parses a whole word as a number; nullopt if it is not one.
std::optional<double> parseNumber(const std::string& word);
// Parses a whole word as a non-negative integer that fits a size_t (no
// sign, no fraction, no exponent); nullopt otherwise.
std::optional<std::size_t> parseCount(const std::string& word);

// Whether `records` records of `record_size` bytes fit in `available` bytes,
// without computing the product (a hostile header makes it wrap).
bool recordsFit(std::size_t records, std::size_t record_size, std::size_t available);
// How many points to reserve for a body that declares `declared` points in
// `available` bytes when a point takes at least `min_bytes` of them: a
// header cannot make the reader allocate more than the file can hold.
std::size_t plausiblePoints(std::size_t declared, std::size_t available, std::size_t min_bytes);

CloudFile readPly(const std::filesystem::path& path, const std::string& bytes);
CloudFile readPcd(const std::filesystem::path& path, const std::string& bytes);
CloudFile readKitti(const std::filesystem::path& path, const std::string& bytes);
void writePly(std::ostream& out, const PointCloud& cloud, bool binary);
enum class PcdData { Ascii, Binary, BinaryCompressed };
// `path` names the file in errors (a cloud too large for binary_compressed).
void writePcd(std::ostream& out, const PointCloud& cloud, PcdData data, const std::filesystem::path& path);
void writeKitti(std::ostream& out, const PointCloud& cloud);

// The points, one record each: x y z [nx ny nz] [intensity] [ring] [time],
// floats except ring (uint16), ascii or little-endian binary.
void writeBody(std::ostream& out, const PointCloud& cloud, bool binary);
// Appends the little-endian bytes of a float / uint16 to `out`.
void putFloat(std::string& out, float value);
void putUInt16(std::string& out, std::uint16_t value);

}  // namespace tslam::registration::detail
