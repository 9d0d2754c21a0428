// PCD v0.7 (and the v0.5/0.6 headers that use the same keys): DATA ascii or
// binary. binary_compressed (LZF) is reported as unsupported.
#include <map>
#include <ostream>

#include "io_common.hpp"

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
  bool binary = false;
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
      if (w[0] == "binary_compressed") fail(path, at(line) + "DATA binary_compressed is not supported (ascii, binary)");
      if (w[0] != "ascii" && w[0] != "binary") fail(path, at(line) + "unknown DATA '" + w[0] + "'");
      h.binary = w[0] == "binary";
      layoutFields(path, keys, line, h);
      break;
    }
    keys[key] = w;
  }
  if (!keys.count("POINTS") || keys.at("POINTS").size() != 1) fail(path, "header has no POINTS line");
  h.points = count(path, keys.at("POINTS")[0], line, "POINTS");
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

}  // namespace

CloudFile readPcd(const std::filesystem::path& path, const std::string& bytes) {
  const PcdHeader header = parseHeader(path, bytes);
  return header.binary ? readBinaryBody(path, bytes, header) : readAsciiBody(path, bytes, header);
}

void writePcd(std::ostream& out, const PointCloud& c, bool binary) {
  std::string fields = "x y z", sizes = "4 4 4", types = "F F F", counts = "1 1 1";
  auto add = [&](const char* name, const char* size, const char* type) {
    fields += std::string(" ") + name;
    sizes += std::string(" ") + size;
    types += std::string(" ") + type;
    counts += " 1";
  };
  if (c.hasNormals()) {
    add("normal_x", "4", "F");
    add("normal_y", "4", "F");
    add("normal_z", "4", "F");
  }
  if (c.hasIntensities()) add("intensity", "4", "F");
  if (c.hasRings()) add("ring", "2", "U");
  if (c.hasTimes()) add("time", "4", "F");
  out << "# .PCD v0.7 - written by tunnelslam\nVERSION 0.7\nFIELDS " << fields << "\nSIZE " << sizes << "\nTYPE "
      << types << "\nCOUNT " << counts << "\nWIDTH " << c.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS "
      << c.size() << "\nDATA " << (binary ? "binary" : "ascii") << "\n";
  writeBody(out, c, binary);
}

}  // namespace tslam::registration::detail
