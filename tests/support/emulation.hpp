#pragma once

namespace tslam::test {

// True in the cross build, whose test executables run under qemu-aarch64
// (CMAKE_CROSSCOMPILING_EMULATOR), many times slower than the real machine:
// a test that feeds a transport at the sensor's real rate cannot keep up
// there and skips (it runs in the native build).
bool underEmulator();

}  // namespace tslam::test
