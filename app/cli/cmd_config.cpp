// tunnelslam config: print the default configuration, or check a file.
#include <iostream>

#include "commands.hpp"
#include "tslam/app/config.hpp"

namespace tslam::app::cli {

void addConfigCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("config", "print the default configuration or validate a configuration file");
  auto print_defaults = std::make_shared<bool>(false);
  auto check = std::make_shared<std::string>();
  auto profile = std::make_shared<std::string>();
  cmd->add_flag("--print-defaults", *print_defaults, "print the full default YAML file, every option documented");
  std::string profiles;
  for (const auto& name : profileNames()) profiles += (profiles.empty() ? "" : ", ") + name;
  cmd->add_option("--profile", *profile,
                  "with --print-defaults: the defaults under a profile (app/config/profiles/: " + profiles + ")")
      ->type_name("NAME");
  cmd->add_option("--check", *check, "validate FILE: report every unknown key, wrong type and out-of-range value")
      ->type_name("FILE");
  cmd->callback([=] {
    if (!*print_defaults && check->empty())
      throw CommandFailure("config: give --print-defaults or --check FILE (see --help)", kUsage);
    if (!profile->empty() && !*print_defaults) throw CommandFailure("config: --profile needs --print-defaults", kUsage);
    if (*print_defaults) {
      try {
        std::cout << defaultConfigYaml(*profile);
      } catch (const ConfigError& e) {
        throw CommandFailure(std::string("config: ") + e.what(), kUsage);
      }
    }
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
