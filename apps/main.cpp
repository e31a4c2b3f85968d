// nullspace: plan, simulate and compare collision avoidance for redundant manipulators.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <new>
#include <vector>

#include "apps/commands.hpp"
#include "nullspace/models/error.hpp"

int main(int argc, char** argv) {
  using namespace nullspace::apps;
  CLI::App app{"nullspace: redundancy resolution, planning and reactive obstacle avoidance for robot arms"};
  app.require_subcommand(1);
  std::vector<std::pair<CLI::App*, Command>> commands;
  auto add = [&](Command (*adder)(CLI::App&)) {
    const std::size_t before = app.get_subcommands({}).size();
    Command cmd = adder(app);
    commands.emplace_back(app.get_subcommands({})[before], std::move(cmd));
  };
  add(&add_inspect_command);
  add(&add_check_command);
  add(&add_plan_command);
  add(&add_map_command);
  add(&add_run_command);
  add(&add_compare_command);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "error: %s (see nullspace --help)\n", e.what());
    return kExitBadInput;
  }
  try {
    for (auto& [sub, run] : commands) {
      if (sub->parsed()) return run();
    }
  } catch (const nullspace::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr,
                 "error: out of memory (expected input whose grids and plans fit in this machine's memory, "
                 "e.g. a coarser world.resolution)\n");
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: internal: %s\n", e.what());
    return 1;
  }
  return kExitBadInput;
}
