#include "source_scan.hpp"

#include <algorithm>
#include <cctype>
#include <regex>

namespace tslam::test {
namespace {

// Blanks text[from, to) except newlines.
void blank(std::string& text, std::size_t from, std::size_t to) {
  for (std::size_t i = from; i < to && i < text.size(); ++i)
    if (text[i] != '\n') text[i] = ' ';
}

// The end of a quoted literal starting at `open` (escapes honoured).
std::size_t quotedEnd(const std::string& s, std::size_t open) {
  const char quote = s[open];
  std::size_t i = open + 1;
  while (i < s.size() && s[i] != quote && s[i] != '\n') i += s[i] == '\\' ? 2 : 1;
  return std::min(i + 1, s.size());
}

// The end of a raw string literal R"delim( ... )delim" whose '"' is at `quote`.
std::size_t rawEnd(const std::string& s, std::size_t quote) {
  const std::size_t paren = s.find('(', quote);
  if (paren == std::string::npos) return s.size();
  const std::string close = ")" + s.substr(quote + 1, paren - quote - 1) + "\"";
  const std::size_t end = s.find(close, paren);
  return end == std::string::npos ? s.size() : end + close.size();
}

bool startsLine(const std::string& s, std::size_t i) {
  while (i > 0 && (s[i - 1] == ' ' || s[i - 1] == '\t')) --i;
  return i == 0 || s[i - 1] == '\n';
}

bool isIdentifierChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

std::string trimmed(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\n");
  if (first == std::string::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\n") - first + 1);
}

bool isFunctionHeader(const std::string& header) {
  static const std::regex signature(
      R"(\)\s*(const|noexcept|override|final|mutable|\s)*(->\s*[\w:<>,\s\*&]+)?(\s*:\s*[\s\S]*[\)\}])?$)");
  static const std::regex control(R"((^|[^\w])(if|for|while|switch|catch)\s*\()");
  if (header.empty() || !std::regex_search(header, signature)) return false;
  // The statement's last line decides: `} else if (x) {` or `for (...) {`.
  const std::string last_line = header.substr(header.find_last_of('\n') + 1);
  if (std::regex_search(last_line, control)) return false;
  return header.find("](") == std::string::npos && header.find("= [") == std::string::npos;
}

}  // namespace

std::string blankNonCode(const std::string& source) {
  std::string s = source;
  std::size_t i = 0;
  while (i < s.size()) {
    if (s.compare(i, 2, "//") == 0) {
      const std::size_t end = s.find('\n', i);
      blank(s, i, end == std::string::npos ? s.size() : end);
      i = end == std::string::npos ? s.size() : end;
    } else if (s.compare(i, 2, "/*") == 0) {
      const std::size_t end = s.find("*/", i + 2);
      const std::size_t stop = end == std::string::npos ? s.size() : end + 2;
      blank(s, i, stop);
      i = stop;
    } else if (s[i] == '"' && i > 0 && s[i - 1] == 'R' && (i < 2 || !isIdentifierChar(s[i - 2]))) {
      const std::size_t end = rawEnd(s, i);
      blank(s, i, end);
      i = end;
    } else if (s[i] == '"' || (s[i] == '\'' && (i == 0 || !std::isxdigit(static_cast<unsigned char>(s[i - 1]))))) {
      // A quote after a hex digit is a digit separator (1'000), not a character literal.
      const std::size_t end = quotedEnd(s, i);
      blank(s, i, end);
      i = end;
    } else if (s[i] == '#' && startsLine(s, i)) {
      std::size_t end = i;
      do {  // a directive continues over lines ending in a backslash
        end = s.find('\n', end + 1);
      } while (end != std::string::npos && end > 0 && s[end - 1] == '\\');
      blank(s, i, end == std::string::npos ? s.size() : end);
      i = end == std::string::npos ? s.size() : end;
    } else {
      ++i;
    }
  }
  return s;
}

std::vector<FunctionBody> functionBodies(const std::string& source) {
  const std::string code = blankNonCode(source);
  // An `init` block is a member initialiser's braces (`: x_{a}`): the
  // constructor's header goes on after it.
  enum class Kind { body, init, other };
  struct Open {
    Kind kind;
    std::size_t line;
    std::string header;
  };
  static const std::regex member_initialisers(R"(\)\s*(noexcept\s*)?:[^;]*$)");
  std::vector<Open> open;
  std::vector<FunctionBody> bodies;
  std::size_t header_start = 0, line = 1;
  bool in_body = false;
  for (std::size_t i = 0; i < code.size(); ++i) {
    const char c = code[i];
    if (c == '\n') ++line;
    bool keeps_header = false;
    if (c == '{') {
      const std::string header = trimmed(code.substr(header_start, i - header_start));
      Kind kind = Kind::other;
      if (!in_body && isFunctionHeader(header))
        kind = Kind::body;
      else if (!in_body && std::regex_search(header, member_initialisers))
        kind = Kind::init;
      in_body = in_body || kind == Kind::body;
      keeps_header = kind == Kind::init;
      std::string shown = header.substr(0, 80);
      std::replace(shown.begin(), shown.end(), '\n', ' ');
      open.push_back({kind, line, shown});
    } else if (c == '}' && !open.empty()) {
      const Open block = open.back();
      open.pop_back();
      keeps_header = block.kind == Kind::init;
      if (block.kind == Kind::body) {
        in_body = false;
        bodies.push_back({block.line, line > block.line ? line - block.line - 1 : 0, block.header});
      }
    }
    if ((c == '{' || c == '}' || c == ';') && !keeps_header) header_start = i + 1;
  }
  return bodies;
}

}  // namespace tslam::test
