# Every external dependency, found once, exposed as an imported target.
# toolchains/install-deps.sh installs the Debian packages behind them.

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nanoflann REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(BZip2 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)

# Debian's OpenCV component packages ship no OpenCVConfig.cmake (only the
# libopencv-dev metapackage does, with VTK and GDAL behind it), so the few
# components we use are located directly.
find_path(TSLAM_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
add_library(tslam_opencv INTERFACE)
add_library(tslam::opencv ALIAS tslam_opencv)
target_include_directories(tslam_opencv SYSTEM INTERFACE ${TSLAM_OPENCV_INCLUDE_DIR})
foreach(component core imgproc features2d calib3d imgcodecs)
  find_library(TSLAM_OPENCV_${component}_LIBRARY opencv_${component} REQUIRED)
  target_link_libraries(tslam_opencv INTERFACE ${TSLAM_OPENCV_${component}_LIBRARY})
endforeach()

# Optional hardware libraries: code that uses them compiles only when found,
# and `tunnelslam --version` lists what was compiled in.
pkg_check_modules(LIBUSB IMPORTED_TARGET libusb-1.0)
pkg_check_modules(LIBGPIOD IMPORTED_TARGET libgpiod)
set(TSLAM_HAVE_LIBUSB ${LIBUSB_FOUND})
set(TSLAM_HAVE_LIBGPIOD ${LIBGPIOD_FOUND})

if(TSLAM_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED)
  include(Catch)
endif()
if(TSLAM_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
endif()
