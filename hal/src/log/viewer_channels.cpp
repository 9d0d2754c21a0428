#include "tslam/hal/log/viewer_channels.hpp"

#include <nlohmann/json.hpp>

#include "json_fields.hpp"
#include "tslam/hal/ros2/ros2_write.hpp"

namespace tslam::hal::log {

using nlohmann::json;

namespace {

using detail::stampJson;
using detail::vec3Json;
json poseJson(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.rotation());
  return {{"position", vec3Json(T.translation())},
          {"orientation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}}};
}

// The JSON Schemas name the Foxglove type (the schema name is what Foxglove
// dispatches on) and the fields we write.
json object(json properties) { return {{"type", "object"}, {"properties", std::move(properties)}}; }
json number() { return {{"type", "number"}}; }
json timeSchema() { return object({{"sec", {{"type", "integer"}}}, {"nsec", {{"type", "integer"}}}}); }
json vector3Schema() { return object({{"x", number()}, {"y", number()}, {"z", number()}}); }
json poseSchema() {
  return object({{"position", vector3Schema()},
                 {"orientation", object({{"x", number()}, {"y", number()}, {"z", number()}, {"w", number()}})}});
}
ChannelSpec foxgloveSpec(std::string topic, const char* name, json properties) {
  json schema = object(std::move(properties));
  schema["title"] = name;
  return jsonChannelSpec(std::move(topic), name, schema.dump());
}

}  // namespace

ChannelSpec posesChannelSpec(std::string topic) {
  return foxgloveSpec(std::move(topic), "foxglove.PosesInFrame",
                      {{"timestamp", timeSchema()},
                       {"frame_id", {{"type", "string"}}},
                       {"poses", {{"type", "array"}, {"items", poseSchema()}}}});
}

std::string posesJson(Time stamp, const std::string& frame_id, std::span<const Eigen::Isometry3d> T_frame_robot) {
  json poses = json::array();
  for (const Eigen::Isometry3d& T : T_frame_robot) poses.push_back(poseJson(T));
  return json{{"timestamp", stampJson(stamp)}, {"frame_id", frame_id}, {"poses", poses}}.dump();
}

ChannelSpec transformsChannelSpec(std::string topic) {
  const json transform = object({{"timestamp", timeSchema()},
                                 {"parent_frame_id", {{"type", "string"}}},
                                 {"child_frame_id", {{"type", "string"}}},
                                 {"translation", vector3Schema()},
                                 {"rotation", poseSchema()["properties"]["orientation"]}});
  return foxgloveSpec(std::move(topic), "foxglove.FrameTransforms",
                      {{"transforms", {{"type", "array"}, {"items", transform}}}});
}

std::string transformsJson(Time stamp, const std::vector<FrameTransform>& transforms) {
  json list = json::array();
  for (const FrameTransform& t : transforms) {
    const json pose = poseJson(t.T_parent_child);
    list.push_back({{"timestamp", stampJson(stamp)},
                    {"parent_frame_id", t.parent_frame},
                    {"child_frame_id", t.child_frame},
                    {"translation", pose["position"]},
                    {"rotation", pose["orientation"]}});
  }
  return json{{"transforms", list}}.dump();
}

ChannelSpec sceneChannelSpec(std::string topic) {
  const json color = object({{"r", number()}, {"g", number()}, {"b", number()}, {"a", number()}});
  const json line = object({{"type", {{"type", "integer"}, {"description", "0 strip, 1 loop, 2 list"}}},
                            {"pose", poseSchema()},
                            {"thickness", number()},
                            {"scale_invariant", {{"type", "boolean"}}},
                            {"points", {{"type", "array"}, {"items", vector3Schema()}}},
                            {"color", color},
                            {"colors", {{"type", "array"}, {"items", color}}},
                            {"indices", {{"type", "array"}, {"items", {{"type", "integer"}}}}}});
  const json entity = object({{"timestamp", timeSchema()},
                              {"frame_id", {{"type", "string"}}},
                              {"id", {{"type", "string"}}},
                              {"frame_locked", {{"type", "boolean"}}},
                              {"lines", {{"type", "array"}, {"items", line}}}});
  return foxgloveSpec(std::move(topic), "foxglove.SceneUpdate",
                      {{"deletions", {{"type", "array"}}}, {"entities", {{"type", "array"}, {"items", entity}}}});
}

std::string sceneJson(Time stamp, const std::string& frame_id, const std::vector<SceneLines>& lines) {
  constexpr int kLineList = 2;
  json entities = json::array();
  for (const SceneLines& l : lines) {
    json points = json::array();
    for (const auto& [a, b] : l.segments) {
      points.push_back(vec3Json(a));
      points.push_back(vec3Json(b));
    }
    const json rgba{{"r", l.rgba[0]}, {"g", l.rgba[1]}, {"b", l.rgba[2]}, {"a", l.rgba[3]}};
    const json line{{"type", kLineList},          {"pose", poseJson(Eigen::Isometry3d::Identity())},
                    {"thickness", 2.0},           {"scale_invariant", true},
                    {"points", points},           {"color", rgba},
                    {"colors", json::array()},    {"indices", json::array()}};
    entities.push_back({{"timestamp", stampJson(stamp)},
                        {"frame_id", frame_id},
                        {"id", l.entity_id},
                        {"lifetime", {{"sec", 0}, {"nsec", 0}}},
                        {"frame_locked", false},
                        {"metadata", json::array()},
                        {"arrows", json::array()},
                        {"cubes", json::array()},
                        {"spheres", json::array()},
                        {"cylinders", json::array()},
                        {"lines", json::array({line})},
                        {"triangles", json::array()},
                        {"texts", json::array()},
                        {"models", json::array()}});
  }
  return json{{"deletions", json::array()}, {"entities", entities}}.dump();
}

ChannelSpec mapChannelSpec(std::string topic) {
  return {std::move(topic), ros2::kCdrEncoding,
          Schema{0, ros2::kPointCloud2Type, ros2::kRos2MsgSchemaEncoding, ros2::messageDefinition(ros2::kPointCloud2Type)}};
}

std::string mapCdr(Time stamp, const std::string& frame_id, std::span<const Eigen::Vector3f> points) {
  const std::vector<std::uint8_t> bytes = ros2::encodePointCloud2(stamp, frame_id, points);
  return {bytes.begin(), bytes.end()};
}

}  // namespace tslam::hal::log
