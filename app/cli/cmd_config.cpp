// tunnelslam config: print the default configuration, or check a file.
#include <iostream>

#include "commands.hpp"
#include "tslam/app/config.hpp"

namespace tslam::app::cli {

void addConfigCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("config", "print the default configuration or validate a configuration file");
  auto print_defaults = std::make_shared<bool>(false);
  auto check = std::make_shared<std::string>();
  cmd->add_flag("--print-defaults", *print_defaults, "print the full default YAML file, every option documented");
  cmd->add_option("--check", *check, "validate FILE: report every unknown key, wrong type and out-of-range value")
      ->type_name("FILE");
  cmd->callback([=] {
    if (!*print_defaults && check->empty())
      throw CommandFailure("config: give --print-defaults or --check FILE (see --help)", kUsage);
    if (*print_defaults) std::cout << defaultConfigYaml();
    if (!check->empty()) {
      try {
        loadConfig(*check);
      } catch (const ConfigError& e) {
        throw CommandFailure(std::string("invalid configuration:\n") + e.what());
      }
      std::cout << *check << ": ok\n";
    }
  });
}

}  // namespace tslam::app::cli
