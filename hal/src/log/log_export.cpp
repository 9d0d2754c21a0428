#include "tslam/hal/log/log_export.hpp"

#include <map>
#include <nlohmann/json.hpp>

#include "tslam/hal/log/message_codec.hpp"

namespace tslam::hal::log {

namespace {

using Json = nlohmann::json;
using Row = std::map<std::string, std::string>;

std::string cell(const Json& value) {
  if (value.is_null()) return "nan";
  if (!value.is_string()) return value.dump();
  const std::string s = value.get<std::string>();
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string quoted = "\"";
  for (char c : s) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

void flatten(const Json& value, const std::string& name, Row& row, std::vector<std::string>& columns) {
  if (value.is_object() || value.is_array()) {
    std::size_t index = 0;
    for (auto it = value.begin(); it != value.end(); ++it, ++index) {
      const std::string key = value.is_object() ? it.key() : std::to_string(index);
      flatten(*it, name.empty() ? key : name + "." + key, row, columns);
    }
    return;
  }
  if (!row.count(name) && std::find(columns.begin(), columns.end(), name) == columns.end()) columns.push_back(name);
  row[name] = cell(value);
}

Row flattenMessage(const McapReader& reader, const Channel& channel, const Message& m,
                   std::vector<std::string>& columns) {
  const std::string where = reader.path().string() + ": " + channel.topic + " message #" + std::to_string(m.sequence) +
                            " at t = " + exactSeconds(m.log_time) + " s";
  Json j = Json::parse(m.data.begin(), m.data.end(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw LogError(where + ": not a JSON object");
  j.erase("stamp");
  Row row;
  flatten(j, "", row, columns);
  return row;
}

// Runs `each` over the channel's messages in log-time order.
template <class Each>
void forEachMessage(const McapReader& reader, const Channel& channel, Each each) {
  MessageCursor cursor(reader, {channel.id});
  while (auto m = cursor.next()) each(*m);
}

}  // namespace

std::string exactSeconds(std::uint64_t ns) {
  std::string frac = std::to_string(ns % 1'000'000'000ULL);
  frac.insert(0, 9 - frac.size(), '0');
  return std::to_string(ns / 1'000'000'000ULL) + "." + frac;
}

std::uint64_t writeChannelCsv(const McapReader& reader, const Channel& channel, std::ostream& out) {
  if (channel.message_encoding != kJsonEncoding)
    throw LogError(reader.path().string() + ": " + channel.topic + " is " + channel.message_encoding +
                   ", not json: no CSV form");
  // Pass 1 finds every column; pass 2 writes the rows.
  std::vector<std::string> columns;
  forEachMessage(reader, channel, [&](const Message& m) { flattenMessage(reader, channel, m, columns); });
  out << "t,sequence";
  for (const std::string& c : columns) out << ',' << c;
  out << '\n';
  std::uint64_t rows = 0;
  std::vector<std::string> unused;
  forEachMessage(reader, channel, [&](const Message& m) {
    const Row row = flattenMessage(reader, channel, m, unused);
    out << exactSeconds(m.log_time) << ',' << m.sequence;
    for (const std::string& c : columns) {
      const auto it = row.find(c);
      out << ',' << (it == row.end() ? std::string() : it->second);
    }
    out << '\n';
    ++rows;
  });
  if (!out) throw LogError("cannot write the CSV of " + channel.topic);
  return rows;
}

}  // namespace tslam::hal::log
