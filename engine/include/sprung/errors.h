// Error types shared by all sprung modules. See docs/CONVENTIONS.md.
#pragma once

#include <cassert>
#include <stdexcept>
#include <string>

namespace sprung {

/// Bad user input: a file, key, value or combination that cannot be used.
/// The message names the file, the place (key/line or row/column), the value
/// and what was expected, in one line a person can act on.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

/// A failure of a numerical method that the caller did not ask to tolerate
/// (normally failures are reported as results with a status instead).
class SolverError : public std::runtime_error {
 public:
  explicit SolverError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace sprung

/// Broken invariant (a bug in sprung, not bad input).
#define SPRUNG_ASSERT(cond) assert(cond)
