// PCD v0.7 (and the v0.5/0.6 headers that use the same keys): DATA ascii,
// binary, or binary_compressed (PCL's LZF form, lzf.hpp).
#include <cstdint>
#include <limits>
#include <map>
#include <ostream>

#include "io_common.hpp"
#include "lzf.hpp"

namespace tslam::registration::detail {

namespace {

struct Field {
  std::string name;
  Scalar type = Scalar::Float32;
  std::size_t count = 1;
  std::size_t offset = 0;  // within a binary record
  Slot slot = Slot::None;
};

struct PcdHeader {
  std::vector<Field> fields;
  std::size_t points = 0;
  PcdData data = PcdData::Ascii;
  std::size_t record_size = 0;
  std::size_t body_offset = 0;
  std::size_t body_line = 0;
};

std::string at(std::size_t line) { return "line " + std::to_string(line) + ": "; }

std::optional<Scalar> pcdScalar(const std::string& type, std::size_t size) {
  const std::map<std::pair<std::string, std::size_t>, Scalar> table{
      {{"I", 1}, Scalar::Int8},  {{"U", 1}, Scalar::UInt8},  {{"I", 2}, Scalar::Int16},   {{"U", 2}, Scalar::UInt16},
      {{"I", 4}, Scalar::Int32}, {{"U", 4}, Scalar::UInt32}, {{"F", 4}, Scalar::Float32}, {{"F", 8}, Scalar::Float64}};
  const auto it = table.find({type, size});
  if (it == table.end()) return std::nullopt;
  return it->second;
}

std::size_t count(const std::filesystem::path& path, const std::string& word, std::size_t line, const char* what) {
  const auto value = parseCount(word);
  if (!value) fail(path, at(line) + what + " '" + word + "' is not a non-negative integer");
  return *value;
}

// A field repeats 1 to kMaxFieldCount times (PCL's widest descriptor, VFH,
// has 308): a zero count leaves a named field without a value.
constexpr std::size_t kMaxFieldCount = 1u << 16;

// Builds the field list once FIELDS, SIZE, TYPE (and COUNT) are known.
void layoutFields(const std::filesystem::path& path, const std::map<std::string, std::vector<std::string>>& keys,
                  std::size_t line, PcdHeader& h) {
  for (const char* key : {"FIELDS", "SIZE", "TYPE"})
    if (!keys.count(key)) fail(path, std::string("header has no ") + key + " line");
  const auto& names = keys.at("FIELDS");
  const auto& sizes = keys.at("SIZE");
  const auto& types = keys.at("TYPE");
  const auto counts = keys.count("COUNT") ? keys.at("COUNT") : std::vector<std::string>(names.size(), "1");
  if (sizes.size() != names.size() || types.size() != names.size() || counts.size() != names.size())
    fail(path, at(line) + "FIELDS, SIZE, TYPE and COUNT have different lengths");
  for (std::size_t k = 0; k < names.size(); ++k) {
    const auto type = pcdScalar(types[k], count(path, sizes[k], line, "SIZE"));
    if (!type) fail(path, at(line) + "field '" + names[k] + "' has unsupported TYPE/SIZE " + types[k] + "/" + sizes[k]);
    const std::size_t repeat = count(path, counts[k], line, "COUNT");
    if (repeat == 0 || repeat > kMaxFieldCount)
      fail(path, at(line) + "field '" + names[k] + "' has COUNT " + counts[k] + " (1 to " +
                     std::to_string(kMaxFieldCount) + ")");
    Field f{names[k], *type, repeat, h.record_size, slotOfField(names[k])};
    h.record_size += scalarSize(f.type) * f.count;
    h.fields.push_back(f);
  }
}

// binary_compressed stores WIDTH x HEIGHT values of each field in turn: a
// count other than POINTS would put every field after the first out of step.
void checkWidthHeight(const std::filesystem::path& path, const std::map<std::string, std::vector<std::string>>& keys,
                      std::size_t line, std::size_t points) {
  if (!keys.count("WIDTH") || !keys.count("HEIGHT") || keys.at("WIDTH").size() != 1 || keys.at("HEIGHT").size() != 1)
    return;
  const std::size_t width = count(path, keys.at("WIDTH")[0], line, "WIDTH");
  const std::size_t height = count(path, keys.at("HEIGHT")[0], line, "HEIGHT");
  if (height == 0 ? points != 0 : (points % height != 0 || points / height != width))
    fail(path, "WIDTH " + std::to_string(width) + " x HEIGHT " + std::to_string(height) + " is not POINTS " +
                   std::to_string(points));
}

PcdHeader parseHeader(const std::filesystem::path& path, const std::string& bytes) {
  PcdHeader h;
  std::map<std::string, std::vector<std::string>> keys;
  std::size_t pos = 0, line = 0;
  while (true) {
    const std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) fail(path, "header has no DATA line");
    auto w = words(std::string_view(bytes).substr(pos, eol - pos));
    ++line;
    pos = eol + 1;
    if (w.empty() || w[0][0] == '#') continue;
    const std::string key = w[0];
    w.erase(w.begin());
    if (key == "DATA") {
      if (w.size() != 1) fail(path, at(line) + "malformed DATA line");
      if (w[0] == "binary_compressed")
        h.data = PcdData::BinaryCompressed;
      else if (w[0] == "binary")
        h.data = PcdData::Binary;
      else if (w[0] != "ascii")
        fail(path, at(line) + "unknown DATA '" + w[0] + "'");
      layoutFields(path, keys, line, h);
      break;
    }
    keys[key] = w;
  }
  if (!keys.count("POINTS") || keys.at("POINTS").size() != 1) fail(path, "header has no POINTS line");
  h.points = count(path, keys.at("POINTS")[0], line, "POINTS");
  if (h.data == PcdData::BinaryCompressed) checkWidthHeight(path, keys, line, h.points);
  h.body_offset = pos;
  h.body_line = line + 1;
  return h;
}

std::vector<Slot> slots(const PcdHeader& h) {
  std::vector<Slot> s;
  for (const auto& f : h.fields) s.push_back(f.slot);
  return s;
}

CloudFile readBinaryBody(const std::filesystem::path& path, const std::string& bytes, const PcdHeader& h) {
  const std::size_t available = bytes.size() - h.body_offset;
  if (!recordsFit(h.points, h.record_size, available))
    fail(path, "truncated: " + std::to_string(h.points) + " points of " + std::to_string(h.record_size) +
                   " bytes need more data than the " + std::to_string(available) + " bytes the file has");
  CloudBuilder builder(path, slots(h), h.points);
  const char* record = bytes.data() + h.body_offset;
  for (std::size_t i = 0; i < h.points; ++i, record += h.record_size) {
    PointValues values;
    for (const auto& f : h.fields) values.set(f.slot, readScalar(record + f.offset, f.type));
    builder.add(values);
  }
  return builder.finish(h.points);
}

CloudFile readAsciiBody(const std::filesystem::path& path, const std::string& bytes, const PcdHeader& h) {
  std::size_t values_per_point = 0;
  for (const auto& f : h.fields) values_per_point += f.count;
  // Each value takes at least a digit and a separator.
  CloudBuilder builder(path, slots(h), plausiblePoints(h.points, bytes.size() - h.body_offset, 2 * values_per_point));
  std::size_t pos = h.body_offset;
  for (std::size_t i = 0; i < h.points; ++i) {
    const std::size_t line = h.body_line + i;
    if (pos >= bytes.size())
      fail(path, "truncated: " + std::to_string(h.points) + " points declared, " + std::to_string(i) + " found");
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) eol = bytes.size();
    const auto w = words(std::string_view(bytes).substr(pos, eol - pos));
    pos = eol + 1;
    if (w.size() != values_per_point)
      fail(path, at(line) + std::to_string(w.size()) + " values, expected " + std::to_string(values_per_point));
    PointValues values;
    std::size_t k = 0;
    for (const auto& f : h.fields) {
      const auto value = parseNumber(w[k]);  // strtod also reads nan and inf
      if (!value) fail(path, at(line) + "'" + w[k] + "' is not a number");
      values.set(f.slot, *value);
      k += f.count;
    }
    builder.add(values);
  }
  return builder.finish(h.points);
}

std::uint32_t loadUInt32(const char* bytes) {
  std::uint32_t value;
  std::memcpy(&value, bytes, sizeof value);  // the host is little-endian (x86-64, aarch64)
  return value;
}

constexpr std::size_t kMaxCompressedBytes = std::numeric_limits<std::uint32_t>::max();

// One field's first value per point in the decompressed data: PCL stores
// every point's value of a field (all COUNT elements) before the next field,
// and leaves the padding fields "_" out.
struct Column {
  std::size_t start = 0, stride = 0;
  Scalar type = Scalar::Float32;
  Slot slot = Slot::None;
};

std::vector<Column> compressedColumns(const PcdHeader& h, std::size_t& point_size) {
  std::vector<Column> columns;
  point_size = 0;
  for (const auto& f : h.fields) {
    if (f.name == "_") continue;
    const std::size_t stride = scalarSize(f.type) * f.count;
    columns.push_back({h.points * point_size, stride, f.type, f.slot});  // point_size * points fits: checked below
    point_size += stride;
  }
  return columns;
}

// Every size the body declares is checked against the header and the file
// before anything is allocated for it.
void checkCompressedSizes(const std::filesystem::path& path, const PcdHeader& h, std::size_t point_size,
                          std::size_t compressed, std::size_t uncompressed, std::size_t available) {
  if (!recordsFit(h.points, point_size, kMaxCompressedBytes) || h.points * point_size != uncompressed)
    fail(path, "binary_compressed: POINTS " + std::to_string(h.points) + " x " + std::to_string(point_size) +
                   " bytes per point do not match the uncompressed size " + std::to_string(uncompressed));
  if (compressed > available)
    fail(path, "truncated: binary_compressed declares " + std::to_string(compressed) + " compressed bytes, the file has " +
                   std::to_string(available) + " after the size words");
  if (uncompressed > compressed * kLzfMaxExpansion)
    fail(path, "binary_compressed: " + std::to_string(compressed) + " compressed bytes cannot hold the uncompressed size " +
                   std::to_string(uncompressed) + " (LZF expands at most " + std::to_string(kLzfMaxExpansion) + "x)");
}

CloudFile readCompressedBody(const std::filesystem::path& path, const std::string& bytes, const PcdHeader& h) {
  const std::string_view body = std::string_view(bytes).substr(h.body_offset);
  if (body.size() < 8)
    fail(path, "truncated: binary_compressed needs its compressed and uncompressed sizes, " +
                   std::to_string(body.size()) + " bytes after the header");
  const std::size_t compressed = loadUInt32(body.data()), uncompressed = loadUInt32(body.data() + 4);
  std::size_t point_size = 0;
  const std::vector<Column> columns = compressedColumns(h, point_size);
  checkCompressedSizes(path, h, point_size, compressed, uncompressed, body.size() - 8);
  std::string data;
  try {
    data = lzfDecompress(body.substr(8, compressed), uncompressed);
  } catch (const LzfError& e) {
    fail(path, std::string("binary_compressed data: ") + e.what());
  }
  CloudBuilder builder(path, slots(h), h.points);
  for (std::size_t i = 0; i < h.points; ++i) {
    PointValues values;
    for (const auto& c : columns) values.set(c.slot, readScalar(data.data() + c.start + i * c.stride, c.type));
    builder.add(values);
  }
  return builder.finish(h.points);
}

}  // namespace

CloudFile readPcd(const std::filesystem::path& path, const std::string& bytes) {
  const PcdHeader header = parseHeader(path, bytes);
  switch (header.data) {
    case PcdData::Ascii: return readAsciiBody(path, bytes, header);
    case PcdData::Binary: return readBinaryBody(path, bytes, header);
    case PcdData::BinaryCompressed: return readCompressedBody(path, bytes, header);
  }
  fail(path, "unknown DATA");
}

namespace {

struct OutField {
  std::string name, size, type;
};

std::vector<OutField> outFields(const PointCloud& c) {
  std::vector<OutField> f{{"x", "4", "F"}, {"y", "4", "F"}, {"z", "4", "F"}};
  if (c.hasNormals()) f.insert(f.end(), {{"normal_x", "4", "F"}, {"normal_y", "4", "F"}, {"normal_z", "4", "F"}});
  if (c.hasIntensities()) f.push_back({"intensity", "4", "F"});
  if (c.hasRings()) f.push_back({"ring", "2", "U"});
  if (c.hasTimes()) f.push_back({"time", "4", "F"});
  return f;
}

// The fields of outFields, each for every point in turn (PCL's layout).
std::string columnsOf(const PointCloud& c) {
  std::string data;
  auto floats = [&](auto value_of) {
    for (std::size_t i = 0; i < c.size(); ++i) putFloat(data, value_of(i));
  };
  for (int k = 0; k < 3; ++k) floats([&](std::size_t i) { return c.positions[i][k]; });
  if (c.hasNormals())
    for (int k = 0; k < 3; ++k) floats([&](std::size_t i) { return c.normals[i][k]; });
  if (c.hasIntensities()) floats([&](std::size_t i) { return c.intensities[i]; });
  if (c.hasRings())
    for (const std::uint16_t ring : c.rings) putUInt16(data, ring);
  if (c.hasTimes()) floats([&](std::size_t i) { return c.times[i]; });
  return data;
}

// The size words and the LZF data, built before the header is written so a
// cloud too large for them leaves nothing half-written.
std::string compressedBody(const PointCloud& c, const std::filesystem::path& path) {
  const std::string data = columnsOf(c);
  const std::string packed = lzfCompress(data);
  if (data.size() > kMaxCompressedBytes || packed.size() > kMaxCompressedBytes)
    fail(path, "binary_compressed holds at most 4 GiB; " + std::to_string(c.size()) + " points need " +
                   std::to_string(data.size()) + " bytes (write binary)");
  std::string body;
  for (const std::size_t size : {packed.size(), data.size()}) {
    const auto word = static_cast<std::uint32_t>(size);
    body.append(reinterpret_cast<const char*>(&word), sizeof word);
  }
  return body + packed;
}

}  // namespace

void writePcd(std::ostream& out, const PointCloud& c, PcdData data, const std::filesystem::path& path) {
  std::string fields, sizes, types, counts;
  for (const auto& f : outFields(c)) {
    fields += " " + f.name;
    sizes += " " + f.size;
    types += " " + f.type;
    counts += " 1";
  }
  const std::string compressed = data == PcdData::BinaryCompressed ? compressedBody(c, path) : std::string();
  const char* data_name = data == PcdData::Ascii ? "ascii" : data == PcdData::Binary ? "binary" : "binary_compressed";
  out << "# .PCD v0.7 - written by tunnelslam\nVERSION 0.7\nFIELDS" << fields << "\nSIZE" << sizes << "\nTYPE" << types
      << "\nCOUNT" << counts << "\nWIDTH " << c.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << c.size()
      << "\nDATA " << data_name << "\n";
  if (data == PcdData::BinaryCompressed)
    out.write(compressed.data(), static_cast<std::streamsize>(compressed.size()));
  else
    writeBody(out, c, data == PcdData::Binary);
}

}  // namespace tslam::registration::detail
