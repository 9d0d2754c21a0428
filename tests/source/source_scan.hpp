#pragma once
// A C++ source file's lines and function bodies, found by a lexical scan:
// comments, string and character literals and preprocessor lines are blanked,
// then braces are matched. A body is a brace block whose header (the text
// since the last ';', '{' or '}') ends in a parameter list, optionally with
// qualifiers or a trailing return type, and that is not inside another body
// (a lambda or a local class counts toward its enclosing function).
#include <cstddef>
#include <string>
#include <vector>

namespace tslam::test {

struct FunctionBody {
  std::size_t first_line = 0;  // 1-based line of the opening brace
  std::size_t lines = 0;       // lines strictly between the braces
  std::string header;          // the text before the brace: its first 80 characters, on one line
};

// The code with comments, literals and preprocessor lines replaced by spaces (newlines kept).
std::string blankNonCode(const std::string& source);
std::vector<FunctionBody> functionBodies(const std::string& source);

}  // namespace tslam::test
