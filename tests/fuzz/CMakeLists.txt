# libFuzzer targets, one per parser and decoder (issue 32). Built only in the
# `fuzz` preset (clang, -DTSLAM_BUILD_FUZZERS=ON; every module compiled with
# -fsanitize=fuzzer-no-link,address,undefined); `make fuzz FUZZ_S=N` builds
# them, writes the seed corpora (tslam_fuzz_seeds) and runs each for N s
# (run_fuzzers.sh). Findings become inputs of tests/hostile/.
if(NOT TSLAM_BUILD_FUZZERS)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "TSLAM_BUILD_FUZZERS needs clang (libFuzzer): use `cmake --preset fuzz`")
endif()

add_custom_target(tslam_fuzzers)

# tslam_add_fuzzer(<name> SOURCE <file> [DEFINE <macro=value>] DEPENDS ...)
function(tslam_add_fuzzer name)
  cmake_parse_arguments(ARG "" "SOURCE;DEFINE" "DEPENDS;INCLUDES" ${ARGN})
  add_executable(${name} ${ARG_SOURCE})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARG_DEPENDS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${ARG_INCLUDES})
  if(ARG_DEFINE)
    target_compile_definitions(${name} PRIVATE ${ARG_DEFINE})
  endif()
  tslam_set_warnings(${name})
  add_dependencies(tslam_fuzzers ${name})
endfunction()

# The cloud readers' entry points on bytes live in registration/src.
foreach(format ply pcd kitti)
  string(SUBSTRING ${format} 0 1 first)
  string(TOUPPER ${first} first)
  string(SUBSTRING ${format} 1 -1 rest)
  tslam_add_fuzzer(fuzz_${format} SOURCE fuzz_clouds.cpp
    DEFINE "TSLAM_FUZZ_FORMAT=tslam::registration::detail::read${first}${rest}"
    INCLUDES ${PROJECT_SOURCE_DIR}/registration/src DEPENDS tslam::registration)
endforeach()

# The LZF codec of PCD binary_compressed, alone (also reached through fuzz_pcd).
tslam_add_fuzzer(fuzz_lzf SOURCE fuzz_lzf.cpp INCLUDES ${PROJECT_SOURCE_DIR}/registration/src
  DEPENDS tslam::registration)

# Each text format links only the library that reads it (not tslam::app).
set(text_formats g2o tum relations carmen config site)
set(text_format_libs tslam::graph tslam::evaluation tslam::evaluation tslam::hal tslam::config tslam::config)
foreach(format IN LISTS text_formats)
  list(FIND text_formats ${format} index)
  list(GET text_format_libs ${index} lib)
  math(EXPR index "${index} + 1")
  tslam_add_fuzzer(fuzz_${format} SOURCE fuzz_text_formats.cpp DEFINE TSLAM_FUZZ_TEXT_FORMAT=${index} DEPENDS ${lib})
endforeach()

tslam_add_fuzzer(fuzz_mcap_reader SOURCE fuzz_mcap_reader.cpp DEPENDS tslam::hal)
tslam_add_fuzzer(fuzz_mcap_recover SOURCE fuzz_mcap_recover.cpp DEPENDS tslam::hal)
tslam_add_fuzzer(fuzz_message_codec SOURCE fuzz_message_codec.cpp DEPENDS tslam::hal)
tslam_add_fuzzer(fuzz_ros2_cdr SOURCE fuzz_ros2_cdr.cpp DEPENDS tslam::hal)
tslam_add_fuzzer(fuzz_bag_source SOURCE fuzz_bag_source.cpp DEPENDS tslam::hal)
set(devices vlp16 slcan xsens)
foreach(device IN LISTS devices)
  list(FIND devices ${device} index)
  math(EXPR index "${index} + 1")
  tslam_add_fuzzer(fuzz_${device} SOURCE fuzz_devices.cpp DEFINE TSLAM_FUZZ_DEVICE=${index} DEPENDS tslam::hal)
endforeach()

# The seed writer is a plain program (no -fsanitize=fuzzer main).
add_executable(tslam_fuzz_seeds make_seeds.cpp)
target_link_libraries(tslam_fuzz_seeds PRIVATE tslam::config tslam::evaluation tslam::registration BZip2::BZip2)
tslam_set_warnings(tslam_fuzz_seeds)
add_dependencies(tslam_fuzzers tslam_fuzz_seeds)
