#pragma once
// The result of decoding device bytes: a value, or an error saying why not.
// Decoders are pure functions: no state, no exceptions on bad input.
#include <optional>
#include <string>
#include <utility>

namespace tslam::hal::codec {

template <class T>
class Decoded {
 public:
  static Decoded success(T value) { return Decoded(std::move(value), {}); }
  static Decoded failure(std::string error) { return Decoded(std::nullopt, std::move(error)); }

  bool ok() const noexcept { return value_.has_value(); }
  explicit operator bool() const noexcept { return ok(); }
  const T& value() const { return *value_; }
  T& value() { return *value_; }
  const T& operator*() const { return *value_; }
  const T* operator->() const { return &*value_; }
  // Why decoding failed ("" on success), e.g. "length 1205, expected 1206".
  const std::string& error() const noexcept { return error_; }

 private:
  Decoded(std::optional<T> value, std::string error) : value_(std::move(value)), error_(std::move(error)) {}
  std::optional<T> value_;
  std::string error_;
};

}  // namespace tslam::hal::codec
