// Helpers shared by the element implementations (not a public header).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <string>

#include "sprung/case_file.h"
#include "sprung/csv.h"
#include "sprung/table1d.h"

namespace sprung::detail {

/// Reads a column whose name is `<base>_<unit>` (e.g. "deflection_mm") from a
/// CSV table and converts it to SI, checking the unit's dimension against
/// `si_unit`. Throws InputError naming the file and the columns present.
std::vector<double> ColumnInSi(const CsvTable& table, const std::string& base,
                               const std::string& si_unit, std::string* found_name = nullptr);

/// True if the table has a column `<base>_<something>`.
bool HasColumnBase(const CsvTable& table, const std::string& base);

/// std::tanh(x), bit for bit, without the library call where it is +-1:
/// glibc returns +-(1 - tiny), i.e. exactly +-1, for |x| >= 22 (the smooth
/// sign functions of the gas branches and the Coulomb friction are there
/// almost always in a right-hand side).
inline double SaturatingTanh(double x) {
  if (x >= 22.0) return 1.0;
  if (x <= -22.0) return -1.0;
  return std::tanh(x);
}

/// Unit direction from a case key; throws if its length is ~0.
Eigen::Vector3d UnitAxis(const CaseNode& node, const std::string& key,
                         const Eigen::Vector3d& default_axis);

}  // namespace sprung::detail
