// The subcommands of the nullspace command line. Each registers its options on the CLI11
// app and returns the function that runs it (its exit status).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace nullspace::apps {

using Command = std::function<int()>;

/// Exit statuses shared by every command.
constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;
constexpr int kExitNotAchieved = 3;

Command add_inspect_command(CLI::App& app);
Command add_check_command(CLI::App& app);
Command add_plan_command(CLI::App& app);
Command add_map_command(CLI::App& app);
Command add_run_command(CLI::App& app);
Command add_compare_command(CLI::App& app);
Command add_study_command(CLI::App& app);
Command add_view_command(CLI::App& app);

}  // namespace nullspace::apps
