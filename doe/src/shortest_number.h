// The shortest round-trip decimal form of a double, exactly as
// std::to_chars(first, last, value) writes it (libstdc++: Ryu), in about a
// third of its instructions (doe/src/shortest_number.cpp).
#pragma once

namespace sprung::doe::internal {

/// Writes `value` as std::to_chars(first, first + 48, value) would (the
/// shortest decimal that reads back to the same double, the closest of
/// those, ties to even digits; fixed or scientific notation, whichever is
/// shorter, fixed on a tie) and returns the end. `first` has room for at
/// least 48 characters (the digits are copied in fixed-size blocks).
/// Zeros, subnormals, infinities, NaN and the fixed form of a number with
/// zeros before the point are left to std::to_chars.
char* WriteShortestNumber(char* first, double value);

}  // namespace sprung::doe::internal
