// Sobol' sequence with the Joe & Kuo (2008) direction numbers.
#include <cassert>
#include <mutex>
#include <sstream>
#include <string>

#include "sprung/random.h"
#include "sprung/doe/samplers.h"
#include "sprung/errors.h"

namespace sprung::doe {

namespace {

// S. Joe and F. Y. Kuo, "Constructing Sobol sequences with better
// two-dimensional projections", SIAM J. Sci. Comput. 30, 2635-2654 (2008);
// file new-joe-kuo-6.21201 (https://web.maths.unsw.edu.au/~fkuo/sobol/),
// dimensions 2..69, one entry per dimension as "s a m_1 ... m_s"
// (s = degree of the primitive polynomial, a = its inner coefficients).
constexpr const char* kJoeKuo =
    "1 0 1|2 1 1 3|3 1 1 3 1|3 2 1 1 1|4 1 1 1 3 3|4 4 1 3 5 13|5 2 1 1 5 5 17|5 4 1 1 5 5 5|"
    "5 7 1 1 7 11 19|5 11 1 1 5 1 1|5 13 1 1 1 3 11|5 14 1 3 5 5 31|6 1 1 3 3 9 7 49|"
    "6 13 1 1 1 15 21 21|6 16 1 3 1 13 27 49|6 19 1 1 1 15 7 5|6 22 1 3 1 15 13 25|"
    "6 25 1 1 5 5 19 61|7 1 1 3 7 11 23 15 103|7 4 1 3 7 13 13 15 69|7 7 1 1 3 13 7 35 63|"
    "7 8 1 3 5 9 1 25 53|7 14 1 3 1 13 9 35 107|7 19 1 3 1 5 27 61 31|7 21 1 1 5 11 19 41 61|"
    "7 28 1 3 5 3 3 13 69|7 31 1 1 7 13 1 19 1|7 32 1 3 7 5 13 19 59|7 37 1 1 3 9 25 29 41|"
    "7 41 1 3 5 13 23 1 55|7 42 1 3 7 3 13 59 17|7 50 1 3 1 3 5 53 69|7 55 1 1 5 5 23 33 13|"
    "7 56 1 1 7 7 1 61 123|7 59 1 1 7 9 13 61 49|7 62 1 3 3 5 3 55 33|"
    "8 14 1 3 1 15 31 13 49 245|8 21 1 3 5 15 31 59 63 97|8 22 1 3 1 11 11 11 77 249|"
    "8 38 1 3 1 11 27 43 71 9|8 47 1 1 7 15 21 11 81 45|8 49 1 3 7 3 25 31 65 79|"
    "8 50 1 3 1 1 19 11 3 205|8 52 1 1 5 9 19 21 29 157|8 56 1 3 7 11 1 33 89 185|"
    "8 67 1 3 3 3 15 9 79 71|8 70 1 3 7 11 15 39 119 27|8 84 1 1 3 1 11 31 97 225|"
    "8 97 1 1 1 3 23 43 57 177|8 103 1 3 7 7 17 17 37 71|8 115 1 3 1 5 27 63 123 213|"
    "8 122 1 1 3 5 11 43 53 133|9 8 1 3 5 5 29 17 47 173 479|9 13 1 3 3 11 3 1 109 9 69|"
    "9 16 1 1 1 5 17 39 23 5 343|9 22 1 3 1 5 25 15 31 103 499|9 25 1 1 1 11 11 17 63 105 183|"
    "9 44 1 1 5 11 9 29 97 231 363|9 47 1 1 5 15 19 45 41 7 383|9 52 1 3 7 7 31 19 83 137 221|"
    "9 55 1 1 1 3 23 15 111 223 83|9 59 1 1 5 13 31 15 55 25 161|9 62 1 1 3 13 25 47 39 87 257|"
    "9 67 1 1 1 11 21 53 125 249 293|9 74 1 1 7 11 11 7 57 79 323|9 81 1 1 5 5 17 13 81 3 131|"
    "9 82 1 1 7 13 23 7 65 251 475";

struct DirectionTable {
  std::vector<std::array<std::uint32_t, 32>> v;
};

const DirectionTable& Table() {
  static const DirectionTable table = [] {
    DirectionTable t;
    std::array<std::uint32_t, 32> first{};
    for (int k = 0; k < 32; ++k) first[k] = 1u << (31 - k);
    t.v.push_back(first);
    std::string all(kJoeKuo);
    std::size_t pos = 0;
    while (pos < all.size()) {
      std::size_t bar = all.find('|', pos);
      if (bar == std::string::npos) bar = all.size();
      std::istringstream in(all.substr(pos, bar - pos));
      pos = bar + 1;
      unsigned s = 0, a = 0;
      in >> s >> a;
      std::vector<std::uint32_t> m(s);
      for (auto& x : m) in >> x;
      assert(in && s >= 1 && s <= 31);
      std::array<std::uint32_t, 32> v{};
      for (unsigned k = 0; k < 32; ++k) {
        if (k < s) {
          v[k] = m[k] << (31 - k);
        } else {
          v[k] = v[k - s] ^ (v[k - s] >> s);
          for (unsigned i = 1; i < s; ++i) {
            if ((a >> (s - 1 - i)) & 1u) v[k] ^= v[k - i];
          }
        }
      }
      t.v.push_back(v);
    }
    return t;
  }();
  return table;
}

int LowestZeroBit(std::uint64_t i) {
  int c = 0;
  while (i & 1u) {
    i >>= 1;
    ++c;
  }
  return c;
}

// Matousek's linear matrix scrambling: output bit b (0 = most significant)
// is the parity of the input bits selected by rows[b], a mask with bit b set
// and random bits at the more significant positions (lower triangular, unit
// diagonal).
std::uint32_t ApplyLms(const std::array<std::uint32_t, 32>& rows, std::uint32_t x) {
  std::uint32_t y = 0;
  for (int b = 0; b < 32; ++b) {
    const std::uint32_t bit = static_cast<std::uint32_t>(__builtin_parity(x & rows[b]));
    y |= bit << (31 - b);
  }
  return y;
}

}  // namespace

std::size_t SobolMaxDims() { return Table().v.size(); }

std::array<std::uint32_t, 32> SobolDirections(std::size_t dim) {
  assert(dim < SobolMaxDims());
  return Table().v[dim];
}

void SobolOptions::Validate() const {
  if (runs == 0) throw InputError("Sobol: runs must be >= 1");
  if (runs > (std::size_t{1} << 32) || skip > (std::uint64_t{1} << 32) - runs) {
    throw InputError("Sobol: runs + skip must not exceed 2^32, got " + std::to_string(runs) +
                     " + " + std::to_string(skip));
  }
  if (dims == 0 || dims > SobolMaxDims()) {
    throw InputError("Sobol: dims must be in 1.." + std::to_string(SobolMaxDims()) + ", got " +
                     std::to_string(dims));
  }
}

UnitDesign Sobol(const SobolOptions& o) {
  o.Validate();
  const DirectionTable& t = Table();
  std::vector<std::array<std::uint32_t, 32>> v(t.v.begin(), t.v.begin() + o.dims);
  std::vector<std::uint32_t> x(o.dims, 0);
  if (o.scramble == SobolOptions::Scramble::kLinearMatrixShift) {
    Rng rng(Mix64(o.seed ^ 0x50b01ULL));
    for (std::size_t j = 0; j < o.dims; ++j) {
      std::array<std::uint32_t, 32> rows{};
      for (int b = 0; b < 32; ++b) {
        // Bits more significant than b (positions 31..32-b) random, bit b set.
        const std::uint32_t above = (b == 0) ? 0u : ~((1u << (32 - b)) - 1u);
        rows[b] = (static_cast<std::uint32_t>(rng.Next() >> 32) & above) | (1u << (31 - b));
      }
      for (auto& vk : v[j]) vk = ApplyLms(rows, vk);
      x[j] = static_cast<std::uint32_t>(rng.Next() >> 32);  // digital shift
    }
  }
  // Start at index `skip`: x = shift ^ XOR of v_k over the bits of gray(skip).
  const std::uint64_t g = o.skip ^ (o.skip >> 1);
  for (int k = 0; k < 32; ++k) {
    if ((g >> k) & 1u) {
      for (std::size_t j = 0; j < o.dims; ++j) x[j] ^= v[j][k];
    }
  }
  UnitDesign out(o.runs, std::vector<double>(o.dims));
  for (std::size_t i = 0; i < o.runs; ++i) {
    for (std::size_t j = 0; j < o.dims; ++j) out[i][j] = static_cast<double>(x[j]) * 0x1.0p-32;
    const int c = LowestZeroBit(o.skip + i);
    if (c < 32) {
      for (std::size_t j = 0; j < o.dims; ++j) x[j] ^= v[j][c];
    }
  }
  return out;
}

}  // namespace sprung::doe
