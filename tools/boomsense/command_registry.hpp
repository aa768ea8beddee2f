// Subcommands of `boomsense` register themselves here at static-init time.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

namespace boomsense::tool {

// Adds a subcommand to `app`; the subcommand's callback does the work and
// throws std::runtime_error (one line, naming what and where) on bad input.
using CommandAdder = std::function<void(CLI::App& app)>;

struct CommandRegistration {
  CommandRegistration(std::string name, CommandAdder adder);
};

void add_registered_commands(CLI::App& app);

// A parent subcommand shared by several files (`calib imu`, `calib pose`,
// ...): the first caller creates it, later ones get the same one.
CLI::App* subcommand_group(CLI::App& app, const std::string& name, const std::string& description);

}  // namespace boomsense::tool

#define BOOMSENSE_CONCAT_INNER(a, b) a##b
#define BOOMSENSE_CONCAT(a, b) BOOMSENSE_CONCAT_INNER(a, b)
// Usage in a cmd_*.cpp: BOOMSENSE_REGISTER_COMMAND("sim", add_sim_command);
// __COUNTER__, not __LINE__: two files compiled as one unit (the CI presets'
// unity build) may register on the same line.
#define BOOMSENSE_REGISTER_COMMAND(name, adder) \
  static const ::boomsense::tool::CommandRegistration BOOMSENSE_CONCAT(boomsense_command_, __COUNTER__)(name, adder)
