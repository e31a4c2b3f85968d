// nullspace: plan, simulate and compare collision avoidance for redundant manipulators.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "apps/cli_util.hpp"
#include "apps/commands.hpp"
#include "nullspace/models/error.hpp"

#ifndef NULLSPACE_VERSION
#error "NULLSPACE_VERSION must be defined (apps/CMakeLists.txt: the version of CMake's project())"
#endif

namespace {

bool is_number(const std::string& s) {
  char* end = nullptr;
  std::strtod(s.c_str(), &end);
  return !s.empty() && *end == '\0';
}

// The first argument after the command that looks like an option the command does not have:
// "error: CMD: unknown option '--x' (did you mean --y?)", or "" if there is none.
std::string unknown_option_message(CLI::App& app, int argc, char** argv) {
  CLI::App* sub = nullptr;
  int first = 1;
  for (int i = 1; i < argc && sub == nullptr; ++i) {
    for (CLI::App* s : app.get_subcommands({})) {
      if (s->get_name() == argv[i]) {
        sub = s;
        first = i + 1;
      }
    }
  }
  CLI::App& owner = sub != nullptr ? *sub : app;
  for (int i = first; i < argc; ++i) {
    std::string word = argv[i];
    if (word == "--") break;
    if (word.size() < 2 || word[0] != '-' || is_number(word)) continue;
    word = word.substr(0, word.find('='));
    if (owner.get_option_no_throw(word) != nullptr || app.get_option_no_throw(word) != nullptr) continue;
    std::vector<std::string> names;
    for (CLI::App* a : {&owner, &app}) {
      for (const CLI::Option* o : a->get_options()) {
        for (const auto& l : o->get_lnames()) names.push_back("--" + l);
        for (const auto& s : o->get_snames()) names.push_back("-" + s);
      }
    }
    const std::string near = nullspace::apps::nearest_name(word, names);
    const std::string command = sub != nullptr ? sub->get_name() + ": " : std::string();
    return fmt::format("error: {}unknown option '{}' ({})", command, word,
                       near.empty() ? fmt::format("see nullspace {}--help",
                                                  sub != nullptr ? sub->get_name() + " " : std::string())
                                    : fmt::format("did you mean {}?", near));
  }
  return {};
}

}  // namespace

int main(int argc, char** argv) {
  using namespace nullspace::apps;
  CLI::App app{"nullspace: redundancy resolution, planning and reactive obstacle avoidance for robot arms"};
  app.set_version_flag("--version", std::string("nullspace ") + NULLSPACE_VERSION,
                       "Print the version and exit");
  app.require_subcommand(1);
  // Options of every command: given after the command's name, they fall through to here.
  app.fallthrough();
  std::vector<std::string> package_path;
  app.add_option("--package-path", package_path,
                 "a folder where package:// mesh URIs are looked up (holding packages, or a package itself); "
                 "repeatable; looked at before ROS_PACKAGE_PATH")
      ->type_name("DIR")
      ->take_all();
  std::vector<std::pair<CLI::App*, Command>> commands;
  auto add = [&](Command (*adder)(CLI::App&)) {
    const std::size_t before = app.get_subcommands({}).size();
    Command cmd = adder(app);
    commands.emplace_back(app.get_subcommands({})[before], std::move(cmd));
  };
  add(&add_inspect_command);
  add(&add_check_command);
  add(&add_map_command);
  add(&add_plan_command);
  add(&add_run_command);
  add(&add_compare_command);
  add(&add_study_command);
  add(&add_view_command);
  std::string names;
  bool known = false;
  for (const auto& c : commands) {
    names += (names.empty() ? "" : ", ") + c.first->get_name();
    known = known || (argc >= 2 && c.first->get_name() == argv[1]);
  }
  if (argc < 2) {
    std::cout << app.help();
    std::fprintf(stderr, "error: no command given (expected one of: %s)\n", names.c_str());
    return kExitBadInput;
  }
  if (argv[1][0] != '-' && !known) {
    std::fprintf(stderr, "error: unknown command '%s' (expected one of: %s)\n", argv[1], names.c_str());
    return kExitBadInput;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    const std::string unknown = unknown_option_message(app, argc, argv);
    if (!unknown.empty()) {
      std::fprintf(stderr, "%s\n", unknown.c_str());
    } else {
      std::fprintf(stderr, "error: %s (see nullspace --help)\n", e.what());
    }
    return kExitBadInput;
  }
  if (!package_path.empty()) {
    // The model loader reads ROS_PACKAGE_PATH; these folders go first.
    std::string joined;
    for (const std::string& d : package_path) joined += (joined.empty() ? "" : ":") + d;
    if (const char* env = std::getenv("ROS_PACKAGE_PATH"); env != nullptr && *env != '\0')
      joined += std::string(":") + env;
    ::setenv("ROS_PACKAGE_PATH", joined.c_str(), 1);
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
