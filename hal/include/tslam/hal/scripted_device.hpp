#pragma once
// A scripted backend for tests: plays a list of steps (data, silence,
// disconnect, reconnect, garbage) through the real Device life cycle, on a
// virtual clock advanced by the script, so health transitions are exact.
#include <deque>
#include <string>
#include <utility>
#include <variant>

#include "tslam/hal/device.hpp"

namespace tslam::hal {

namespace script {
template <class Message>
struct Data {
  Message message;
};
struct Silence {
  Duration duration;
};  // nothing arrives for this long
struct Disconnect {
  std::string reason;
};
struct Reconnect {};
struct Garbage {
  std::string what;
};  // an undecodable input, discarded
}  // namespace script

template <class Message>
class ScriptedDevice final : public Device<Message> {
 public:
  using Step =
      std::variant<script::Data<Message>, script::Silence, script::Disconnect, script::Reconnect, script::Garbage>;

  ScriptedDevice(std::string name, Duration stale_after) : name_(std::move(name)), stale_after_(stale_after) {}

  ScriptedDevice& data(Message m) { return push(script::Data<Message>{std::move(m)}); }
  ScriptedDevice& silence(Duration d) { return push(script::Silence{d}); }
  ScriptedDevice& disconnect(std::string reason) { return push(script::Disconnect{std::move(reason)}); }
  ScriptedDevice& reconnect() { return push(script::Reconnect{}); }
  ScriptedDevice& garbage(std::string what) { return push(script::Garbage{std::move(what)}); }
  // Makes the next open() throw, as a missing device would.
  void failOpenWith(std::string reason) { open_failure_ = std::move(reason); }

  std::string name() const override { return name_; }

  void open() override {
    if (!open_failure_.empty()) throw DeviceError(name_ + ": cannot open: " + open_failure_);
    open_ = true;
    connected_ = true;
    reason_.clear();
  }

  ReadResult<Message> read(Duration timeout) override {
    if (!open_) return {ReadStatus::disconnected, std::nullopt, name_ + ": not open"};
    while (!steps_.empty()) {
      Step step = std::move(steps_.front());
      steps_.pop_front();
      if (auto* d = std::get_if<script::Data<Message>>(&step)) {
        if (!connected_) continue;  // bytes sent while unplugged never arrive
        now_ = d->message.stamp;
        last_data_ = now_;
        ++messages_;
        return {ReadStatus::message, std::move(d->message), {}};
      }
      if (auto* s = std::get_if<script::Silence>(&step)) {
        now_ += s->duration;
        if (s->duration > timeout) return {ReadStatus::timeout, std::nullopt, name_ + ": no data"};
        continue;
      }
      if (auto* x = std::get_if<script::Disconnect>(&step)) {
        connected_ = false;
        reason_ = x->reason;
        return {ReadStatus::disconnected, std::nullopt, name_ + ": " + x->reason};
      }
      if (std::holds_alternative<script::Reconnect>(step)) {
        connected_ = true;
        reason_.clear();
        continue;
      }
      ++garbage_;
    }
    return {ReadStatus::end_of_stream, std::nullopt, name_ + ": script finished"};
  }

  Health health() const override {
    Health h;
    h.last_data = last_data_;
    h.messages = messages_;
    h.garbage = garbage_;
    if (!open_) {
      h.state = HealthState::disconnected;
      h.reason = "not open";
    } else if (!connected_) {
      h.state = HealthState::disconnected;
      h.reason = reason_;
    } else if (!last_data_ || now_ - *last_data_ > stale_after_) {
      h.state = HealthState::stale;
      h.reason = last_data_ ? "no data for " + std::to_string(toSeconds(now_ - *last_data_)) + " s" : "no data yet";
    } else {
      h.state = HealthState::ok;
    }
    return h;
  }

  void close() override { open_ = false; }

 private:
  ScriptedDevice& push(Step s) {
    steps_.push_back(std::move(s));
    return *this;
  }

  std::string name_;
  Duration stale_after_;
  std::deque<Step> steps_;
  std::string open_failure_;
  bool open_ = false;
  bool connected_ = false;
  std::string reason_;
  Time now_{};
  std::optional<Time> last_data_;
  std::uint64_t messages_ = 0;
  std::uint64_t garbage_ = 0;
};

}  // namespace tslam::hal
