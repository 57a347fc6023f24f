#include "sprung/force_element.h"

#include <algorithm>

#include "sprung/errors.h"
#include "sprung/model.h"

namespace sprung {

void ForceAccumulator::Reset() {
  Q_.setZero();
  suspension_force_.setZero();
}

ForceElement::ForceElement(std::string type, std::string name, int num_states)
    : type_(std::move(type)),
      name_(std::move(name)),
      num_states_(num_states),
      outputs_(std::make_shared<std::vector<OutputInfo>>()) {
  SPRUNG_ASSERT(num_states_ >= 0);
}

ForceElement::ForceElement(SameIdentityAs of)
    : type_(of.element.type_),
      name_(of.element.name_),
      num_states_(of.element.num_states_),
      outputs_(of.element.outputs_) {}

void ForceElement::DeclareOutput(std::string name, std::string unit, OutputRole role) {
  SPRUNG_ASSERT(outputs_.use_count() == 1);  // from the constructor of the element that owns them
  outputs_->push_back({std::move(name), std::move(unit), role});
}

void ForceElement::InitialStates(const Model& model, std::span<double> x0) const {
  SPRUNG_ASSERT(static_cast<int>(x0.size()) == num_states_);
  std::fill(x0.begin(), x0.end(), 0.0);
  DoInitialStates(model, x0);
}

void ForceElement::Outputs(const ElementContext& ctx, std::span<const double> x,
                           std::span<double> out) const {
  SPRUNG_ASSERT(out.size() == outputs_->size());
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
