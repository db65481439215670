// Epochs and time scales: ISO 8601 in and out, UTC/TAI/TT against published offsets, the
// 2016-12-31 leap second, J2000 and the strings that must be refused.
#include "apsis/time_scales.hpp"

#include <gtest/gtest.h>

#include <string>

namespace apsis {
namespace {

Epoch parse_ok(const std::string& text, TimeSystem system) {
  auto epoch = parse_iso8601(text, system);
  EXPECT_TRUE(epoch.ok()) << text << ": " << (epoch.ok() ? "" : epoch.error().message);
  return epoch.ok() ? epoch.value() : Epoch{};
}

TEST(TimeScales, TimeSystemNamesRoundTripAndUnknownNamesAreRefusedNamingTheField) {
  for (TimeSystem s : {TimeSystem::kUtc, TimeSystem::kTai, TimeSystem::kTt}) {
    const auto parsed = parse_time_system(to_string(s));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(parsed.value(), s);
  }
  for (const char* bad : {"GPS", "utc", "", "TDB", "UTC "}) {
    const auto parsed = parse_time_system(bad, "transfer.time_system");
    ASSERT_FALSE(parsed.ok()) << bad;
    EXPECT_EQ(parsed.error().code, ErrorCode::kInvalidArgument);
    EXPECT_EQ(parsed.error().violations.at(0).field, "transfer.time_system");
  }
}

TEST(TimeScales, Iso8601RoundTripsWithAndWithoutZAndFractions) {
  struct Case {
    const char* text;
    TimeSystem system;
    int digits;
    const char* formatted;
  };
  const Case cases[] = {
      {"2017-06-08T00:00:00Z", TimeSystem::kUtc, 3, "2017-06-08T00:00:00.000"},
      {"2017-06-08T00:00:00", TimeSystem::kUtc, 3, "2017-06-08T00:00:00.000"},
      {"2017-06-08T00:00:00.125", TimeSystem::kUtc, 3, "2017-06-08T00:00:00.125"},
      {"2017-06-08T00:00:00.125Z", TimeSystem::kUtc, 6, "2017-06-08T00:00:00.125000"},
      {"2017-06-08T23:59:59.9999996", TimeSystem::kUtc, 6, "2017-06-09T00:00:00.000000"},
      {"2024-02-29T12:34:56.789012", TimeSystem::kTai, 6, "2024-02-29T12:34:56.789012"},
      {"1999-12-31T23:59:59.5", TimeSystem::kTt, 1, "1999-12-31T23:59:59.5"},
      {"2016-12-31T23:59:60.5Z", TimeSystem::kUtc, 3, "2016-12-31T23:59:60.500"},
      {"2016-12-31T23:59:60.9996", TimeSystem::kUtc, 3, "2017-01-01T00:00:00.000"},
      {"1972-01-01T00:00:00", TimeSystem::kUtc, 0, "1972-01-01T00:00:00"},
  };
  for (const Case& c : cases) {
    const Epoch e = parse_ok(c.text, c.system);
    EXPECT_EQ(format_iso8601(e, c.system, c.digits), c.formatted) << c.text;
    // Formatted then parsed again: the same instant to the printed resolution.
    const Epoch again = parse_ok(format_iso8601(e, c.system, 9), c.system);
    EXPECT_NEAR(seconds_between(e, again), 0.0, 1e-9) << c.text;
  }
}

TEST(TimeScales, TtMinusTaiIsExactly32Point184Seconds) {
  for (const char* label : {"1977-01-01T00:00:00", "2000-01-01T12:00:00", "2017-06-08T00:00:00",
                            "2040-07-01T06:30:15.25"}) {
    const Epoch tai = parse_ok(label, TimeSystem::kTai);
    const Epoch tt = parse_ok(label, TimeSystem::kTt);
    // The same label on TT is an instant 32.184 s earlier.
    EXPECT_NEAR(seconds_between(tt, tai), kTtMinusTaiS, 1e-12) << label;
  }
  const Epoch e = parse_ok("2017-06-08T00:00:00", TimeSystem::kTai);
  EXPECT_EQ(format_iso8601(e, TimeSystem::kTt, 3), "2017-06-08T00:00:32.184");
}

TEST(TimeScales, TaiMinusUtcSteps36To37AcrossTheLeapSecondOf2016) {
  const Epoch before = parse_ok("2016-12-31T23:59:59Z", TimeSystem::kUtc);
  const Epoch leap = parse_ok("2016-12-31T23:59:60Z", TimeSystem::kUtc);
  const Epoch after = parse_ok("2017-01-01T00:00:00Z", TimeSystem::kUtc);
  EXPECT_EQ(tai_minus_utc_s(before), 36.0);
  EXPECT_EQ(tai_minus_utc_s(leap), 36.0);
  EXPECT_EQ(tai_minus_utc_s(after), 37.0);
  // 23:59:59 to 00:00:00 UTC is two SI seconds: 23:59:60 lies between.
  EXPECT_EQ(seconds_between(before, after), 2.0);
  EXPECT_EQ(seconds_between(before, leap), 1.0);
  EXPECT_EQ(format_iso8601(leap, TimeSystem::kTai, 0), "2017-01-01T00:00:36");
  EXPECT_EQ(format_iso8601(after, TimeSystem::kTai, 0), "2017-01-01T00:00:37");
  // Stepping one second at a time through the leap second labels it 23:59:60.
  EXPECT_EQ(format_iso8601(add_seconds(before, 1.0), TimeSystem::kUtc, 3),
            "2016-12-31T23:59:60.000");
  EXPECT_EQ(format_iso8601(add_seconds(before, 1.75), TimeSystem::kUtc, 3),
            "2016-12-31T23:59:60.750");
  EXPECT_EQ(format_iso8601(add_seconds(before, 2.0), TimeSystem::kUtc, 3),
            "2017-01-01T00:00:00.000");
  // Other table points: the first (10 s), the 1972-06-30 leap second, and the 37 s kept after
  // the table's last entry.
  EXPECT_EQ(tai_minus_utc_s(parse_ok("1972-01-01T00:00:00Z", TimeSystem::kUtc)), 10.0);
  EXPECT_EQ(tai_minus_utc_s(parse_ok("1972-07-01T00:00:00Z", TimeSystem::kUtc)), 11.0);
  EXPECT_TRUE(parse_iso8601("1972-06-30T23:59:60", TimeSystem::kUtc).ok());
  EXPECT_EQ(tai_minus_utc_s(parse_ok("2012-07-01T00:00:00Z", TimeSystem::kUtc)), 35.0);
  EXPECT_EQ(tai_minus_utc_s(parse_ok("2035-03-01T00:00:00Z", TimeSystem::kUtc)), 37.0);
  EXPECT_NE(std::string(leap_second_table_stamp()).find("Bulletin C 70"), std::string::npos);
}

TEST(TimeScales, J2000IsNoonTtAnd11h58m55s816Utc) {
  const Epoch j2000 = j2000_epoch();
  EXPECT_EQ(format_iso8601(j2000, TimeSystem::kTt, 3), "2000-01-01T12:00:00.000");
  EXPECT_EQ(format_iso8601(j2000, TimeSystem::kTai, 3), "2000-01-01T11:59:27.816");
  EXPECT_EQ(format_iso8601(j2000, TimeSystem::kUtc, 3), "2000-01-01T11:58:55.816");
  const Epoch from_utc = parse_ok("2000-01-01T11:58:55.816Z", TimeSystem::kUtc);
  EXPECT_NEAR(days_since_j2000_tt(from_utc), 0.0, 1e-15);
  EXPECT_NEAR(seconds_between(j2000, from_utc), 0.0, 1e-12);
  // 2017-06-08T00:00:00 UTC is TT 00:01:09.184 (TAI−UTC 37 s + 32.184 s): 6367.5 days and
  // 69.184 s after noon TT of 2000-01-01.
  const Epoch e = parse_ok("2017-06-08T00:00:00Z", TimeSystem::kUtc);
  EXPECT_EQ(format_iso8601(e, TimeSystem::kTt, 3), "2017-06-08T00:01:09.184");
  EXPECT_NEAR(days_since_j2000_tt(e), 6367.5 + 69.184 / 86400.0, 1e-12);
}

TEST(TimeScales, AddingSecondsKeepsTheFractionAcrossLargeSpans) {
  const Epoch e = parse_ok("2017-06-08T00:00:00.125", TimeSystem::kTai);
  const Epoch later = add_seconds(e, 81.0 * 86400.0 + 0.25);
  EXPECT_EQ(format_iso8601(later, TimeSystem::kTai, 9), "2017-08-28T00:00:00.375000000");
  EXPECT_EQ(seconds_between(e, later), 81.0 * 86400.0 + 0.25);
  const Epoch earlier = add_seconds(e, -0.5);
  EXPECT_EQ(format_iso8601(earlier, TimeSystem::kTai, 3), "2017-06-07T23:59:59.625");
}

TEST(TimeScales, BadStringsAreRefusedWithTheReasonAndTheField) {
  struct Case {
    const char* text;
    TimeSystem system;
    const char* reason;  // a fragment of the description
  };
  const Case cases[] = {
      {"", TimeSystem::kUtc, "too short"},
      {"2017-06-08", TimeSystem::kUtc, "too short"},
      {"2017-06-08 00:00:00", TimeSystem::kUtc, "expected 'T'"},
      {"2017/06/08T00:00:00", TimeSystem::kUtc, "expected '-'"},
      {"2017-159T00:00:00.000", TimeSystem::kUtc, "expected '-' at position 8"},
      {"2017-06-08T00:00:00+02:00", TimeSystem::kUtc, "time-zone"},
      {"2017-06-08T00:00:00.", TimeSystem::kUtc, "followed by digits"},
      {"2017-06-08T00:00:00Z", TimeSystem::kTai, "trailing 'Z'"},
      {"2017-06-08T00:00:00ZZ", TimeSystem::kUtc, "unexpected"},
      {"2017-13-08T00:00:00", TimeSystem::kUtc, "month"},
      {"2017-02-29T00:00:00", TimeSystem::kUtc, "day"},
      {"2017-06-08T24:00:00", TimeSystem::kUtc, "hour"},
      {"2017-06-08T00:60:00", TimeSystem::kUtc, "minute"},
      {"2017-06-08T23:59:60", TimeSystem::kUtc, "leap-second day"},
      {"2016-12-31T23:59:60", TimeSystem::kTai, "no leap seconds"},
      {"2016-12-31T23:58:60", TimeSystem::kUtc, "leap-second day"},
      {"2016-12-31T23:59:61", TimeSystem::kUtc, "second"},
      {"1971-12-31T23:59:59", TimeSystem::kUtc, "before 1972"},
      {" 2017-06-08T00:00:00", TimeSystem::kUtc, "digit"},
  };
  for (const Case& c : cases) {
    const auto parsed = parse_iso8601(c.text, c.system, "transfer.epoch");
    ASSERT_FALSE(parsed.ok()) << c.text;
    EXPECT_EQ(parsed.error().code, ErrorCode::kInvalidArgument);
    ASSERT_EQ(parsed.error().violations.size(), 1u);
    EXPECT_EQ(parsed.error().violations[0].field, "transfer.epoch");
    EXPECT_NE(parsed.error().message.find(c.reason), std::string::npos)
        << c.text << " -> " << parsed.error().message;
  }
  // TAI and TT have no rubber-second era: 1960 is a valid TAI label.
  EXPECT_TRUE(parse_iso8601("1960-01-01T00:00:00", TimeSystem::kTai).ok());
}

}  // namespace
}  // namespace apsis
