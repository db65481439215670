#pragma once

// A small XML well-formedness check for the client's SVG plots (fit_svg, trade_svg).

#include <cctype>
#include <string>
#include <vector>

namespace apsis::client::testing {

// What the small parser saw.
struct XmlSummary {
  bool well_formed = false;
  std::string error;
  int elements = 0;
  std::vector<std::string> classes;  // the class attribute of every element that has one
};

// Enough of XML for what fit_svg writes: a declaration, elements with quoted attributes,
// self-closing tags, text and entity references. Checks nesting, quoting and entities.
inline XmlSummary parse_xml(const std::string& text) {
  XmlSummary out;
  std::vector<std::string> open;
  std::size_t i = 0;
  bool root_seen = false;
  const auto fail = [&](const std::string& why) {
    out.error = why + " at offset " + std::to_string(i);
    return out;
  };
  while (i < text.size()) {
    if (text[i] != '<') {
      if (text[i] == '&') {
        const std::size_t end = text.find(';', i);
        if (end == std::string::npos) return fail("unterminated entity");
        const std::string entity = text.substr(i + 1, end - i - 1);
        if (entity != "lt" && entity != "gt" && entity != "amp" && entity != "quot" &&
            entity != "apos") {
          return fail("unknown entity " + entity);
        }
        i = end + 1;
        continue;
      }
      if (open.empty() && !std::isspace(static_cast<unsigned char>(text[i]))) {
        return fail("text outside the root");
      }
      ++i;
      continue;
    }
    const std::size_t end = text.find('>', i);
    if (end == std::string::npos) return fail("unterminated tag");
    std::string tag = text.substr(i + 1, end - i - 1);
    if (tag.starts_with("?")) {
      if (i != 0 || !tag.ends_with("?")) return fail("misplaced declaration");
    } else if (tag.starts_with("/")) {
      if (open.empty() || open.back() != tag.substr(1)) return fail("mismatched </" + tag + ">");
      open.pop_back();
    } else {
      const bool self_closing = tag.ends_with("/");
      if (self_closing) tag.pop_back();
      const std::size_t name_end = tag.find_first_of(" \n\t");
      const std::string name = tag.substr(0, name_end);
      if (name.empty()) return fail("empty tag name");
      if (open.empty() && root_seen) return fail("second root element");
      root_seen = true;
      ++out.elements;
      // Attributes: name="value" pairs, values without '<' or raw '&'.
      std::size_t a = name_end == std::string::npos ? tag.size() : name_end;
      while (a < tag.size()) {
        while (a < tag.size() && std::isspace(static_cast<unsigned char>(tag[a]))) ++a;
        if (a >= tag.size()) break;
        const std::size_t eq = tag.find('=', a);
        if (eq == std::string::npos || eq + 1 >= tag.size() || tag[eq + 1] != '"') {
          return fail("bad attribute in <" + name + ">");
        }
        const std::size_t close = tag.find('"', eq + 2);
        if (close == std::string::npos) return fail("unterminated attribute value");
        const std::string attribute = tag.substr(a, eq - a);
        const std::string value = tag.substr(eq + 2, close - eq - 2);
        if (value.find('<') != std::string::npos) return fail("'<' in an attribute");
        if (attribute == "class") out.classes.push_back(value);
        a = close + 1;
      }
      if (!self_closing) open.push_back(name);
    }
    i = end + 1;
  }
  if (!open.empty()) return fail("unclosed <" + open.back() + ">");
  if (!root_seen) return fail("no root element");
  out.well_formed = true;
  return out;
}

}  // namespace apsis::client::testing
