# The bag fixtures are written by the official npm libraries, installed into
# the build folder on first use.
add_library(tslam_ros2_fixtures STATIC bag_fixtures.cpp)
target_link_libraries(tslam_ros2_fixtures PUBLIC tslam_test_support tslam::hal nlohmann_json::nlohmann_json)
target_compile_definitions(tslam_ros2_fixtures PRIVATE
  TSLAM_ROS2_NPM_DIR="${CMAKE_CURRENT_BINARY_DIR}/npm"
  TSLAM_ROS2_MAKE_BAG="${CMAKE_CURRENT_SOURCE_DIR}/make_bag.mjs")
tslam_set_warnings(tslam_ros2_fixtures)

tslam_add_test_suite(tslam_ros2_tests
  SOURCES test_cdr.cpp test_bag.cpp test_bag_camera.cpp
  DEPENDS tslam_ros2_fixtures tslam::hal)
add_dependencies(tslam_ros2_tests tunnelslam)

# Whole surveys: not run under the cross build's emulator (make cross-ci).
tslam_add_test_suite(tslam_ros2_survey_tests
  SOURCES test_bag_survey.cpp
  DEPENDS tslam_ros2_fixtures tslam::app BZip2::BZip2)
