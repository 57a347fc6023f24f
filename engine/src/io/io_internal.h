// Internal helpers shared by the input layer (units, case files, CSV).
// Not installed, not part of the public API.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "sprung/units.h"

namespace sprung::detail {

/// A parsed unit plus what the case-file layer needs to know about it.
struct UnitInfo {
  Unit unit;
  bool has_angle = false;  ///< contains rad, deg, rev, rpm... (angles are dimensionless)
  bool is_offset = false;  ///< degC / degF (an offset unit, only valid alone)
  bool has_hertz = false;  ///< contains Hz (cycles, not radians, per second)
};

/// ParseUnit with the extra flags. Throws InputError naming the token.
UnitInfo ParseUnitInfo(std::string_view text);

/// Strict decimal number: [+-] digits [. digits] [(e|E) [+-] digits], decimal
/// point only, no nan/inf/hex. Returns false and sets *why on failure.
/// Underflow gives 0 (with the sign); overflow is an error.
bool ParseStrictNumber(std::string_view text, double* value, std::string* why);

/// Length of the longest prefix of `text` that scans as a strict number
/// (0 if none). Does not convert.
std::size_t ScanNumber(std::string_view text);

/// Shortest text that reads back to exactly `value` ("0.005", "5000", "1e-12").
std::string FormatDouble(double value);

/// Trims ASCII spaces, tabs, CR and LF at both ends.
std::string_view Trim(std::string_view text);

/// Optimal string alignment distance (edits incl. transpositions), capped.
int EditDistance(std::string_view a, std::string_view b);

/// s with the ASCII letters A-Z lowered (names of keys, fluids, methods).
std::string LowerAscii(std::string_view s);

/// The candidate closest to `word` if close enough to be a likely typo, else "".
std::string NearestWord(std::string_view word, const std::vector<std::string>& candidates);

/// Quotes a text for a message: 'text', shortened to ~80 characters and with
/// control bytes shown as \xNN so that a message stays on one printable line.
std::string QuoteForMessage(std::string_view text, std::size_t max_chars = 80);

}  // namespace sprung::detail
