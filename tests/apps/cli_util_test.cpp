// The command line's shared helpers (apps/cli_util.hpp): the numeric-flag validators, the
// nearest option name for a typo, and the output checks that run before any work.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "apps/cli_util.hpp"
#include "nullspace/models/error.hpp"
#include "temp_dir.hpp"

namespace nullspace::apps {
namespace {

namespace fs = std::filesystem;

std::string check(const CLI::Validator& v, std::string text) {
  return v(text);
}

TEST(CliUtil, PositiveNumberRefusesZeroNegativeAndNonFinite) {
  const CLI::Validator v = positive_number("seconds");
  for (const char* ok : {"2", "0.5", "1e-3"}) EXPECT_EQ(check(v, ok), "") << ok;
  for (const char* bad : {"0", "-1", "nan", "inf", "-inf", "abc", "", "1s"}) {
    const std::string message = check(v, bad);
    EXPECT_NE(message, "") << bad;
    EXPECT_NE(message.find(std::string("'") + bad + "'"), std::string::npos) << message;
    EXPECT_LT(message.size(), 100u) << message;
  }
}

TEST(CliUtil, WholeNumbersAndSeeds) {
  const CLI::Validator jobs = whole_number(1, 256);
  for (const char* ok : {"1", "2", "256"}) EXPECT_EQ(check(jobs, ok), "") << ok;
  for (const char* bad : {"0", "-1", "257", "1.5", "2x", "", "-"}) EXPECT_NE(check(jobs, bad), "") << bad;
  const CLI::Validator seed = seed_number();
  for (const char* ok : {"0", "7", "4294967295"}) EXPECT_EQ(check(seed, ok), "") << ok;
  for (const char* bad : {"-1", "4294967296", "99999999999999999999", "3.0"})
    EXPECT_NE(check(seed, bad), "") << bad;
}

TEST(CliUtil, NearestNameSuggestsOnlyLikelyTypos) {
  const std::vector<std::string> names = {"--strategy",  "--path", "--planner",
                                          "--plan-time", "-o",     "--output"};
  EXPECT_EQ(nearest_name("--stratgey", names), "--strategy");  // a transposition
  EXPECT_EQ(nearest_name("--planer", names), "--planner");
  EXPECT_EQ(nearest_name("--plan-tme", names), "--plan-time");
  EXPECT_EQ(nearest_name("--zzzzzz", names), "");
  EXPECT_EQ(nearest_name("--x", names), "");
  EXPECT_EQ(nearest_name("--o", names), "-o");  // the dashes aside
}

TEST(CliUtil, OutputFolderIsCreatedProbedAndRemovedWhenLeftEmpty) {
  test::TempDir dir;
  {
    const OutputFolder out(dir.file("a/b/c"), "-o");
    EXPECT_TRUE(fs::is_directory(dir.file("a/b/c")));
    EXPECT_TRUE(fs::is_empty(dir.file("a/b/c")));  // the probe is gone
  }
  EXPECT_FALSE(fs::exists(dir.file("a"))) << "the folders it created go again when nothing was written";
  {
    const OutputFolder out(dir.file("a/b/c"), "-o");
    dir.write("a/b/c/metrics.json", "{}\n");
  }
  EXPECT_TRUE(fs::exists(dir.file("a/b/c/metrics.json"))) << "written output stays";
  {
    fs::create_directories(dir.file("kept"));
    const OutputFolder out(dir.file("kept"), "-o");
  }
  EXPECT_TRUE(fs::is_directory(dir.file("kept"))) << "a folder that existed before stays";
  const std::string file = dir.write("regular", "x\n");
  EXPECT_THROW(OutputFolder(file + "/sub", "-o"), InputError);
  EXPECT_THROW(OutputFolder(file, "-o"), InputError);
}

TEST(CliUtil, OutputFileNeedsAFolderAndLeavesNoProbe) {
  test::TempDir dir;
  EXPECT_NO_THROW(check_output_file(dir.file("p.json"), "-o"));
  EXPECT_TRUE(fs::is_empty(dir.path()));
  EXPECT_THROW(check_output_file(dir.file("missing/p.json"), "-o"), InputError);
  EXPECT_THROW(check_output_file(dir.path(), "-o"), InputError);
  const std::string file = dir.write("regular", "x\n");
  EXPECT_THROW(check_output_file(file + "/p.json", "-o"), InputError);
  EXPECT_FALSE(fs::exists(dir.file("missing")));
}

}  // namespace
}  // namespace nullspace::apps
