#include "ccsds_reader.hpp"

#include <cctype>
#include <charconv>
#include <sstream>
#include <stdexcept>

namespace apsis::testing {
namespace {

std::string trim(const std::string& s) {
  std::size_t b = 0;
  std::size_t e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

bool is_keyword(const std::string& s) {
  if (s.empty() || !std::isupper(static_cast<unsigned char>(s[0]))) return false;
  for (char c : s) {
    if (!(std::isupper(static_cast<unsigned char>(c)) ||
          std::isdigit(static_cast<unsigned char>(c)) || c == '_')) {
      return false;
    }
  }
  return true;
}

[[noreturn]] void fail(int line, const std::string& why) {
  throw std::runtime_error("line " + std::to_string(line) + ": " + why);
}

enum class LineKind { kBlank, kComment, kKeyValue, kStart, kStop, kData };

struct Line {
  LineKind kind = LineKind::kBlank;
  int number = 0;
  std::string text;  // comment text, block name or raw data
  KvnEntry entry;    // kKeyValue
};

Line classify(const std::string& raw, int number) {
  Line l;
  l.number = number;
  const std::string s = trim(raw);
  if (s.empty()) return l;
  if (s == "COMMENT" || s.rfind("COMMENT ", 0) == 0) {
    l.kind = LineKind::kComment;
    l.text = s.size() > 7 ? trim(s.substr(7)) : "";
    return l;
  }
  const std::size_t eq = s.find('=');
  if (eq != std::string::npos) {
    const std::string key = trim(s.substr(0, eq));
    if (!is_keyword(key)) fail(number, "'" + key + "' is not a keyword");
    std::string value = trim(s.substr(eq + 1));
    KvnEntry e;
    e.key = key;
    e.line = number;
    // A unit is a bracketed suffix after the value ("37 [s]"); a value that is itself a
    // bracketed list ("[km,km/s]") has no unit.
    const std::size_t open = value.rfind('[');
    if (open != std::string::npos && open > 0 && value.back() == ']') {
      e.unit = trim(value.substr(open + 1, value.size() - open - 2));
      value = trim(value.substr(0, open));
    }
    if (value.empty()) fail(number, "keyword " + key + " has no value");
    e.value = value;
    l.kind = LineKind::kKeyValue;
    l.entry = e;
    return l;
  }
  const auto ends_with = [&](const std::string& suffix) {
    return s.size() > suffix.size() &&
           s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (is_keyword(s) && ends_with("_START")) {
    l.kind = LineKind::kStart;
    l.text = s.substr(0, s.size() - 6);
    return l;
  }
  if (is_keyword(s) && ends_with("_STOP")) {
    l.kind = LineKind::kStop;
    l.text = s.substr(0, s.size() - 5);
    return l;
  }
  l.kind = LineKind::kData;
  l.text = s;
  return l;
}

std::vector<Line> lines_of(const std::string& text) {
  std::vector<Line> out;
  std::istringstream in(text);
  std::string raw;
  int n = 0;
  while (std::getline(in, raw)) {
    ++n;
    Line l = classify(raw, n);
    if (l.kind != LineKind::kBlank) out.push_back(l);
  }
  return out;
}

std::vector<std::string> fields_of(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  std::string f;
  while (in >> f) out.push_back(f);
  return out;
}

void add(KvnBlock& b, const Line& l) {
  switch (l.kind) {
    case LineKind::kComment:
      b.comments.push_back(l.text);
      break;
    case LineKind::kKeyValue:
      b.entries.push_back(l.entry);
      break;
    case LineKind::kData:
      b.rows.push_back(fields_of(l.text));
      b.row_lines.push_back(l.number);
      break;
    default:
      fail(l.number, "unexpected delimiter");
  }
}

// The header: everything before the first block delimiter; no data lines.
std::size_t read_header(const std::vector<Line>& lines, KvnBlock& header,
                        const std::string& version_key) {
  if (lines.empty() || lines[0].kind != LineKind::kKeyValue || lines[0].entry.key != version_key) {
    fail(lines.empty() ? 0 : lines[0].number, "the first line must be " + version_key);
  }
  std::size_t i = 0;
  for (; i < lines.size() && lines[i].kind != LineKind::kStart; ++i) {
    if (lines[i].kind == LineKind::kData) fail(lines[i].number, "data line in the header");
    if (lines[i].kind == LineKind::kStop) fail(lines[i].number, "block stop without start");
    add(header, lines[i]);
  }
  return i;
}

}  // namespace

OemMessage read_oem(const std::string& text) {
  const std::vector<Line> lines = lines_of(text);
  OemMessage m;
  std::size_t i = read_header(lines, m.header, "CCSDS_OEM_VERS");
  while (i < lines.size()) {
    if (lines[i].kind != LineKind::kStart || lines[i].text != "META") {
      fail(lines[i].number, "expected META_START");
    }
    OemSegment seg;
    seg.metadata.name = "META";
    for (++i; i < lines.size() && lines[i].kind != LineKind::kStop; ++i) {
      if (lines[i].kind == LineKind::kData || lines[i].kind == LineKind::kStart) {
        fail(lines[i].number, "metadata must hold keywords and comments only");
      }
      add(seg.metadata, lines[i]);
    }
    if (i == lines.size() || lines[i].text != "META") fail(0, "META_START without META_STOP");
    // The data section: comments (only before the first data line) then ephemeris lines, up to
    // the next META_START. Keyword lines are not allowed (no covariance in these messages).
    for (++i; i < lines.size() && lines[i].kind != LineKind::kStart; ++i) {
      if (lines[i].kind == LineKind::kKeyValue || lines[i].kind == LineKind::kStop) {
        fail(lines[i].number, "keyword or delimiter inside OEM data");
      }
      if (lines[i].kind == LineKind::kComment && !seg.data.rows.empty()) {
        fail(lines[i].number, "COMMENT after the first ephemeris line");
      }
      add(seg.data, lines[i]);
    }
    m.segments.push_back(seg);
  }
  return m;
}

OcmMessage read_ocm(const std::string& text) {
  const std::vector<Line> lines = lines_of(text);
  OcmMessage m;
  std::size_t i = read_header(lines, m.header, "CCSDS_OCM_VERS");
  while (i < lines.size()) {
    if (lines[i].kind != LineKind::kStart) fail(lines[i].number, "content outside any block");
    KvnBlock b;
    b.name = lines[i].text;
    for (++i; i < lines.size() && lines[i].kind != LineKind::kStop; ++i) {
      if (lines[i].kind == LineKind::kStart) fail(lines[i].number, "nested block");
      if (lines[i].kind == LineKind::kKeyValue && !b.rows.empty()) {
        fail(lines[i].number, "keyword after data rows in block " + b.name);
      }
      add(b, lines[i]);
    }
    if (i == lines.size() || lines[i].text != b.name) fail(0, b.name + "_START without its STOP");
    ++i;
    m.blocks.push_back(b);
  }
  return m;
}

const KvnEntry& entry(const KvnBlock& block, const std::string& key) {
  const KvnEntry* found = nullptr;
  for (const KvnEntry& e : block.entries) {
    if (e.key != key) continue;
    if (found != nullptr) fail(e.line, key + " repeated");
    found = &e;
  }
  if (found == nullptr) throw std::runtime_error("block " + block.name + " lacks " + key);
  return *found;
}

bool has(const KvnBlock& block, const std::string& key) {
  for (const KvnEntry& e : block.entries) {
    if (e.key == key) return true;
  }
  return false;
}

std::vector<std::string> keys_of(const KvnBlock& block) {
  std::vector<std::string> out;
  for (const KvnEntry& e : block.entries) out.push_back(e.key);
  return out;
}

double to_number(const std::string& field) {
  double v = 0.0;
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, v);
  if (ec != std::errc() || ptr != end) throw std::runtime_error("not a number: '" + field + "'");
  return v;
}

std::vector<std::string> split_list(const std::string& value) {
  std::string s = trim(value);
  if (!s.empty() && s.front() == '[' && s.back() == ']') s = s.substr(1, s.size() - 2);
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = s.find(',', start);
    out.push_back(trim(s.substr(start, comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

ManeuverAxes maneuver_axes(const KvnBlock& maneuver_block) {
  const KvnEntry& frame = entry(maneuver_block, "MAN_REF_FRAME");
  if (frame.value == "EME2000") return ManeuverAxes::kEme2000;
  if (frame.value == "RTN" || frame.value == "RSW" || frame.value == "RIC") {
    return ManeuverAxes::kRtn;
  }
  fail(frame.line, "MAN_REF_FRAME '" + frame.value + "' is neither EME2000 nor RTN (RSW, RIC)");
}

}  // namespace apsis::testing
