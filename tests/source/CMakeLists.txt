# The house rules a reviewer would otherwise count by hand (DESIGN.md, issue
# 27): no product source file over 500 lines, no product function over 80.
tslam_add_test_suite(tslam_source_tests SOURCES test_source_sizes.cpp source_scan.cpp)
target_compile_definitions(tslam_source_tests PRIVATE TSLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
