// Hock-Schittkowski problem 71: the certified optimum both optimiser adapters are tested against.
#pragma once

namespace sprung::optim::test {

inline constexpr double kHs71F = 17.014017289;  // more digits than the usual 17.0140173
inline constexpr double kHs71X[4] = {1.0, 4.7429996, 3.8211499, 1.3794082};

}  // namespace sprung::optim::test
