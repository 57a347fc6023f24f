// The samplers by name (design.h).
#include "sprung/doe/design.h"

#include "sprung/errors.h"

namespace sprung::doe {

void DesignOptions::Validate() const {
  const std::string& s = sampler;
  if (s != "lhs" && s != "maximin" && s != "sobol" && s != "factorial" && s != "ccd" &&
      s != "saltelli" && s != "morris")
    throw InputError("--sampler '" + s +
                     "': expected one of lhs, maximin, sobol, factorial, ccd, saltelli, morris");
  if (runs == 0 && s != "factorial" && s != "ccd")
    throw InputError("--runs is required for sampler '" + s + "'");
}

UnitDesign MakeUnitDesign(const DesignOptions& a, std::size_t dims) {
  a.Validate();
  const std::string& s = a.sampler;
  const std::size_t n = a.runs;
  if (s == "lhs" || s == "maximin") {
    LhsOptions o;
    o.runs = n;
    o.dims = dims;
    o.seed = a.seed;
    o.criterion = s == "lhs" ? LhsOptions::Criterion::kRandom
                             : LhsOptions::Criterion::kMaximin;
    if (o.criterion == LhsOptions::Criterion::kMaximin && n > o.max_runs_maximin)
      o.criterion = LhsOptions::Criterion::kRandom;
    return LatinHypercube(o);
  }
  if (s == "sobol") {
    SobolOptions o;
    o.runs = n;
    o.dims = dims;
    o.seed = a.seed;
    o.scramble = SobolOptions::Scramble::kLinearMatrixShift;
    return Sobol(o);
  }
  if (s == "factorial") return FullFactorial(std::vector<std::size_t>(dims, a.levels));
  if (s == "ccd") {
    CcdOptions o;
    o.dims = dims;
    return CentralComposite(o);
  }
  if (s == "saltelli") {
    SaltelliOptions o;
    o.dims = dims;
    o.base_runs = n;
    o.seed = a.seed;
    return Saltelli(o);
  }
  if (s == "morris") {
    MorrisOptions o;
    o.dims = dims;
    o.trajectories = n;
    o.levels = a.levels % 2 == 0 ? a.levels : 4;
    o.seed = a.seed;
    return Morris(o);
  }
  SPRUNG_ASSERT(false && "sampler checked by Validate");
  return {};
}

}  // namespace sprung::doe
