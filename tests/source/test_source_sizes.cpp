// The product's sources keep the house's sizes: files of at most 500 lines,
// functions of at most 80 (DESIGN.md; issue 27). The scanner is tested on
// snippets first, so a broken scanner cannot pass the product by finding nothing.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "source_scan.hpp"

namespace fs = std::filesystem;
using tslam::test::functionBodies;

namespace {

constexpr std::size_t kMaxFileLines = 500;
constexpr std::size_t kMaxFunctionLines = 80;

std::string readFile(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<fs::path> productSources() {
  std::vector<fs::path> files;
  for (const char* module : {"hal", "estimation", "registration", "graph", "app"})
    for (const auto& entry : fs::recursive_directory_iterator(fs::path(TSLAM_SOURCE_DIR) / module))
      if (entry.is_regular_file() && (entry.path().extension() == ".cpp" || entry.path().extension() == ".hpp"))
        files.push_back(entry.path());
  return files;
}

std::string lines(std::size_t n, const std::string& line) {
  std::string text;
  for (std::size_t i = 0; i < n; ++i) text += line + "\n";
  return text;
}

}  // namespace

TEST_CASE("the source scanner finds function bodies and their lengths", "[source]") {
  const std::string code = "namespace a {\n"
                           "// not code: void f() {\n"
                           "int f(int x) const {\n" +
                           lines(81, "  x += 1;") +
                           "}\n"
                           "}  // namespace a\n"
                           "Foo::Foo(int a) : x_{a}, y_(\"}\") {\n" +
                           lines(3, "  y();") +
                           "}\n"
                           "auto g() -> int {\n"
                           "  const char* s = R\"(}{)\";\n"
                           "  auto h = [](int v) {\n" +
                           lines(2, "    v++;") +
                           "  };\n"
                           "  if (s) {\n  }\n"
                           "  return 1'000;\n"
                           "}\n"
                           "struct S {\n  int k() { return 1; }\n};\n";
  const auto bodies = functionBodies(code);
  REQUIRE(bodies.size() == 4);
  CHECK(bodies[0].lines == 81);
  CHECK(bodies[0].first_line == 3);
  CHECK(bodies[1].lines == 3);
  CHECK_THAT(bodies[1].header, Catch::Matchers::StartsWith("Foo::Foo(int a)"));
  CHECK(bodies[2].lines == 8);  // the lambda and the if count toward g
  CHECK(bodies[3].lines == 0);
  CHECK(bodies[3].header == "int k()");
}

TEST_CASE("no product source file is over 500 lines, no function over 80", "[source]") {
  const auto files = productSources();
  REQUIRE(files.size() > 100);
  std::size_t functions = 0;
  for (const auto& file : files) {
    const std::string text = readFile(file);
    const auto file_lines = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
    INFO(file.string());
    CHECK(file_lines <= kMaxFileLines);
    for (const auto& body : functionBodies(text)) {
      ++functions;
      INFO(file.string() << ":" << body.first_line << " " << body.header << ": " << body.lines << " lines");
      CHECK(body.lines <= kMaxFunctionLines);
    }
  }
  // The scan found the product's functions, not a handful.
  CHECK(functions > 1000);
}
