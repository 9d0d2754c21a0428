# The pipeline library alone: linking nothing but tslam::pipeline proves it
# needs no configuration, export or CLI code.
tslam_add_test_suite(tslam_pipeline_tests
  SOURCES test_pipeline_library.cpp
  DEPENDS tslam::pipeline)
