// doe::MakeUnitDesign: the samplers by name as `sprung sweep` chooses them
// (sizes, the unit cube, Latin-hypercube strata, seeds, factorial levels,
// Morris levels) and the messages for an unknown sampler or missing runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "sprung/doe/design.h"
#include "sprung/errors.h"

namespace sprung::doe {
namespace {

DesignOptions With(const std::string& sampler, std::size_t runs, std::uint64_t seed = 1) {
  DesignOptions o;
  o.sampler = sampler;
  o.runs = runs;
  o.seed = seed;
  return o;
}

TEST(MakeUnitDesign, LatinHypercubeFillsEveryStratumOnceAndFollowsTheSeed) {
  for (const char* s : {"lhs", "maximin"}) {
    const UnitDesign d = MakeUnitDesign(With(s, 10, 7), 3);
    ASSERT_EQ(d.size(), 10u) << s;
    for (std::size_t j = 0; j < 3; ++j) {
      std::set<int> strata;
      for (const auto& row : d) {
        ASSERT_EQ(row.size(), 3u);
        ASSERT_GE(row[j], 0.0);
        ASSERT_LT(row[j], 1.0);
        strata.insert(static_cast<int>(std::floor(row[j] * 10)));
      }
      EXPECT_EQ(strata.size(), 10u) << s << " factor " << j;
    }
    EXPECT_EQ(d, MakeUnitDesign(With(s, 10, 7), 3)) << s;
    EXPECT_NE(d, MakeUnitDesign(With(s, 10, 8), 3)) << s;
  }
}

TEST(MakeUnitDesign, SizesOfTheOtherSamplers) {
  EXPECT_EQ(MakeUnitDesign(With("sobol", 16), 4).size(), 16u);
  DesignOptions f = With("factorial", 0);
  f.levels = 3;
  const UnitDesign full = MakeUnitDesign(f, 2);
  ASSERT_EQ(full.size(), 9u);  // 3^2
  std::set<double> levels;
  for (const auto& row : full) levels.insert(row[0]);
  EXPECT_EQ(levels.size(), 3u);
  // Central composite of 2 factors: 4 corners, 4 axial points, at least one centre.
  EXPECT_GE(MakeUnitDesign(With("ccd", 0), 2).size(), 9u);
  // Saltelli with N base runs of d factors: N (d + 2) points.
  EXPECT_EQ(MakeUnitDesign(With("saltelli", 8), 3).size(), 8u * 5u);
  // Morris with r trajectories of d factors: r (d + 1) points.
  EXPECT_EQ(MakeUnitDesign(With("morris", 5), 3).size(), 5u * 4u);
}

TEST(MakeUnitDesign, UnknownSamplerAndMissingRunsAreRefused) {
  try {
    MakeUnitDesign(With("halton", 10), 2);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("expected one of lhs, maximin, sobol"), std::string::npos);
  }
  for (const char* s : {"lhs", "maximin", "sobol", "saltelli", "morris"}) {
    try {
      MakeUnitDesign(With(s, 0), 2);
      FAIL() << s;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--runs is required"), std::string::npos) << s;
    }
  }
  EXPECT_NO_THROW(MakeUnitDesign(With("factorial", 0), 2));
}

}  // namespace
}  // namespace sprung::doe
