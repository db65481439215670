#pragma once

// Structured log lines: "message key=value ..." as text, or one JSON object per line.

#include <spdlog/logger.h>

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace apsis::server {

enum class LogFormat { kText, kJson };

// One event with ordered key/value fields.
class LogLine {
 public:
  explicit LogLine(std::string message) : message_(std::move(message)) {}

  LogLine& add(std::string_view key, std::string_view value);
  LogLine& add(std::string_view key, const char* value) {
    return add(key, std::string_view(value));
  }
  LogLine& add(std::string_view key, double value);
  LogLine& add(std::string_view key, std::int64_t value);
  LogLine& add(std::string_view key, int value) { return add(key, std::int64_t{value}); }

  // Text: `message key=value ...` (values with spaces quoted). JSON: the members of an object
  // without its braces, `"msg":"message","key":value,...`, for the pattern set by
  // make_logger(kJson).
  std::string render(LogFormat format) const;

 private:
  struct Field {
    std::string key;
    std::string text;  // rendered value for the text format
    std::string json;  // rendered JSON value
  };
  std::string message_;
  std::vector<Field> fields_;
};

// Escapes a string for use inside JSON quotes.
std::string json_escape(std::string_view text);

// A logger writing one line per event to stderr in `format`. For kJson, every line is a JSON
// object {"time":..,"level":..,"logger":..,<fields>}; lines logged through
// log_event() carry structured fields, anything else (e.g. spdlog's default logger, which
// this also configures) gets its message escaped into "msg".
std::shared_ptr<spdlog::logger> make_logger(const std::string& name, LogFormat format,
                                            spdlog::level::level_enum level);

// Logs `line` through `logger` (no-op when logger is null).
void log_event(spdlog::logger* logger, LogFormat format, spdlog::level::level_enum level,
               const LogLine& line);

}  // namespace apsis::server
