#pragma once

// A reader of CCSDS KVN messages (502.0-B-3 §7 KVN rules), written from the standard and not
// from Apsis's writers: every non-blank line is a COMMENT line, a "KEYWORD = value [unit]" line,
// a block delimiter (XXX_START / XXX_STOP, META_START / META_STOP) or a data line of
// whitespace-separated fields. Keywords are upper-case letters, digits and underscores. Malformed
// input throws std::runtime_error naming the line.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

namespace apsis::testing {

struct KvnEntry {
  std::string key;
  std::string value;
  std::optional<std::string> unit;  // the "[...]" after a value, when present
  int line = 0;
};

struct KvnBlock {
  std::string name;  // "META", "TRAJ", "MAN", "PERT", ...; "" for the header or OEM data
  std::vector<KvnEntry> entries;
  std::vector<std::string> comments;
  std::vector<std::vector<std::string>> rows;  // data lines split into fields
  std::vector<int> row_lines;
};

// OEM: the header, then per segment its metadata block and the data lines after META_STOP.
struct OemSegment {
  KvnBlock metadata;
  KvnBlock data;  // rows: EPOCH X Y Z X_DOT Y_DOT Z_DOT
};
struct OemMessage {
  KvnBlock header;
  std::vector<OemSegment> segments;
};
OemMessage read_oem(const std::string& text);

// OCM: the header, then the blocks in file order (the first is META).
struct OcmMessage {
  KvnBlock header;
  std::vector<KvnBlock> blocks;
};
OcmMessage read_ocm(const std::string& text);

// The value of `key` in `block` (throws when absent or repeated).
const KvnEntry& entry(const KvnBlock& block, const std::string& key);
bool has(const KvnBlock& block, const std::string& key);
// Keys of a block in order.
std::vector<std::string> keys_of(const KvnBlock& block);
// A whole field as a double (throws unless the field is entirely a number).
double to_number(const std::string& field);
// "[a,b,c]" or "a, b, c" split on commas, trimmed.
std::vector<std::string> split_list(const std::string& value);

// The axes of a maneuver block's vectors from its MAN_REF_FRAME (502.0-B-3 §6.2.6: a celestial
// frame or one of SANA's orbit-relative frames): "EME2000" is inertial; "RTN" and its registry
// aliases "RSW" and "RIC" are R = r/|r|, N = (r × v)/|r × v|, T = N × R of the current state.
// Any other value throws (these tests fly no other frame).
enum class ManeuverAxes { kEme2000, kRtn };
ManeuverAxes maneuver_axes(const KvnBlock& maneuver_block);
// The inertial vector of components `rtn` along R, T, N of the state (r, v), the frame built
// here from its definition and not from Apsis's frames.hpp.
inline Eigen::Vector3d inertial_of_rtn(const Eigen::Vector3d& rtn, const Eigen::Vector3d& r,
                                       const Eigen::Vector3d& v) {
  const Eigen::Vector3d radial = r.normalized();
  const Eigen::Vector3d normal = r.cross(v).normalized();
  return rtn(0) * radial + rtn(1) * normal.cross(radial) + rtn(2) * normal;
}

}  // namespace apsis::testing
