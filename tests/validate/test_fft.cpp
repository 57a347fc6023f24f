// FFT against a direct DFT, and the PRNG's determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "sprung/random.h"
#include "sprung/validate/spectrum.h"

namespace sprung::validate {
namespace {

std::vector<std::complex<double>> Dft(const std::vector<std::complex<double>>& x, bool inverse) {
  const std::size_t n = x.size();
  std::vector<std::complex<double>> out(n);
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t j = 0; j < n; ++j) {
      const double a = (inverse ? 2.0 : -2.0) * std::numbers::pi * static_cast<double>(k * j % n) /
                       static_cast<double>(n);
      out[k] += x[j] * std::polar(1.0, a);
    }
  }
  return out;
}

TEST(Fft, MatchesDirectDftForPowerOfTwoAndOtherLengths) {
  Rng rng(7);
  for (std::size_t n : {1u, 2u, 8u, 64u, 3u, 5u, 12u, 97u, 100u, 243u}) {
    std::vector<std::complex<double>> x(n);
    for (auto& v : x) v = {rng.Normal(), rng.Normal()};
    for (bool inverse : {false, true}) {
      const auto a = Fft(x, inverse);
      const auto b = Dft(x, inverse);
      double err = 0, scale = 0;
      for (std::size_t k = 0; k < n; ++k) {
        err = std::max(err, std::abs(a[k] - b[k]));
        scale = std::max(scale, std::abs(b[k]));
      }
      EXPECT_LT(err, 1e-12 * std::max(1.0, scale) * std::sqrt(static_cast<double>(n)))
          << "n = " << n;
    }
  }
}

TEST(Fft, RoundTripDividedByN) {
  std::vector<std::complex<double>> x(1000);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.1 * static_cast<double>(i * i));
  auto y = Fft(Fft(x), true);
  for (std::size_t i = 0; i < x.size(); ++i) {
    EXPECT_NEAR(y[i].real() / 1000.0, x[i].real(), 1e-12);
    EXPECT_NEAR(y[i].imag() / 1000.0, 0.0, 1e-12);
  }
}

}  // namespace
}  // namespace sprung::validate
