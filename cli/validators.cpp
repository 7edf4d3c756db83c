#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "cli/commands.hpp"
#include "core/data_files.hpp"
#include "core/dds/participant.hpp"
#include "core/paths.hpp"

namespace ddsrl::cli {

CLI::Validator config_file() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        value = core::resolve_config(value);
        std::error_code ec;
        if (std::filesystem::is_regular_file(value, ec)) return "";
        return "no such config file or preset: " + value;
      },
      "CONFIG", "config file or preset");
}

CLI::Validator finite_number() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        char* end = nullptr;
        const double x = std::strtod(value.c_str(), &end);
        return end != value.c_str() && *end == '\0' && std::isfinite(x) ? "" : "not a finite number: " + value;
      },
      "FINITE");
}

CLI::Validator run_name(bool empty_means_all) {
  return CLI::Validator(
      [empty_means_all](std::string& value) {
        return empty_means_all && value.empty() ? std::string() : core::dds::run_name_problem(value);
      },
      "RUN");
}

CLI::Validator checkpoint_path() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        std::string why;
        if (!core::confined_path("checkpoints", value, why).empty()) return "";
        return why + " (it is relative to RUN/checkpoints)";
      },
      "PATH");
}

}  // namespace ddsrl::cli
