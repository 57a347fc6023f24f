#include "sprung/force_element.h"

#include <algorithm>

#include "sprung/errors.h"
#include "sprung/model.h"

namespace sprung {

void ForceAccumulator::Reset() {
  Q_.setZero();
  suspension_force_.setZero();
}

void ForceAccumulator::AddForceAtBlockPoint(const Kinematics& k, const Eigen::Vector3d& b,
                                            const Eigen::Vector3d& force_S, bool to_shell) {
  Q_.head<3>() += force_S;
  Q_.segment<3>(3) += b.cross(k.A.transpose() * force_S);
  if (to_shell) suspension_force_ += force_S;
}

void ForceAccumulator::AddForceAtCrankPoint(const Kinematics& k, const Eigen::Vector3d& p,
                                            const Eigen::Vector3d& dp_dtheta,
                                            const Eigen::Vector3d& force_S) {
  const Eigen::Vector3d f_B = k.A.transpose() * force_S;
  Q_.head<3>() += force_S;
  Q_.segment<3>(3) += p.cross(f_B);
  Q_(6) += dp_dtheta.dot(f_B);
}

void ForceAccumulator::AddBlockMoment(const Kinematics& k, const Eigen::Vector3d& moment_S,
                                      bool /*to_shell*/) {
  Q_.segment<3>(3) += k.A.transpose() * moment_S;
}

ForceElement::ForceElement(std::string type, std::string name, int num_states)
    : type_(std::move(type)), name_(std::move(name)), num_states_(num_states) {
  SPRUNG_ASSERT(num_states_ >= 0);
}

void ForceElement::DeclareOutput(std::string name, std::string unit, OutputRole role) {
  outputs_.push_back({std::move(name), std::move(unit), role});
}

void ForceElement::InitialStates(const Model& model, std::span<double> x0) const {
  SPRUNG_ASSERT(static_cast<int>(x0.size()) == num_states_);
  std::fill(x0.begin(), x0.end(), 0.0);
  DoInitialStates(model, x0);
}

void ForceElement::AddForces(const ElementContext& ctx, std::span<const double> x,
                             ForceAccumulator& f, std::span<double> xdot) const {
  SPRUNG_ASSERT(static_cast<int>(x.size()) == num_states_);
  SPRUNG_ASSERT(xdot.empty() || static_cast<int>(xdot.size()) == num_states_);
  DoAddForces(ctx, x, f, xdot);
}

void ForceElement::Outputs(const ElementContext& ctx, std::span<const double> x,
                           std::span<double> out) const {
  SPRUNG_ASSERT(out.size() == outputs_.size());
  DoOutputs(ctx, x, out);
}

double ForceElement::PotentialEnergy(const ElementContext& ctx, std::span<const double> x) const {
  return DoPotentialEnergy(ctx, x);
}

void ForceElement::DoInitialStates(const Model&, std::span<double>) const {}
void ForceElement::DoOutputs(const ElementContext&, std::span<const double>,
                             std::span<double>) const {}
double ForceElement::DoPotentialEnergy(const ElementContext&, std::span<const double>) const {
  return 0.0;
}

void ElementRegistry::Register(Entry e) {
  SPRUNG_ASSERT(Find(e.section) == nullptr);
  entries_.push_back(std::move(e));
}

const ElementRegistry::Entry* ElementRegistry::Find(std::string_view section) const {
  for (const auto& e : entries_)
    if (e.section == section) return &e;
  return nullptr;
}

}  // namespace sprung
