#include "apsis/server/logging.hpp"

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>

namespace apsis::server {
namespace {

// Strings are built with append, not `"x" + std::string + "y"`: GCC 12 at -O3 reports a false
// -Wrestrict on operator+(const char*, std::string&&) (a Release build with -Werror fails).
std::string quoted(std::string_view text) {
  std::string out;
  out.reserve(text.size() + 2);
  out.append(1, '"').append(text).append(1, '"');
  return out;
}

std::string number_text(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.9g", value);
  return buffer;
}

// %* in a pattern: the message JSON-escaped (for lines that do not come from log_event()).
class EscapedMessageFlag final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&,
              spdlog::memory_buf_t& dest) override {
    const std::string escaped =
        json_escape(std::string_view(msg.payload.data(), msg.payload.size()));
    dest.append(escaped.data(), escaped.data() + escaped.size());
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<EscapedMessageFlag>();
  }
};

constexpr const char* kJsonPrefix =
    R"({"time":"%Y-%m-%dT%H:%M:%S.%e%z","level":"%l","logger":"%n",)";

std::unique_ptr<spdlog::formatter> make_formatter(LogFormat format, bool structured) {
  auto formatter = std::make_unique<spdlog::pattern_formatter>();
  if (format == LogFormat::kText) {
    formatter->set_pattern("%Y-%m-%dT%H:%M:%S.%e%z %l %n: %v");
  } else if (structured) {
    formatter->set_pattern(std::string(kJsonPrefix).append("%v}"));
  } else {
    formatter->add_flag<EscapedMessageFlag>('*').set_pattern(
        std::string(kJsonPrefix).append(R"("msg":"%*"})"));
  }
  return formatter;
}

}  // namespace

std::string json_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size() + 2);
  for (const char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof buffer, "\\u%04x", static_cast<unsigned>(c));
          out += buffer;
        } else {
          out += c;
        }
    }
  }
  return out;
}

LogLine& LogLine::add(std::string_view key, std::string_view value) {
  const bool needs_quotes = value.empty() || value.find_first_of(" \"=") != std::string_view::npos;
  std::string json = quoted(json_escape(value));
  std::string text = needs_quotes ? json : std::string(value);
  fields_.push_back({std::string(key), std::move(text), std::move(json)});
  return *this;
}

LogLine& LogLine::add(std::string_view key, double value) {
  std::string text = number_text(value);
  // JSON has no NaN or infinity: those become strings.
  std::string json = std::isfinite(value) ? text : quoted(text);
  fields_.push_back({std::string(key), std::move(text), std::move(json)});
  return *this;
}

LogLine& LogLine::add(std::string_view key, std::int64_t value) {
  std::string text = std::to_string(value);
  fields_.push_back({std::string(key), text, text});
  return *this;
}

std::string LogLine::render(LogFormat format) const {
  std::string out;
  if (format == LogFormat::kText) {
    out = message_;
    for (const Field& f : fields_) out.append(1, ' ').append(f.key).append(1, '=').append(f.text);
  } else {
    out.append("\"msg\":").append(quoted(json_escape(message_)));
    for (const Field& f : fields_) {
      out.append(1, ',').append(quoted(json_escape(f.key))).append(1, ':').append(f.json);
    }
  }
  return out;
}

std::shared_ptr<spdlog::logger> make_logger(const std::string& name, LogFormat format,
                                            spdlog::level::level_enum level) {
  auto sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
  auto logger = std::make_shared<spdlog::logger>(name, sink);
  logger->set_formatter(make_formatter(format, /*structured=*/true));
  logger->set_level(level);
  logger->flush_on(spdlog::level::trace);

  auto fallback_sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
  auto fallback = std::make_shared<spdlog::logger>("apsis", fallback_sink);
  fallback->set_formatter(make_formatter(format, /*structured=*/false));
  fallback->set_level(level);
  fallback->flush_on(spdlog::level::trace);
  spdlog::set_default_logger(fallback);
  return logger;
}

void log_event(spdlog::logger* logger, LogFormat format, spdlog::level::level_enum level,
               const LogLine& line) {
  if (logger == nullptr || !logger->should_log(level)) return;
  logger->log(level, "{}", line.render(format));
}

}  // namespace apsis::server
