#pragma once

// Absolute time for plans other tools consume: an instant on TAI, labelled in UTC, TAI or TT
// (CCSDS TIME_SYSTEM names), parsed from and formatted to ISO 8601 calendar strings.
//
// Why TAI underneath: TAI is uniform (SI seconds, no leap seconds), so "t seconds after the
// epoch" of a plan is an addition on TAI; UTC is only a labelling of TAI that needs the
// leap-second table, and TT = TAI + 32.184 s exactly (IAU 1991 / IERS Conventions 2010, §1.2).
// Whole seconds are kept as an integer and the fraction as a double in [0, 1): the fraction then
// keeps ~1e-16 s over any span, where one double of seconds since 2000 would keep ~1e-7 s.
//
// The leap-second table (time_scales.cpp) runs from 1972-01-01 (TAI − UTC = 10 s) to
// 2017-01-01 (37 s), current as of IERS Bulletin C 70 (July 2025: no leap second at the end of
// December 2025). For UTC after the table, 37 s is kept: a leap second announced later would put
// UTC labels after it off by one second each (see leap_second_table_stamp()). UTC before
// 1972-01-01 (rubber seconds) is refused.

#include <cstdint>
#include <string>
#include <string_view>

#include "apsis/error.hpp"

namespace apsis {

enum class TimeSystem {
  kUtc,
  kTai,
  kTt,
};
// "UTC", "TAI", "TT": the CCSDS TIME_SYSTEM keywords.
const char* to_string(TimeSystem system);
// Accepts exactly "UTC", "TAI" or "TT" (upper case, as CCSDS writes them). `field` names the
// request field in the error.
Expected<TimeSystem> parse_time_system(std::string_view text,
                                       const std::string& field = "time_system");

// TT − TAI, exact by definition.
inline constexpr double kTtMinusTaiS = 32.184;

// An instant: SI seconds on TAI since 2000-01-01T00:00:00 TAI, split into whole seconds and a
// fraction in [0, 1).
struct Epoch {
  std::int64_t tai_whole_s = 0;
  double tai_fraction_s = 0.0;
};

// The instant `seconds` SI seconds after `epoch` (negative: before).
Epoch add_seconds(const Epoch& epoch, double seconds);
// to − from, in SI seconds.
double seconds_between(const Epoch& from, const Epoch& to);
bool operator==(const Epoch& a, const Epoch& b);

// A calendar label of an instant in one time system. `second` is 60 only during a positive
// leap second of UTC.
struct CalendarTime {
  int year = 2000;
  int month = 1;
  int day = 1;
  int hour = 0;
  int minute = 0;
  int second = 0;
  double fraction_s = 0.0;  // [0, 1)
};

// The instant labelled `label` in `system`. Fails (kInvalidArgument on `field`) for a label that
// does not exist: a month/day/hour/minute/second out of range, 23:59:60 on a day without a leap
// second, or UTC before 1972-01-01.
Expected<Epoch> to_epoch(const CalendarTime& label, TimeSystem system,
                         const std::string& field = "epoch");
// The label of `epoch` in `system`, the fraction rounded to `fraction_digits` (0-9) decimals
// (carrying into the seconds, minutes, ... as needed, through a leap second when there is one).
CalendarTime to_calendar(const Epoch& epoch, TimeSystem system, int fraction_digits = 6);

// ISO 8601 / CCSDS ASCII time code A: "YYYY-MM-DDThh:mm:ss" with an optional fraction of any
// length and an optional trailing "Z". The "Z" (UTC) is accepted only when `system` is kUtc;
// anything else (day-of-year form, time-zone offsets, missing fields, spaces) is refused with
// the reason, on `field`.
Expected<Epoch> parse_iso8601(std::string_view text, TimeSystem system,
                              const std::string& field = "epoch");
// "YYYY-MM-DDThh:mm:ss.fff" (CCSDS style, no "Z"), `fraction_digits` decimals (0: none).
std::string format_iso8601(const Epoch& epoch, TimeSystem system, int fraction_digits = 3);

// TAI − UTC at the instant (10 s from 1972-01-01 to 37 s from 2017-01-01; 37 s after the table;
// during a leap second, the value before it).
double tai_minus_utc_s(const Epoch& epoch);
// The stamp of the shipped leap-second table, e.g. for COMMENT lines of an export.
const char* leap_second_table_stamp();

// J2000.0: 2000-01-01T12:00:00 TT.
Epoch j2000_epoch();
// Days (of 86400 SI seconds) on TT since J2000.0, the argument of the usual solar ephemeris.
double days_since_j2000_tt(const Epoch& epoch);

}  // namespace apsis
