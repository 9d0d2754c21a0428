#pragma once
// The configuration schema: every option is declared once, by a describe()
// function that walks a config struct with a ConfigVisitor. The same
// declaration reads YAML (validating types, ranges and unknown keys) and
// prints the documented default file, so the two cannot drift apart.
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace tslam::app {

// Inclusive numeric bounds of an option.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  static Range atLeast(double lo) { return {lo, std::numeric_limits<double>::infinity()}; }
  static Range positive() { return {std::numeric_limits<double>::min(), std::numeric_limits<double>::infinity()}; }
  static Range between(double lo, double hi) { return {lo, hi}; }
};

class ConfigVisitor {
 public:
  virtual ~ConfigVisitor() = default;
  virtual void section(std::string_view key, std::string_view doc, const std::function<void()>& body) = 0;
  virtual void field(std::string_view key, bool& value, std::string_view doc) = 0;
  virtual void field(std::string_view key, int& value, std::string_view doc, Range range) = 0;
  virtual void field(std::string_view key, std::uint64_t& value, std::string_view doc) = 0;
  virtual void field(std::string_view key, double& value, std::string_view doc, Range range) = 0;
  virtual void field(std::string_view key, std::string& value, std::string_view doc) = 0;
  // A string restricted to `choices`.
  virtual void choice(std::string_view key, std::string& value, const std::vector<std::string>& choices,
                      std::string_view doc) = 0;
  // A list of exactly `size` numbers (size 0: any length).
  virtual void field(std::string_view key, std::vector<double>& value, std::size_t size, std::string_view doc) = 0;
  // A list of items of one shape (the site file's doors): `size` is the
  // number of items (the reader sets it from the file), item(i) declares
  // item i's fields. Use listOf() below rather than this.
  virtual void list(std::string_view key, std::string_view doc, std::size_t& size,
                    const std::function<void(std::size_t)>& item) = 0;
};

// A list of T, each item declared by describe_item(v, T&).
template <class T, class DescribeItem>
void listOf(ConfigVisitor& v, std::string_view key, std::string_view doc, std::vector<T>& items,
            DescribeItem describe_item) {
  std::size_t size = items.size();
  v.list(key, doc, size, [&](std::size_t i) {
    if (items.size() <= i) items.resize(i + 1);
    describe_item(v, items[i]);
  });
  items.resize(size);
}

// Every problem found in a configuration file, one per line, each naming the
// file, the line and the dotted key.
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(std::vector<std::string> problems);
  const std::vector<std::string>& problems() const noexcept { return problems_; }

 private:
  std::vector<std::string> problems_;
};

// Any schema over YAML text (the configuration, the site file): `describe`
// declares the fields over the caller's struct, which receives what the
// text sets. Throws ConfigError with every problem (`source:line: key 'a.b': what`).
void readYaml(const std::string& yaml_text, const std::string& source,
              const std::function<void(ConfigVisitor&)>& describe);
// The schema's current values as YAML; with_docs adds each option's documentation.
std::string printYaml(const std::function<void(ConfigVisitor&)>& describe, bool with_docs);

}  // namespace tslam::app
