#include "apsis/time_scales.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <initializer_list>

namespace apsis {
namespace {

constexpr std::int64_t kSecondsPerDay = 86400;
// TT − TAI split like an Epoch: 32 whole seconds and 0.184 s.
constexpr std::int64_t kTtMinusTaiWholeS = 32;
constexpr double kTtMinusTaiFractionS = 0.184;

// TAI − UTC from the first day of the given UTC month on (IERS Bulletin C; every step since 1972
// is one positive leap second inserted at 23:59:60 of the day before).
struct LeapEntry {
  int year;
  int month;
  int tai_minus_utc_s;
};
constexpr std::array<LeapEntry, 28> kLeapTable{{
    {1972, 1, 10}, {1972, 7, 11}, {1973, 1, 12}, {1974, 1, 13}, {1975, 1, 14}, {1976, 1, 15},
    {1977, 1, 16}, {1978, 1, 17}, {1979, 1, 18}, {1980, 1, 19}, {1981, 7, 20}, {1982, 7, 21},
    {1983, 7, 22}, {1985, 7, 23}, {1988, 1, 24}, {1990, 1, 25}, {1991, 1, 26}, {1992, 7, 27},
    {1993, 7, 28}, {1994, 7, 29}, {1996, 1, 30}, {1997, 7, 31}, {1999, 1, 32}, {2006, 1, 33},
    {2009, 1, 34}, {2012, 7, 35}, {2015, 7, 36}, {2017, 1, 37},
}};

constexpr const char* kLeapTableStamp =
    "leap seconds: IERS Bulletin C 70 (July 2025), TAI-UTC = 37 s since 2017-01-01, "
    "no leap second announced through 2026-06-30; 37 s is kept after the table";

// Days since 2000-01-01 of a proleptic Gregorian date (the civil-from-days inverse below);
// eras of 400 years make it exact for any year without floating point.
std::int64_t days_from_civil(int year, int month, int day) {
  const std::int64_t y = static_cast<std::int64_t>(year) - (month <= 2 ? 1 : 0);
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const std::int64_t yoe = y - era * 400;
  const std::int64_t mp = (month + 9) % 12;  // March = 0
  const std::int64_t doy = (153 * mp + 2) / 5 + day - 1;
  const std::int64_t doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  constexpr std::int64_t kDaysTo2000 = 730425;  // 0000-03-01 to 2000-01-01
  return era * 146097 + doe - kDaysTo2000;
}

void civil_from_days(std::int64_t days_since_2000, int& year, int& month, int& day) {
  const std::int64_t z = days_since_2000 + 730425;
  const std::int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const std::int64_t doe = z - era * 146097;
  const std::int64_t yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const std::int64_t doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const std::int64_t mp = (5 * doy + 2) / 153;
  day = static_cast<int>(doy - (153 * mp + 2) / 5 + 1);
  month = static_cast<int>(mp < 10 ? mp + 3 : mp - 9);
  year = static_cast<int>(yoe + era * 400 + (month <= 2 ? 1 : 0));
}

std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  std::int64_t q = a / b;
  if ((a % b != 0) && ((a < 0) != (b < 0))) --q;
  return q;
}

bool is_leap_year(int year) { return (year % 4 == 0 && year % 100 != 0) || year % 400 == 0; }

int days_in_month(int year, int month) {
  constexpr std::array<int, 12> kDays{31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  return month == 2 && is_leap_year(year) ? 29 : kDays[static_cast<std::size_t>(month - 1)];
}

std::int64_t entry_day(const LeapEntry& e) { return days_from_civil(e.year, e.month, 1); }

// TAI − UTC on a UTC day (days since 2000-01-01) at or after the table's first entry.
int tai_minus_utc_on_day(std::int64_t day) {
  int offset = kLeapTable.front().tai_minus_utc_s;
  for (const LeapEntry& e : kLeapTable) {
    if (entry_day(e) > day) break;
    offset = e.tai_minus_utc_s;
  }
  return offset;
}

// 1 when UTC day `day` ends with a leap second (23:59:60), else 0.
int leap_seconds_ending_day(std::int64_t day) {
  for (std::size_t i = 1; i < kLeapTable.size(); ++i) {
    if (entry_day(kLeapTable[i]) == day + 1) {
      return kLeapTable[i].tai_minus_utc_s - kLeapTable[i - 1].tai_minus_utc_s;
    }
  }
  return 0;
}

Epoch normalized(std::int64_t whole, double fraction) {
  const double carry = std::floor(fraction);
  whole += static_cast<std::int64_t>(carry);
  fraction -= carry;
  if (fraction >= 1.0) {  // floor(x) == x − 1 + ulp cases
    fraction -= 1.0;
    ++whole;
  }
  return {whole, fraction};
}

// A label as day number, second of day (86400 during a leap second) and fraction.
struct DayLabel {
  std::int64_t day = 0;
  std::int64_t second_of_day = 0;
  double fraction_s = 0.0;
};

std::int64_t day_length_s(std::int64_t day, TimeSystem system) {
  return kSecondsPerDay + (system == TimeSystem::kUtc ? leap_seconds_ending_day(day) : 0);
}

DayLabel day_label(const Epoch& epoch, TimeSystem system) {
  std::int64_t whole = epoch.tai_whole_s;
  double fraction = epoch.tai_fraction_s;
  switch (system) {
    case TimeSystem::kTai:
      break;
    case TimeSystem::kTt: {
      const Epoch tt = normalized(whole + kTtMinusTaiWholeS, fraction + kTtMinusTaiFractionS);
      whole = tt.tai_whole_s;
      fraction = tt.tai_fraction_s;
      break;
    }
    case TimeSystem::kUtc: {
      // The entry in force: the last whose first TAI second is not after this one. Before 1972
      // the first offset is extended (labels only; parsing such UTC is refused).
      std::size_t in_force = 0;
      for (std::size_t i = 0; i < kLeapTable.size(); ++i) {
        const std::int64_t start =
            entry_day(kLeapTable[i]) * kSecondsPerDay + kLeapTable[i].tai_minus_utc_s;
        if (whole >= start) in_force = i;
      }
      const int offset = kLeapTable[in_force].tai_minus_utc_s;
      if (in_force + 1 < kLeapTable.size()) {
        const LeapEntry& next = kLeapTable[in_force + 1];
        const std::int64_t next_start = entry_day(next) * kSecondsPerDay + next.tai_minus_utc_s;
        const int inserted = next.tai_minus_utc_s - offset;
        if (whole >= next_start - inserted) {  // inside the leap second: 23:59:60
          return {entry_day(next) - 1, kSecondsPerDay + (whole - (next_start - inserted)),
                  fraction};
        }
      }
      whole -= offset;
      break;
    }
  }
  const std::int64_t day = floor_div(whole, kSecondsPerDay);
  return {day, whole - day * kSecondsPerDay, fraction};
}

// Strings built by appending: GCC 12 at -O3 reports a false -Wrestrict on
// operator+(const char*, std::string&&) (see server/logging).
std::string cat(std::initializer_list<std::string_view> parts) {
  std::string out;
  for (std::string_view p : parts) out.append(p);
  return out;
}

std::string describe(std::string_view text) { return cat({"'", text, "'"}); }

bool is_digit(char c) { return c >= '0' && c <= '9'; }

}  // namespace

const char* to_string(TimeSystem system) {
  switch (system) {
    case TimeSystem::kUtc:
      return "UTC";
    case TimeSystem::kTai:
      return "TAI";
    case TimeSystem::kTt:
      return "TT";
  }
  return "UNKNOWN";
}

Expected<TimeSystem> parse_time_system(std::string_view text, const std::string& field) {
  for (TimeSystem s : {TimeSystem::kUtc, TimeSystem::kTai, TimeSystem::kTt}) {
    if (text == to_string(s)) return s;
  }
  return invalid_argument(
      field, cat({"unknown time system ", describe(text), "; expected UTC, TAI or TT"}));
}

Epoch add_seconds(const Epoch& epoch, double seconds) {
  // Whole and fractional parts added separately: seconds − floor(seconds) is exact, so the
  // fraction keeps its precision however far the instant moves.
  const double whole = std::floor(seconds);
  return normalized(epoch.tai_whole_s + static_cast<std::int64_t>(whole),
                    epoch.tai_fraction_s + (seconds - whole));
}

double seconds_between(const Epoch& from, const Epoch& to) {
  return static_cast<double>(to.tai_whole_s - from.tai_whole_s) +
         (to.tai_fraction_s - from.tai_fraction_s);
}

bool operator==(const Epoch& a, const Epoch& b) {
  return a.tai_whole_s == b.tai_whole_s && a.tai_fraction_s == b.tai_fraction_s;
}

Expected<Epoch> to_epoch(const CalendarTime& label, TimeSystem system, const std::string& field) {
  if (label.year < 1 || label.year > 9999) {
    return invalid_argument(field,
                            cat({"year ", std::to_string(label.year), " outside 0001-9999"}));
  }
  if (label.month < 1 || label.month > 12) {
    return invalid_argument(field, cat({"month ", std::to_string(label.month), " outside 01-12"}));
  }
  if (label.day < 1 || label.day > days_in_month(label.year, label.month)) {
    return invalid_argument(field,
                            cat({"day ", std::to_string(label.day), " does not exist in ",
                                 std::to_string(label.year), "-", std::to_string(label.month)}));
  }
  if (label.hour < 0 || label.hour > 23) {
    return invalid_argument(field, cat({"hour ", std::to_string(label.hour), " outside 00-23"}));
  }
  if (label.minute < 0 || label.minute > 59) {
    return invalid_argument(field,
                            cat({"minute ", std::to_string(label.minute), " outside 00-59"}));
  }
  if (!(label.fraction_s >= 0.0 && label.fraction_s < 1.0)) {
    return invalid_argument(field, "fraction of a second outside [0, 1)");
  }
  const std::int64_t day = days_from_civil(label.year, label.month, label.day);
  if (system == TimeSystem::kUtc && day < entry_day(kLeapTable.front())) {
    return invalid_argument(field,
                            "UTC before 1972-01-01 is not supported (the leap-second "
                            "table starts there; before it UTC had rubber seconds)");
  }
  if (label.second < 0 || label.second > 60) {
    return invalid_argument(field,
                            cat({"second ", std::to_string(label.second), " outside 00-60"}));
  }
  if (label.second == 60) {
    const bool leap = system == TimeSystem::kUtc && label.hour == 23 && label.minute == 59 &&
                      leap_seconds_ending_day(day) > 0;
    if (!leap) {
      return invalid_argument(
          field, cat({"second 60 exists only at 23:59:60 UTC of a leap-second day",
                      system == TimeSystem::kUtc ? "" : " (TAI and TT have no leap seconds)"}));
    }
  }
  const std::int64_t second_of_day = label.hour * 3600 + label.minute * 60 + label.second;
  const std::int64_t whole = day * kSecondsPerDay + second_of_day;
  switch (system) {
    case TimeSystem::kTai:
      return Epoch{whole, label.fraction_s};
    case TimeSystem::kTt:
      return normalized(whole - kTtMinusTaiWholeS, label.fraction_s - kTtMinusTaiFractionS);
    case TimeSystem::kUtc:
      return Epoch{whole + tai_minus_utc_on_day(day), label.fraction_s};
  }
  return invalid_argument(field, "unknown time system");
}

CalendarTime to_calendar(const Epoch& epoch, TimeSystem system, int fraction_digits) {
  DayLabel l = day_label(epoch, system);
  const int digits = fraction_digits < 0 ? 0 : (fraction_digits > 9 ? 9 : fraction_digits);
  const double scale = std::pow(10.0, digits);
  double units = std::round(l.fraction_s * scale);
  if (units >= scale) {  // rounds up to the next whole second: carry through the label
    units = 0.0;
    ++l.second_of_day;
    if (l.second_of_day >= day_length_s(l.day, system)) {
      l.second_of_day -= day_length_s(l.day, system);
      ++l.day;
    }
  }
  CalendarTime out;
  civil_from_days(l.day, out.year, out.month, out.day);
  if (l.second_of_day >= kSecondsPerDay) {  // the leap second
    out.hour = 23;
    out.minute = 59;
    out.second = static_cast<int>(60 + (l.second_of_day - kSecondsPerDay));
  } else {
    out.hour = static_cast<int>(l.second_of_day / 3600);
    out.minute = static_cast<int>((l.second_of_day % 3600) / 60);
    out.second = static_cast<int>(l.second_of_day % 60);
  }
  out.fraction_s = units / scale;
  return out;
}

Expected<Epoch> parse_iso8601(std::string_view text, TimeSystem system, const std::string& field) {
  const auto bad = [&](const std::string& why) {
    return invalid_argument(
        field, cat({"cannot parse ", describe(text), " as YYYY-MM-DDThh:mm:ss[.fff][Z]: ", why}));
  };
  // Fixed layout: digits at these offsets, separators between.
  constexpr std::string_view kLayout = "dddd-dd-ddTdd:dd:dd";
  if (text.size() < kLayout.size()) return bad("too short");
  for (std::size_t i = 0; i < kLayout.size(); ++i) {
    if (kLayout[i] == 'd') {
      if (!is_digit(text[i]))
        return bad(cat({"expected a digit at position ", std::to_string(i + 1)}));
    } else if (text[i] != kLayout[i]) {
      return bad(
          cat({"expected '", kLayout.substr(i, 1), "' at position ", std::to_string(i + 1)}));
    }
  }
  const auto number = [&](std::size_t at, std::size_t len) {
    int v = 0;
    for (std::size_t i = at; i < at + len; ++i) v = v * 10 + (text[i] - '0');
    return v;
  };
  CalendarTime label;
  label.year = number(0, 4);
  label.month = number(5, 2);
  label.day = number(8, 2);
  label.hour = number(11, 2);
  label.minute = number(14, 2);
  label.second = number(17, 2);
  std::size_t pos = kLayout.size();
  if (pos < text.size() && text[pos] == '.') {
    ++pos;
    const std::size_t first = pos;
    // Up to 15 digits are read exactly (an integer below 2^53 over a power of ten); further
    // digits are below the double's resolution of the fraction and are only checked.
    std::int64_t units = 0;
    double scale = 1.0;
    while (pos < text.size() && is_digit(text[pos])) {
      if (pos - first < 15) {
        units = units * 10 + (text[pos] - '0');
        scale *= 10.0;
      }
      ++pos;
    }
    if (pos == first) return bad("a '.' must be followed by digits");
    label.fraction_s = static_cast<double>(units) / scale;
  }
  if (pos < text.size() && text[pos] == 'Z') {
    if (system != TimeSystem::kUtc) {
      return bad(cat({"a trailing 'Z' means UTC but the time system is ", to_string(system)}));
    }
    ++pos;
  }
  if (pos != text.size()) {
    return bad(cat({"unexpected ", describe(text.substr(pos)),
                    " after the seconds (time-zone offsets are not accepted)"}));
  }
  auto epoch = to_epoch(label, system, field);
  if (!epoch) return bad(epoch.error().violations.front().description);
  return epoch;
}

std::string format_iso8601(const Epoch& epoch, TimeSystem system, int fraction_digits) {
  const int digits = fraction_digits < 0 ? 0 : (fraction_digits > 9 ? 9 : fraction_digits);
  const CalendarTime c = to_calendar(epoch, system, digits);
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%04d-%02d-%02dT%02d:%02d:%02d", c.year, c.month, c.day,
                c.hour, c.minute, c.second);
  std::string out = buffer;
  if (digits > 0) {
    const auto units = static_cast<long long>(std::llround(c.fraction_s * std::pow(10.0, digits)));
    std::snprintf(buffer, sizeof buffer, ".%0*lld", digits, units);
    out += buffer;
  }
  return out;
}

double tai_minus_utc_s(const Epoch& epoch) {
  const DayLabel l = day_label(epoch, TimeSystem::kUtc);
  return static_cast<double>(tai_minus_utc_on_day(l.day));
}

const char* leap_second_table_stamp() { return kLeapTableStamp; }

Epoch j2000_epoch() {
  // 2000-01-01T12:00:00 TT = 43200 s − 32.184 s after 2000-01-01T00:00:00 TAI.
  return {43200 - kTtMinusTaiWholeS - 1, 1.0 - kTtMinusTaiFractionS};
}

double days_since_j2000_tt(const Epoch& epoch) {
  const Epoch j2000 = j2000_epoch();
  return seconds_between(j2000, epoch) / static_cast<double>(kSecondsPerDay);
}

}  // namespace apsis
