// Force-deflection laws of the helical springs (model.md section 4).
#pragma once

#include <string>

#include "sprung/case_file.h"
#include "sprung/table1d.h"

namespace sprung::detail {

/// f(x) for a deflection x (m), in N, and the deflection-dependent damping.
struct ForceLaw {
  enum class Type { kLinear, kExponential, kTable };
  Type type = Type::kLinear;
  double k = 0.0;                 ///< linear stiffness, N/m
  double k0 = 0.0, kB = 0.0;      ///< exponential: stiffness at 0 and at xB, N/m
  double xB = 1.0;                ///< exponential: reference deflection, m
  double d0 = -1.0, dB = -1.0;    ///< exponential damping at 0 and xB, N s/m (<0: constant)
  Table1D table;                  ///< force (N) against deflection (m)

  /// Force, N (odd in x for linear/exponential; the table as given).
  /// The linear law inline (the common case, in every right-hand side).
  double Force(double x) const { return type == Type::kLinear ? k * x : NonlinearForce(x); }
  /// Damping coefficient at deflection x, N s/m; `constant` if the law has none.
  double Damping(double x, double constant) const {
    return type == Type::kExponential ? ExponentialDamping(x, constant) : constant;
  }
  /// Stored energy integral of Force from 0 to x, J.
  double Energy(double x) const;
  std::string Describe() const;

 private:
  double NonlinearForce(double x) const;
  double ExponentialDamping(double x, double constant) const;
};

/// Range of a linear law's stiffness k, N/m (ReadForceLaw, SetLinearStiffness).
inline constexpr double kLinearStiffnessMin = 0.0, kLinearStiffnessMax = 1e9;

/// Reads a law from an inline table { type = "linear", k = "5 N/mm" } etc.
ForceLaw ReadForceLaw(const CaseNode& node);

/// The key "k" of a linear law set to `k` (N/m) as ReadForceLaw reads it
/// (a run's patch, element_patch.h): false, law unchanged, when the law is
/// not linear or k is out of range.
bool SetLinearStiffness(ForceLaw& law, double k);

}  // namespace sprung::detail
