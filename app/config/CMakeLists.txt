# The profiles (profiles/*.yaml) are built into the binary: a generated
# source holds each file's text.
file(GLOB profile_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/profiles/*.yaml)
list(SORT profile_files)
# An edited profile re-runs the configure step (file(READ) alone would not).
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${profile_files})
set(TSLAM_PROFILE_ENTRIES "")
foreach(file ${profile_files})
  get_filename_component(name ${file} NAME_WE)
  file(READ ${file} text)
  string(APPEND TSLAM_PROFILE_ENTRIES "      {\"${name}\", R\"tslam_yaml(${text})tslam_yaml\"},\n")
endforeach()
configure_file(src/profile_texts.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/profile_texts.cpp @ONLY)

tslam_add_module(config
  SOURCES
    src/config.cpp
    src/config_backends.cpp
    src/config_estimation.cpp
    src/config_graph.cpp
    src/config_log.cpp
    src/config_pipeline.cpp
    src/config_registration.cpp
    src/config_service.cpp
    src/config_sim.cpp
    src/config_yaml.cpp
    src/profiles.cpp
    src/site.cpp
    ${CMAKE_CURRENT_BINARY_DIR}/generated/profile_texts.cpp
  DEPENDS tslam::pipeline tslam::hal
  PRIVATE_DEPENDS yaml-cpp)
target_include_directories(tslam_config PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
