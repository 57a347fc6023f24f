// Checks on the messages of input errors, shared by the engine tests.
#pragma once

#include <string>

#include "sprung/errors.h"

namespace sprung::test {

/// The message of the InputError that f() throws; "(no error)" if it throws none.
std::string ErrorOf(const auto& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

/// True if `part` occurs in `s`.
inline bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace sprung::test
