// PLY: ascii and binary_little_endian; the vertex element is read (it must
// come first), later elements (faces...) are ignored.
#include <ostream>

#include "io_common.hpp"

namespace tslam::registration::detail {

namespace {

struct Property {
  std::string name;
  Scalar type = Scalar::Float32;
  std::size_t offset = 0;  // within a binary record
  Slot slot = Slot::None;
};

struct PlyHeader {
  bool binary = false;
  std::size_t vertex_count = 0;
  std::vector<Property> properties;
  std::size_t record_size = 0;
  std::size_t body_offset = 0;
  std::size_t body_line = 0;  // 1-based line of the first vertex (ascii)
};

std::optional<Scalar> plyScalar(const std::string& t) {
  if (t == "char" || t == "int8") return Scalar::Int8;
  if (t == "uchar" || t == "uint8") return Scalar::UInt8;
  if (t == "short" || t == "int16") return Scalar::Int16;
  if (t == "ushort" || t == "uint16") return Scalar::UInt16;
  if (t == "int" || t == "int32") return Scalar::Int32;
  if (t == "uint" || t == "uint32") return Scalar::UInt32;
  if (t == "float" || t == "float32") return Scalar::Float32;
  if (t == "double" || t == "float64") return Scalar::Float64;
  return std::nullopt;
}

std::string at(std::size_t line) { return "line " + std::to_string(line) + ": "; }

void parseFormat(const std::filesystem::path& path, const std::vector<std::string>& w, std::size_t line, PlyHeader& h) {
  if (w.size() < 2) fail(path, at(line) + "format line without a format");
  if (w[1] == "ascii")
    h.binary = false;
  else if (w[1] == "binary_little_endian")
    h.binary = true;
  else
    fail(path, at(line) + "PLY format '" + w[1] + "' is not supported (ascii, binary_little_endian)");
}

void parseProperty(const std::filesystem::path& path, const std::vector<std::string>& w, std::size_t line,
                   PlyHeader& h) {
  if (w.size() >= 2 && w[1] == "list") fail(path, at(line) + "list property in the vertex element is not supported");
  if (w.size() != 3) fail(path, at(line) + "malformed property line");
  const auto type = plyScalar(w[1]);
  if (!type) fail(path, at(line) + "unknown property type '" + w[1] + "'");
  h.properties.push_back({w[2], *type, h.record_size, slotOfField(w[2])});
  h.record_size += scalarSize(*type);
}

PlyHeader parseHeader(const std::filesystem::path& path, const std::string& bytes) {
  PlyHeader h;
  std::size_t pos = 0, line = 0;
  enum { BeforeVertex, InVertex, AfterVertex } element = BeforeVertex;
  bool has_format = false;
  while (true) {
    const std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) fail(path, "header has no end_header line");
    const auto w = words(std::string_view(bytes).substr(pos, eol - pos));
    ++line;
    pos = eol + 1;
    if (line == 1) {
      if (w.size() != 1 || w[0] != "ply") fail(path, "not a PLY file (first line is not 'ply')");
    } else if (w.empty() || w[0] == "comment" || w[0] == "obj_info") {
    } else if (w[0] == "format") {
      parseFormat(path, w, line, h);
      has_format = true;
    } else if (w[0] == "element") {
      if (w.size() != 3) fail(path, at(line) + "malformed element line");
      if (element == InVertex) element = AfterVertex;
      if (w[1] == "vertex") {
        if (element != BeforeVertex) fail(path, at(line) + "second vertex element");
        const auto count = parseCount(w[2]);
        if (!count) fail(path, at(line) + "vertex count '" + w[2] + "' is not a non-negative integer");
        h.vertex_count = *count;
        element = InVertex;
      } else if (element == BeforeVertex) {
        fail(path, at(line) + "element '" + w[1] + "' before the vertex element is not supported");
      }
    } else if (w[0] == "property") {
      if (element == InVertex) parseProperty(path, w, line, h);
    } else if (w[0] == "end_header") {
      break;
    } else {
      fail(path, at(line) + "unknown header keyword '" + w[0] + "'");
    }
  }
  if (!has_format) fail(path, "header has no format line");
  if (element == BeforeVertex) fail(path, "header has no vertex element");
  h.body_offset = pos;
  h.body_line = line + 1;
  return h;
}

std::vector<Slot> slots(const PlyHeader& h) {
  std::vector<Slot> s;
  for (const auto& p : h.properties) s.push_back(p.slot);
  return s;
}

CloudFile readBinaryBody(const std::filesystem::path& path, const std::string& bytes, const PlyHeader& h) {
  const std::size_t available = bytes.size() - h.body_offset;
  if (!recordsFit(h.vertex_count, h.record_size, available))
    fail(path, "truncated: " + std::to_string(h.vertex_count) + " vertices of " + std::to_string(h.record_size) +
                   " bytes need more data than the " + std::to_string(available) + " bytes the file has");
  CloudBuilder builder(path, slots(h), h.vertex_count);
  const char* record = bytes.data() + h.body_offset;
  for (std::size_t i = 0; i < h.vertex_count; ++i, record += h.record_size) {
    PointValues values;
    for (const auto& p : h.properties) values.set(p.slot, readScalar(record + p.offset, p.type));
    builder.add(values);
  }
  return builder.finish(h.vertex_count);
}

CloudFile readAsciiBody(const std::filesystem::path& path, const std::string& bytes, const PlyHeader& h) {
  // Each value takes at least a digit and a separator.
  CloudBuilder builder(path, slots(h),
                       plausiblePoints(h.vertex_count, bytes.size() - h.body_offset, 2 * h.properties.size()));
  std::size_t pos = h.body_offset;
  for (std::size_t i = 0; i < h.vertex_count; ++i) {
    const std::size_t line = h.body_line + i;
    if (pos >= bytes.size())
      fail(path,
           "truncated: " + std::to_string(h.vertex_count) + " vertices declared, " + std::to_string(i) + " found");
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) eol = bytes.size();
    const auto w = words(std::string_view(bytes).substr(pos, eol - pos));
    pos = eol + 1;
    if (w.size() != h.properties.size())
      fail(path, at(line) + std::to_string(w.size()) + " values, expected " + std::to_string(h.properties.size()));
    PointValues values;
    for (std::size_t k = 0; k < w.size(); ++k) {
      const auto value = parseNumber(w[k]);  // strtod also reads nan and inf
      if (!value) fail(path, at(line) + "'" + w[k] + "' is not a number");
      values.set(h.properties[k].slot, *value);
    }
    builder.add(values);
  }
  return builder.finish(h.vertex_count);
}

struct OutField {
  const char* name;
  const char* type;
};

std::vector<OutField> outFields(const PointCloud& c) {
  std::vector<OutField> f{{"x", "float"}, {"y", "float"}, {"z", "float"}};
  if (c.hasNormals()) f.insert(f.end(), {{"nx", "float"}, {"ny", "float"}, {"nz", "float"}});
  if (c.hasIntensities()) f.push_back({"intensity", "float"});
  if (c.hasRings()) f.push_back({"ring", "ushort"});
  if (c.hasTimes()) f.push_back({"time", "float"});
  return f;
}

}  // namespace

CloudFile readPly(const std::filesystem::path& path, const std::string& bytes) {
  const PlyHeader header = parseHeader(path, bytes);
  return header.binary ? readBinaryBody(path, bytes, header) : readAsciiBody(path, bytes, header);
}

void writePly(std::ostream& out, const PointCloud& c, bool binary) {
  out << "ply\nformat " << (binary ? "binary_little_endian" : "ascii") << " 1.0\ncomment tunnelslam\n";
  out << "element vertex " << c.size() << "\n";
  for (const auto& f : outFields(c)) out << "property " << f.type << " " << f.name << "\n";
  out << "end_header\n";
  writeBody(out, c, binary);
}

}  // namespace tslam::registration::detail
