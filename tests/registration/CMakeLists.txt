tslam_add_test_suite(tslam_registration_tests
  SOURCES
    test_cloud_io.cpp
    test_correlative_matcher.cpp
    test_features.cpp
    test_filters_normals.cpp
    test_icp.cpp
    test_local_map.cpp
    test_pcd_compressed.cpp
  DEPENDS tslam::registration)
# The LZF codec's own tests reach its private header.
target_include_directories(tslam_registration_tests PRIVATE ${PROJECT_SOURCE_DIR}/registration/src)

# PCL, an optional peer (toolchains/install-deps.sh --peers), for the
# benchmarks below and the binary_compressed fixture generator; never in the
# aarch64 sysroot.
if(NOT CMAKE_CROSSCOMPILING)
  # Debian's PCL config loads VTK, whose targets name MPI::MPI_C (a C target).
  include(CheckLanguage)
  check_language(C)
  if(CMAKE_C_COMPILER)
    enable_language(C)
    find_package(MPI QUIET COMPONENTS C)
  endif()
  find_package(PCL 1.10 QUIET COMPONENTS common io kdtree search features registration)
endif()
# PCL's own PCD reader and writer, for test_pcd_compressed.cpp (which skips
# visibly without it).
if(PCL_FOUND)
  add_executable(tslam_pcl_pcd_convert pcl_pcd_convert.cpp)
  target_include_directories(tslam_pcl_pcd_convert SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(tslam_pcl_pcd_convert PRIVATE ${PCL_LIBRARIES})
  tslam_set_warnings(tslam_pcl_pcd_convert)
  add_dependencies(tslam_registration_tests tslam_pcl_pcd_convert)
  target_compile_definitions(tslam_registration_tests PRIVATE
    TSLAM_PCL_PCD_CONVERT="$<TARGET_FILE:tslam_pcl_pcd_convert>")
endif()

# Our ICP against PCL's and Open3D's point-to-plane ICP, in one process on
# the same input. The peers are optional: each is compiled in only if found.
tslam_add_benchmark(tslam_registration_bench
  SOURCES bench_registration.cpp
  DEPENDS tslam::registration)
if(TARGET tslam_registration_bench)
  if(PCL_FOUND)
    target_sources(tslam_registration_bench PRIVATE bench_peer_pcl.cpp)
    target_compile_definitions(tslam_registration_bench PRIVATE TSLAM_HAVE_PCL=1)
    # gcc 12 -O3 reports false array-bounds errors inside PCL's and Eigen's
    # templates instantiated here.
    set_source_files_properties(bench_peer_pcl.cpp PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)
    target_include_directories(tslam_registration_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
    target_link_libraries(tslam_registration_bench PRIVATE ${PCL_LIBRARIES})
  endif()
  find_package(Open3D QUIET)
  find_package(OpenMP QUIET)
  if(Open3D_FOUND AND OpenMP_CXX_FOUND)
    target_sources(tslam_registration_bench PRIVATE bench_peer_open3d.cpp)
    target_compile_definitions(tslam_registration_bench PRIVATE TSLAM_HAVE_OPEN3D=1)
    target_link_libraries(tslam_registration_bench PRIVATE Open3D::Open3D OpenMP::OpenMP_CXX)
  endif()
endif()

# Feature registration from far guesses against PCL's and Open3D's global
# registration (optional peers), and its aliasing in the simulated tunnel.
tslam_add_benchmark(tslam_features_bench
  SOURCES bench_features.cpp
  DEPENDS tslam::registration tslam::hal)
if(TARGET tslam_features_bench)
  if(PCL_FOUND)
    target_sources(tslam_features_bench PRIVATE bench_features_pcl.cpp)
    target_compile_definitions(tslam_features_bench PRIVATE TSLAM_HAVE_PCL=1)
    set_source_files_properties(bench_features_pcl.cpp PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)
    target_include_directories(tslam_features_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
    target_link_libraries(tslam_features_bench PRIVATE ${PCL_LIBRARIES})
  endif()
  if(Open3D_FOUND AND OpenMP_CXX_FOUND)
    target_sources(tslam_features_bench PRIVATE bench_features_open3d.cpp)
    target_compile_definitions(tslam_features_bench PRIVATE TSLAM_HAVE_OPEN3D=1)
    target_link_libraries(tslam_features_bench PRIVATE Open3D::Open3D OpenMP::OpenMP_CXX)
  endif()
endif()
