// Parsing helpers shared by the commands.
#pragma once

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <string>
#include <vector>

#include "nullspace/models/robot_model.hpp"

namespace nullspace::apps {

/// "v,v,..." → a configuration of model.dof() values within the joint limits, or InputError
/// naming the option.
Eigen::VectorXd parse_configuration(const std::string& text, const RobotModel& model,
                                    const std::string& what);

/// "x,y,z,rx,ry,rz" (any non-empty subset, no repeats) → row indices 0..5 of a 6-row Jacobian.
std::vector<int> parse_axes(const std::string& text, const std::string& what);

/// "a, b, c" of every link name, for error messages.
std::string link_names(const RobotModel& model);

// Validators of numeric flags (CLI11 checks the text before converting it; a refusal is one
// line "--flag: what is wrong, got 'text'", exit status 2).

/// A finite number > 0 (rejects 0, negatives, nan and inf); `unit` names it in the message.
CLI::Validator positive_number(const std::string& unit);
/// A whole number from min to max (decimal digits, an optional leading '-').
CLI::Validator whole_number(long long min, long long max);
/// A seed: a whole number from 0 to 2^32 - 1.
CLI::Validator seed_number();

/// The closest of `candidates` to `word` by edit distance (leading dashes aside), or "" if none
/// is close enough to be a likely typo: at most a third of the word's length in edits, at least
/// 1 for words of 3 characters or more, none for shorter ones.
std::string nearest_name(const std::string& word, const std::vector<std::string>& candidates);

/// Checks before any work that `file` can be written: its folder exists and a probe file
/// FILE.partial can be created there (it is removed again). InputError naming `flag` otherwise.
void check_output_file(const std::string& file, const std::string& flag);

/// Writes `text` to FILE.partial.PID.N and renames it to `file`, so that a reader never sees half a
/// file and a failure leaves none. InputError naming `flag` when it cannot be written.
void write_file_atomically(const std::string& file, const std::string& flag, const std::string& text);

/// An output folder checked before any work: created (with its missing parents) and probed with
/// a file written and removed. InputError naming `flag` when it cannot be written. The folders
/// it created are removed again on destruction if they are still empty (bad input found later
/// leaves nothing behind).
class OutputFolder {
 public:
  OutputFolder(const std::string& dir, const std::string& flag);
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

 private:
  std::vector<std::string> created_;  // deepest first
};

}  // namespace nullspace::apps
