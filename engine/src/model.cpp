#include "sprung/model.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "sprung/state.h"

namespace sprung {

namespace {
std::vector<std::shared_ptr<const ForceElement>> ToSharedModelElements(
    std::vector<std::unique_ptr<ForceElement>> elements) {
  std::vector<std::shared_ptr<const ForceElement>> shared;
  shared.reserve(elements.size());
  for (auto& e : elements) shared.push_back(std::move(e));
  return shared;
}
}  // namespace

Model::Model(std::string name, std::filesystem::path source, Parts parts, SimulationSettings sim,
             ResponseSettings responses, SensorSettings sensor,
             std::vector<std::unique_ptr<ForceElement>> elements,
             std::shared_ptr<const PrescribedDrive> drive)
    : Model(std::move(name), std::move(source), std::move(parts), sim, std::move(responses), sensor,
            ToSharedModelElements(std::move(elements)), std::move(drive)) {}

Model::Model(std::string name, std::filesystem::path source, Parts parts, SimulationSettings sim,
             ResponseSettings responses, SensorSettings sensor,
             std::vector<std::shared_ptr<const ForceElement>> elements,
             std::shared_ptr<const PrescribedDrive> drive)
    : name_(std::move(name)),
      source_(std::make_shared<const std::filesystem::path>(std::move(source))),
      parts_(std::move(parts)),
      simulation_(sim),
      responses_(std::move(responses)),
      sensor_(sensor),
      elements_(std::move(elements)),
      drive_(std::move(drive)) {
  int offset = state::kNumMechanical;
  for (const auto& e : elements_) {
    state_offsets_.push_back(offset);
    offset += e->NumStates();
  }
  num_states_ = offset;
  const CrankPart& c = parts_.crank;
  const double ecc = c.mass > 0 ? c.unbalance / c.mass : 0.0;
  crank_cg_cos_m_ = ecc * std::cos(c.unbalance_angle);
  crank_cg_sin_m_ = ecc * std::sin(c.unbalance_angle);
}

std::shared_ptr<const Model> Model::WithElements(
    std::vector<std::shared_ptr<const ForceElement>> elements) const {
  // A copy (every member as it is, the derived ones such as the crank CG
  // offset included; the path shared), then the elements and their state offsets.
  auto m = std::make_shared<Model>(*this);
  m->elements_ = std::move(elements);
  m->state_offsets_.resize(m->elements_.size());
  int offset = state::kNumMechanical;
  for (std::size_t i = 0; i < m->elements_.size(); ++i) {
    m->state_offsets_[i] = offset;
    offset += m->elements_[i]->NumStates();
  }
  m->num_states_ = offset;
  return m;
}

const ForceElement* Model::FindElementByType(std::string_view type) const {
  for (const auto& e : elements_)
    if (e->type() == type) return e.get();
  return nullptr;
}

const ForceElement* Model::FindElement(std::string_view name) const {
  for (const auto& e : elements_)
    if (e->name() == name) return e.get();
  return nullptr;
}

double Model::TotalMass() const {
  return parts_.block.mass + parts_.crank.mass + parts_.reciprocating_mass;
}

std::vector<double> Model::DiscontinuityTimes() const {
  std::vector<double> times;
  for (const auto& e : elements_)
    for (double t : e->DiscontinuityTimes())
      if (t > 0.0 && t < simulation_.t_end) times.push_back(t);
  if (drive_)
    for (double t : {drive_->t_first(), drive_->t_last()})
      if (t > 0.0 && t < simulation_.t_end) times.push_back(t);
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end(),
                          [](double a, double b) { return std::abs(a - b) < 1e-12; }),
              times.end());
  return times;
}

std::vector<double> Model::CrankAngleKinks() const {
  std::vector<double> angles;
  for (const auto& e : elements_)
    for (double a : e->CrankAngleKinks()) {
      // Into [-pi, pi) (the elements already report so; kept robust).
      double w = a - 2.0 * std::numbers::pi *
                         std::floor((a + std::numbers::pi) / (2.0 * std::numbers::pi));
      if (!(w < std::numbers::pi)) w -= 2.0 * std::numbers::pi;
      angles.push_back(w);
    }
  std::sort(angles.begin(), angles.end());
  angles.erase(std::unique(angles.begin(), angles.end(),
                           [](double a, double b) { return std::abs(a - b) < 1e-12; }),
               angles.end());
  return angles;
}

}  // namespace sprung
