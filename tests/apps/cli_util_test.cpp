// The command line's shared helpers (apps/cli_util.hpp): the numeric-flag validators.
#include <gtest/gtest.h>

#include <string>

#include "apps/cli_util.hpp"

namespace nullspace::apps {
namespace {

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

}  // namespace
}  // namespace nullspace::apps
