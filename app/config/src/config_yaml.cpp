// The two ConfigVisitors: one reads and validates YAML, one prints YAML.
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

#include "tslam/app/config.hpp"

namespace tslam::app {

namespace {

std::string joinLines(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += (out.empty() ? "" : "\n") + l;
  return out;
}

std::string formatNumber(double v) {
  std::ostringstream s;
  s << std::setprecision(15) << v;
  return s.str();
}

// Walks the YAML tree alongside the schema. Missing keys keep their
// defaults; every problem is collected so the user sees them all at once.
class YamlReader final : public ConfigVisitor {
 public:
  YamlReader(YAML::Node root, std::string source) : source_(std::move(source)) {
    stack_.push_back({std::move(root), ""});
  }

  void finish() {
    checkUnknownKeys(stack_.back());
    if (!problems_.empty()) throw ConfigError(problems_);
  }

  void section(std::string_view key, std::string_view, const std::function<void()>& body) override {
    YAML::Node node = lookup(key);
    if (node && !node.IsMap()) {
      problem(node, key, "expected a mapping (a section of options)");
      return;
    }
    stack_.push_back({node ? node : YAML::Node(YAML::NodeType::Map), path(key)});
    body();
    checkUnknownKeys(stack_.back());
    stack_.pop_back();
  }

  void field(std::string_view key, bool& value, std::string_view) override {
    if (YAML::Node n = scalar(key)) convert(n, key, value, "true or false");
  }
  void field(std::string_view key, int& value, std::string_view, Range range) override {
    if (YAML::Node n = scalar(key); n && convert(n, key, value, "an integer")) checkRange(n, key, value, range);
  }
  void field(std::string_view key, std::uint64_t& value, std::string_view) override {
    if (YAML::Node n = scalar(key)) {
      if (n.Scalar().starts_with('-'))
        problem(n, key, "expected a non-negative integer, got '" + n.Scalar() + "'");
      else
        convert(n, key, value, "a non-negative integer");
    }
  }
  void field(std::string_view key, double& value, std::string_view, Range range) override {
    YAML::Node n = scalar(key);
    if (!n || !convert(n, key, value, "a number")) return;
    if (!std::isfinite(value))
      problem(n, key, "expected a finite number, got '" + n.Scalar() + "'");
    else
      checkRange(n, key, value, range);
  }
  void field(std::string_view key, std::string& value, std::string_view) override {
    if (YAML::Node n = scalar(key)) value = n.Scalar();
  }
  void choice(std::string_view key, std::string& value, const std::vector<std::string>& choices,
              std::string_view) override {
    YAML::Node n = scalar(key);
    if (!n) return;
    for (const auto& c : choices)
      if (n.Scalar() == c) {
        value = c;
        return;
      }
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
    problem(n, key, "'" + n.Scalar() + "' is not one of: " + list);
  }
  void field(std::string_view key, std::vector<double>& value, std::size_t size, std::string_view) override {
    YAML::Node n = lookup(key);
    if (!n) return;
    if (!n.IsSequence() || (size != 0 && n.size() != size)) {
      problem(n, key, size ? "expected a list of " + std::to_string(size) + " numbers" : "expected a list of numbers");
      return;
    }
    std::vector<double> parsed;
    for (const auto& item : n) {
      double d = 0;
      if (!item.IsScalar() || !YAML::convert<double>::decode(item, d) || !std::isfinite(d)) {
        problem(item, key, "expected a finite number in the list");
        return;
      }
      parsed.push_back(d);
    }
    value = std::move(parsed);
  }
  void list(std::string_view key, std::string_view, std::size_t& size,
            const std::function<void(std::size_t)>& item) override {
    YAML::Node n = lookup(key);
    if (!n || n.IsNull()) return;
    if (!n.IsSequence()) {
      problem(n, key, "expected a list");
      return;
    }
    const std::string list_path = path(key);
    size = n.size();
    for (std::size_t i = 0; i < size; ++i) {
      const YAML::Node element = n[i];
      const std::string element_path = list_path + "[" + std::to_string(i) + "]";
      if (!element.IsMap()) {
        problems_.push_back(location(element) + "key '" + element_path + "': expected a mapping (an item's fields)");
        continue;
      }
      stack_.push_back({element, element_path});
      item(i);
      checkUnknownKeys(stack_.back());
      stack_.pop_back();
    }
  }

 private:
  struct Level {
    YAML::Node node;
    std::string path;
    std::set<std::string> known{};
  };

  std::string path(std::string_view key) const {
    const std::string& parent = stack_.back().path;
    return parent.empty() ? std::string(key) : parent + "." + std::string(key);
  }

  YAML::Node lookup(std::string_view key) {
    Level& level = stack_.back();
    level.known.insert(std::string(key));
    if (!level.node.IsMap()) return YAML::Node();
    return level.node[std::string(key)];
  }

  YAML::Node scalar(std::string_view key) {
    YAML::Node n = lookup(key);
    if (n && !n.IsScalar()) {
      problem(n, key, "expected a single value");
      return YAML::Node();
    }
    if (n && n.IsNull()) return YAML::Node();
    return n;
  }

  template <class T>
  bool convert(const YAML::Node& n, std::string_view key, T& value, const char* expected) {
    T parsed{};
    if (!YAML::convert<T>::decode(n, parsed)) {
      problem(n, key, std::string("expected ") + expected + ", got '" + n.Scalar() + "'");
      return false;
    }
    value = parsed;
    return true;
  }

  void checkRange(const YAML::Node& n, std::string_view key, double value, Range range) {
    if (value < range.min || value > range.max)
      problem(n, key,
              "value " + n.Scalar() + " is out of range [" + formatNumber(range.min) + ", " + formatNumber(range.max) +
                  "]");
  }

  void checkUnknownKeys(const Level& level) {
    if (!level.node.IsMap()) return;
    for (const auto& kv : level.node) {
      const std::string key = kv.first.as<std::string>();
      if (!level.known.count(key)) {
        const std::string full = level.path.empty() ? key : level.path + "." + key;
        problems_.push_back(location(kv.first) + "unknown key '" + full + "'");
      }
    }
  }

  std::string location(const YAML::Node& n) const {
    const YAML::Mark m = n.Mark();
    return source_ + ":" + (m.line >= 0 ? std::to_string(m.line + 1) : std::string("?")) + ": ";
  }

  void problem(const YAML::Node& n, std::string_view key, const std::string& what) {
    problems_.push_back(location(n) + "key '" + path(key) + "': " + what);
  }

  std::string source_;
  std::vector<Level> stack_;
  std::vector<std::string> problems_;
};

// Prints the schema as YAML with each option's documentation as a comment.
class YamlPrinter final : public ConfigVisitor {
 public:
  explicit YamlPrinter(bool with_docs) : with_docs_(with_docs) {}
  std::string text() const { return out_.str(); }

  void section(std::string_view key, std::string_view doc, const std::function<void()>& body) override {
    comment(doc);
    out_ << indent() << key << ":\n";
    ++depth_;
    body();
    --depth_;
  }
  void field(std::string_view key, bool& value, std::string_view doc) override {
    line(key, value ? "true" : "false", doc);
  }
  void field(std::string_view key, int& value, std::string_view doc, Range range) override {
    line(key, std::to_string(value), withRange(doc, range));
  }
  void field(std::string_view key, std::uint64_t& value, std::string_view doc) override {
    line(key, std::to_string(value), doc);
  }
  void field(std::string_view key, double& value, std::string_view doc, Range range) override {
    line(key, formatNumber(value), withRange(doc, range));
  }
  void field(std::string_view key, std::string& value, std::string_view doc) override {
    line(key, YAML::Dump(YAML::Node(value)), doc);
  }
  void choice(std::string_view key, std::string& value, const std::vector<std::string>& choices,
              std::string_view doc) override {
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "" : "|") + c;
    line(key, value, std::string(doc) + " (" + list + ")");
  }
  void field(std::string_view key, std::vector<double>& value, std::size_t, std::string_view doc) override {
    std::string list = "[";
    for (std::size_t i = 0; i < value.size(); ++i) list += (i ? ", " : "") + formatNumber(value[i]);
    line(key, list + "]", doc);
  }
  // Items as a block sequence; with the docs, the dash stands on its own
  // line so that the first field's comment can follow it.
  void list(std::string_view key, std::string_view doc, std::size_t& size,
            const std::function<void(std::size_t)>& item) override {
    comment(doc);
    out_ << indent() << key << ":" << (size == 0 ? " []" : "") << "\n";
    depth_ += 2;  // the dash one level in, the item's fields after it
    for (std::size_t i = 0; i < size; ++i) {
      if (with_docs_) out_ << std::string(2 * static_cast<std::size_t>(depth_ - 1), ' ') << "-\n";
      dash_pending_ = !with_docs_;
      item(i);
    }
    depth_ -= 2;
  }

 private:
  std::string indent() {
    if (!dash_pending_) return std::string(2 * static_cast<std::size_t>(depth_), ' ');
    dash_pending_ = false;
    return std::string(2 * static_cast<std::size_t>(depth_ - 1), ' ') + "- ";
  }
  void comment(std::string_view doc) {
    if (with_docs_ && !doc.empty()) out_ << indent() << "# " << doc << "\n";
  }
  void line(std::string_view key, const std::string& value, std::string_view doc) {
    comment(doc);
    out_ << indent() << key << ": " << value << "\n";
  }
  static std::string withRange(std::string_view doc, Range r) {
    std::string s(doc);
    const bool lo = std::isfinite(r.min), hi = std::isfinite(r.max);
    if (lo && hi)
      s += " [" + formatNumber(r.min) + ", " + formatNumber(r.max) + "]";
    else if (lo)
      s += r.min > 0 && r.min < 1e-300 ? " (> 0)" : " (>= " + formatNumber(r.min) + ")";
    else if (hi)
      s += " (<= " + formatNumber(r.max) + ")";
    return s;
  }

  bool with_docs_;
  bool dash_pending_ = false;  // the next line opens a list item
  int depth_ = 0;
  std::ostringstream out_;
};

}  // namespace

ConfigError::ConfigError(std::vector<std::string> problems)
    : std::runtime_error(joinLines(problems)), problems_(std::move(problems)) {}

void readYaml(const std::string& yaml_text, const std::string& source,
              const std::function<void(ConfigVisitor&)>& describe) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError({source + ":" + std::to_string(e.mark.line + 1) + ": invalid YAML: " + e.msg});
  }
  if (root && !root.IsNull() && !root.IsMap())
    throw ConfigError({source + ":1: expected a mapping of sections at the top level"});
  YamlReader reader(root && root.IsMap() ? root : YAML::Node(YAML::NodeType::Map), source);
  describe(reader);
  reader.finish();
}

std::string printYaml(const std::function<void(ConfigVisitor&)>& describe, bool with_docs) {
  YamlPrinter printer(with_docs);
  describe(printer);
  return printer.text();
}

Config parseConfig(const std::string& yaml_text, const std::string& source, Config base) {
  Config config = std::move(base);
  readYaml(yaml_text, source, [&config](ConfigVisitor& v) { describe(v, config); });
  return config;
}

Config loadConfig(const std::filesystem::path& path, Config base) {
  // A folder opens as a stream that reads nothing: it would check as an empty, valid file.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError({path.string() + ": is a directory, not a configuration file"});
  std::ifstream in(path);
  if (!in) throw ConfigError({path.string() + ": cannot open configuration file"});
  std::stringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError({path.string() + ": read error"});
  const std::string base_site = base.site;
  Config config = parseConfig(text.str(), path.string(), std::move(base));
  // The file's own `site:` is relative to the file, as an operator keeps them side by side.
  if (config.site != base_site && !config.site.empty() && std::filesystem::path(config.site).is_relative())
    config.site = (path.parent_path() / config.site).lexically_normal().string();
  return config;
}

std::string defaultConfigYaml(const std::string& profile) {
  Config defaults = profile.empty() ? Config{} : withProfile(profile);
  const std::string title = profile.empty() ? "every option with its default"
                                            : "every option with its default under profile '" + profile + "'";
  return "# tunnelslam configuration: " + title + ".\n" +
         printYaml([&defaults](ConfigVisitor& v) { describe(v, defaults); }, true);
}

std::string toYaml(const Config& config) {
  Config copy = config;
  return printYaml([&copy](ConfigVisitor& v) { describe(v, copy); }, false);
}

}  // namespace tslam::app
