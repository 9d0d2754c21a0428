// tunnelslam version (also --version): what was built and with what.
#include <iostream>

#include "build_info.hpp"
#include "commands.hpp"

namespace tslam::app::cli {

std::string versionText() {
  auto yesNo = [](bool b) { return b ? "yes" : "no"; };
  std::string s = std::string("tunnelslam ") + build::kVersion + "\n";
  s += std::string("build type: ") + build::kBuildType + "\n";
  s += std::string("compiler: ") + build::kCompiler + "\n";
  s += std::string("target: ") + build::kTargetArch + "\n";
  s += "optional hardware backends compiled in:\n";
  s += std::string("  libusb (USB presence of backends.usb devices): ") + yesNo(build::kHaveLibusb) + "\n";
  s += std::string("  libgpiod (GPIO lines): ") + yesNo(build::kHaveLibgpiod) + "\n";
  s += "  RealSense D4xx camera: yes, over the kernel's UVC driver (V4L2), without librealsense2;\n"
       "    intrinsics and depth scale from the configuration (the camera's calibration table is not read)\n";
  return s;
}

void addVersionCommand(CLI::App& app) {
  app.add_subcommand("version", "print version, build and compiled-in backends")->callback([] {
    std::cout << versionText();
  });
}

}  // namespace tslam::app::cli
