// Log lines: text is "message key=value ...", JSON is always valid (escaped, no NaN literals).

#include "apsis/server/logging.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace apsis::server {
namespace {

LogLine example() {
  return LogLine("request")
      .add("method", "PlanTransfer")
      .add("peer", "ipv4:127.0.0.1:5000")
      .add("thrust_to_mass_n_per_kg", 0.5)
      .add("level_count", 8)
      .add("status_message", "bad \"x\"\nnext");
}

TEST(LogLine, TextIsMessageThenKeyValuePairsWithAwkwardValuesQuoted) {
  EXPECT_EQ(example().render(LogFormat::kText),
            "request method=PlanTransfer peer=ipv4:127.0.0.1:5000 thrust_to_mass_n_per_kg=0.5 "
            "level_count=8 status_message=\"bad \\\"x\\\"\\nnext\"");
}

TEST(LogLine, JsonMembersAreEscapedAndTyped) {
  EXPECT_EQ(example().render(LogFormat::kJson),
            R"("msg":"request","method":"PlanTransfer","peer":"ipv4:127.0.0.1:5000",)"
            R"("thrust_to_mass_n_per_kg":0.5,"level_count":8,"status_message":"bad \"x\"\nnext")");
}

TEST(LogLine, NonFiniteNumbersBecomeJsonStrings) {
  const LogLine line = LogLine("m")
                           .add("x", std::numeric_limits<double>::quiet_NaN())
                           .add("y", -std::numeric_limits<double>::infinity());
  EXPECT_EQ(line.render(LogFormat::kJson), R"("msg":"m","x":"nan","y":"-inf")");
}

TEST(JsonEscape, EscapesControlCharacters) {
  EXPECT_EQ(json_escape(std::string("a\x01") + "\tb\\"), "a\\u0001\\tb\\\\");
}

}  // namespace
}  // namespace apsis::server
