#include "sprung/optim/problem.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "sprung/errors.h"

namespace sprung::optim {
namespace {

std::string Num10(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

void CheckConstraintBounds(const std::string& problem, const std::string& name, double lower,
                           double upper) {
  if (std::isnan(lower) || std::isnan(upper)) {
    throw InputError("problem '" + problem + "', constraint '" + name +
                     "': a bound is NaN; expected numbers or +-infinity");
  }
  if (lower > upper) {
    throw InputError("problem '" + problem + "', constraint '" + name + "': lower bound " +
                     Num10(lower) + " > upper bound " + Num10(upper) + "; expected lower <= upper");
  }
  if (lower == -kInf && upper == kInf) {
    throw InputError("problem '" + problem + "', constraint '" + name +
                     "': both bounds are infinite; give at least one finite bound");
  }
  if (lower == kInf || upper == -kInf) {
    throw InputError("problem '" + problem + "', constraint '" + name + "': bounds [" + Num10(lower) +
                     ", " + Num10(upper) + "] cannot be satisfied");
  }
}

}  // namespace

void FiniteDifferenceOptions::Validate() const {
  if (!(relative_step > 0.0 && relative_step < 0.1)) {
    throw InputError("finite-difference relative_step = " + Num10(relative_step) +
                     "; expected 0 < relative_step < 0.1 (e.g. 6e-6 central, 1.5e-8 forward)");
  }
  if (!(min_step > 0.0) || !std::isfinite(min_step)) {
    throw InputError("finite-difference min_step = " + Num10(min_step) +
                     "; expected a positive finite step in the variable's unit");
  }
}

std::size_t Problem::AddVariable(const Variable& v) {
  if (v.name.empty()) {
    throw InputError("problem '" + name_ + "': variable " + std::to_string(variables_.size()) +
                     " has an empty name; give every variable a unique name");
  }
  if (VariableIndex(v.name) >= 0) {
    throw InputError("problem '" + name_ + "': variable name '" + v.name +
                     "' is used twice; variable names must be unique");
  }
  if (std::isnan(v.lower) || std::isnan(v.upper) || v.lower > v.upper) {
    throw InputError("problem '" + name_ + "', variable '" + v.name + "': bounds [" + Num10(v.lower) +
                     ", " + Num10(v.upper) + "] " + v.unit + " are invalid; expected lower <= upper");
  }
  if (!std::isfinite(v.initial) || v.initial < v.lower || v.initial > v.upper) {
    throw InputError("problem '" + name_ + "', variable '" + v.name + "': initial value " +
                     Num10(v.initial) + " " + v.unit + " is outside its bounds [" + Num10(v.lower) +
                     ", " + Num10(v.upper) + "]");
  }
  if (!(v.scale > 0.0) || !std::isfinite(v.scale)) {
    throw InputError("problem '" + name_ + "', variable '" + v.name + "': scale " + Num10(v.scale) +
                     " must be a positive finite typical magnitude");
  }
  variables_.push_back(v);
  return variables_.size() - 1;
}

std::size_t Problem::AddConstraint(const Constraint& c) {
  if (c.name.empty()) {
    throw InputError("problem '" + name_ + "': constraint " + std::to_string(constraints_.size()) +
                     " has an empty name; give every constraint a unique name");
  }
  if (ConstraintIndex(c.name) >= 0) {
    throw InputError("problem '" + name_ + "': constraint name '" + c.name +
                     "' is used twice; constraint names must be unique");
  }
  CheckConstraintBounds(name_, c.name, c.lower, c.upper);
  constraints_.push_back(c);
  return constraints_.size() - 1;
}

void Problem::SetObjective(std::string name, std::string unit) {
  objective_name_ = std::move(name);
  objective_unit_ = std::move(unit);
}

void Problem::SetFiniteDifference(const FiniteDifferenceOptions& fd) {
  fd.Validate();
  fd_ = fd;
}

void Problem::SetInitial(const std::vector<double>& x) {
  if (x.size() != variables_.size()) {
    throw InputError("problem '" + name_ + "': initial point has " + std::to_string(x.size()) +
                     " values; the problem has " + std::to_string(variables_.size()) +
                     " variables");
  }
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i])) {
      throw InputError("problem '" + name_ + "', variable '" + variables_[i].name +
                       "': initial value " + Num10(x[i]) + " is not finite");
    }
    variables_[i].initial = std::clamp(x[i], variables_[i].lower, variables_[i].upper);
  }
}

void Problem::SetConstraintBounds(std::size_t j, double lower, double upper) {
  if (j >= constraints_.size()) {
    throw InputError("problem '" + name_ + "': constraint index " + std::to_string(j) +
                     " out of range; the problem has " + std::to_string(constraints_.size()) +
                     " constraints");
  }
  CheckConstraintBounds(name_, constraints_[j].name, lower, upper);
  constraints_[j].lower = lower;
  constraints_[j].upper = upper;
}

void Problem::Validate() const {
  if (variables_.empty()) {
    throw InputError("problem '" + name_ + "' has no design variables; add at least one");
  }
  if (!evaluate_) {
    throw InputError("problem '" + name_ +
                     "' has no evaluation callback; call SetEvaluate before solving");
  }
  fd_.Validate();
}

std::vector<double> Problem::InitialPoint() const {
  std::vector<double> x(variables_.size());
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = variables_[i].initial;
  return x;
}

int Problem::VariableIndex(const std::string& name) const {
  for (std::size_t i = 0; i < variables_.size(); ++i) {
    if (variables_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

int Problem::ConstraintIndex(const std::string& name) const {
  for (std::size_t j = 0; j < constraints_.size(); ++j) {
    if (constraints_[j].name == name) return static_cast<int>(j);
  }
  return -1;
}

double Problem::Violation(const std::vector<double>& g) const {
  SPRUNG_ASSERT(g.size() == constraints_.size());
  double v = 0.0;
  for (std::size_t j = 0; j < constraints_.size() && j < g.size(); ++j) {
    if (std::isnan(g[j])) return kInf;
    v = std::max(v, constraints_[j].lower - g[j]);
    v = std::max(v, g[j] - constraints_[j].upper);
  }
  return v;
}

}  // namespace sprung::optim
