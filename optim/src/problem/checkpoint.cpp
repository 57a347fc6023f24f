#include "sprung/optim/checkpoint.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sprung/atomic_file.h"
#include "sprung/errors.h"

namespace sprung::optim {
namespace {

using nlohmann::json;

json JsonNum(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}

json Vec(const std::vector<double>& v) {
  json a = json::array();
  for (double d : v) a.push_back(JsonNum(d));
  return a;
}

struct Reader {
  std::string source;

  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    throw InputError("checkpoint " + source + ": key '" + key + "' " + what +
                     "; delete the file to start afresh");
  }
  const json& At(const json& j, const std::string& key, const std::string& path) const {
    if (!j.is_object() || !j.contains(key)) Fail(path + key, "is missing");
    return j.at(key);
  }
  double Double(const json& j, const std::string& path) const {
    if (j.is_number()) return j.get<double>();
    if (j.is_string()) {
      const std::string s = j.get<std::string>();
      if (s == "nan") return std::nan("");
      if (s == "inf") return kInf;
      if (s == "-inf") return -kInf;
    }
    Fail(path, "is not a number (got " + j.dump() + ")");
  }
  double Double(const json& j, const std::string& key, const std::string& path) const {
    return Double(At(j, key, path), path + key);
  }
  int Int(const json& j, const std::string& key, const std::string& path) const {
    const json& v = At(j, key, path);
    if (!v.is_number_integer()) Fail(path + key, "is not an integer (got " + v.dump() + ")");
    return v.get<int>();
  }
  std::string String(const json& j, const std::string& key, const std::string& path) const {
    const json& v = At(j, key, path);
    if (!v.is_string()) Fail(path + key, "is not a string (got " + v.dump() + ")");
    return v.get<std::string>();
  }
  bool Bool(const json& j, const std::string& key, const std::string& path) const {
    const json& v = At(j, key, path);
    if (!v.is_boolean()) Fail(path + key, "is not true/false (got " + v.dump() + ")");
    return v.get<bool>();
  }
  std::vector<double> Vector(const json& j, const std::string& key, const std::string& path) const {
    const json& v = At(j, key, path);
    if (!v.is_array()) Fail(path + key, "is not an array");
    std::vector<double> out;
    out.reserve(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
      out.push_back(Double(v[i], path + key + "[" + std::to_string(i) + "]"));
    }
    return out;
  }
  const json& Array(const json& j, const std::string& key, const std::string& path) const {
    const json& v = At(j, key, path);
    if (!v.is_array()) Fail(path + key, "is not an array");
    return v;
  }
};

json EvaluationJson(const CachedEvaluation& e) {
  return json{{"x", Vec(e.x)},
              {"f", JsonNum(e.evaluation.f)},
              {"g", Vec(e.evaluation.g)},
              {"ok", e.evaluation.ok},
              {"message", e.evaluation.message}};
}

CachedEvaluation ReadEvaluation(const Reader& r, const json& j, const std::string& path) {
  CachedEvaluation e;
  e.x = r.Vector(j, "x", path);
  e.evaluation.f = r.Double(j, "f", path);
  e.evaluation.g = r.Vector(j, "g", path);
  e.evaluation.ok = r.Bool(j, "ok", path);
  e.evaluation.message = r.String(j, "message", path);
  return e;
}

std::string Text(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

}  // namespace

std::string CheckpointToJson(const Checkpoint& cp) {
  json vars = json::array();
  for (const auto& v : cp.variables) {
    vars.push_back({{"name", v.name},
                    {"lower", JsonNum(v.lower)},
                    {"upper", JsonNum(v.upper)},
                    {"initial", JsonNum(v.initial)},
                    {"scale", JsonNum(v.scale)}});
  }
  json cons = json::array();
  for (const auto& c : cp.constraints) {
    cons.push_back({{"name", c.name}, {"lower", JsonNum(c.lower)}, {"upper", JsonNum(c.upper)}});
  }
  json evals = json::array();
  for (const auto& e : cp.evaluations) evals.push_back(EvaluationJson(e));
  json grads = json::array();
  for (const auto& g : cp.gradients) {
    grads.push_back({{"x", Vec(g.x)},
                     {"ok", g.ok},
                     {"grad_f", Vec(g.grad_f)},
                     {"jac_g", Vec(g.jac_g)},
                     {"message", g.message}});
  }
  json hist = json::array();
  for (const auto& h : cp.history) {
    hist.push_back({{"iteration", h.iteration},
                    {"n_evaluations", h.n_evaluations},
                    {"f", JsonNum(h.f)},
                    {"violation", JsonNum(h.violation)},
                    {"elapsed_s", JsonNum(h.elapsed_s)}});
  }
  json best = nullptr;
  if (cp.has_best_feasible) {
    best = {{"x", Vec(cp.best_feasible.x)},
            {"f", JsonNum(cp.best_feasible.evaluation.f)},
            {"g", Vec(cp.best_feasible.evaluation.g)}};
  }
  json j = {{"format", "sprung.optim.checkpoint"},
            {"version", 1},
            {"problem",
             {{"name", cp.problem_name},
              {"solver", cp.solver},
              {"variables", vars},
              {"constraints", cons}}},
            {"iteration", cp.iteration},
            {"x", Vec(cp.x)},
            {"f", JsonNum(cp.f)},
            {"violation", JsonNum(cp.violation)},
            {"elapsed_s", JsonNum(cp.elapsed_s)},
            {"n_evaluations", cp.n_evaluations},
            {"best_feasible", best},
            {"evaluations", evals},
            {"gradients", grads},
            {"history", hist}};
  return j.dump(1) + "\n";
}

Checkpoint CheckpointFromJson(const std::string& text, const std::filesystem::path& source) {
  Reader r{source.string()};
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError("checkpoint " + source.string() + " is not valid JSON (" + e.what() +
                     "); delete the file to start afresh");
  }
  if (r.String(j, "format", "") != "sprung.optim.checkpoint") {
    r.Fail("format", "is not \"sprung.optim.checkpoint\"");
  }
  if (r.Int(j, "version", "") != 1) r.Fail("version", "is not 1 (the only version known)");
  Checkpoint cp;
  const json& p = r.At(j, "problem", "");
  cp.problem_name = r.String(p, "name", "problem.");
  cp.solver = r.String(p, "solver", "problem.");
  const json& vars = r.Array(p, "variables", "problem.");
  for (std::size_t i = 0; i < vars.size(); ++i) {
    const std::string path = "problem.variables[" + std::to_string(i) + "].";
    Variable v;
    v.name = r.String(vars[i], "name", path);
    v.lower = r.Double(vars[i], "lower", path);
    v.upper = r.Double(vars[i], "upper", path);
    v.initial = r.Double(vars[i], "initial", path);
    v.scale = r.Double(vars[i], "scale", path);
    cp.variables.push_back(v);
  }
  const json& cons = r.Array(p, "constraints", "problem.");
  for (std::size_t k = 0; k < cons.size(); ++k) {
    const std::string path = "problem.constraints[" + std::to_string(k) + "].";
    Constraint c;
    c.name = r.String(cons[k], "name", path);
    c.lower = r.Double(cons[k], "lower", path);
    c.upper = r.Double(cons[k], "upper", path);
    cp.constraints.push_back(c);
  }
  cp.iteration = r.Int(j, "iteration", "");
  cp.x = r.Vector(j, "x", "");
  cp.f = r.Double(j, "f", "");
  cp.violation = r.Double(j, "violation", "");
  cp.elapsed_s = r.Double(j, "elapsed_s", "");
  cp.n_evaluations = r.Int(j, "n_evaluations", "");
  const json& best = r.At(j, "best_feasible", "");
  if (!best.is_null()) {
    cp.has_best_feasible = true;
    cp.best_feasible.x = r.Vector(best, "x", "best_feasible.");
    cp.best_feasible.evaluation.f = r.Double(best, "f", "best_feasible.");
    cp.best_feasible.evaluation.g = r.Vector(best, "g", "best_feasible.");
  }
  const json& evals = r.Array(j, "evaluations", "");
  for (std::size_t k = 0; k < evals.size(); ++k) {
    cp.evaluations.push_back(
        ReadEvaluation(r, evals[k], "evaluations[" + std::to_string(k) + "]."));
  }
  const json& grads = r.Array(j, "gradients", "");
  for (std::size_t k = 0; k < grads.size(); ++k) {
    const std::string path = "gradients[" + std::to_string(k) + "].";
    CachedGradient g;
    g.x = r.Vector(grads[k], "x", path);
    g.ok = r.Bool(grads[k], "ok", path);
    g.grad_f = r.Vector(grads[k], "grad_f", path);
    g.jac_g = r.Vector(grads[k], "jac_g", path);
    g.message = r.String(grads[k], "message", path);
    cp.gradients.push_back(std::move(g));
  }
  const json& hist = r.Array(j, "history", "");
  for (std::size_t k = 0; k < hist.size(); ++k) {
    const std::string path = "history[" + std::to_string(k) + "].";
    HistoryEntry h;
    h.iteration = r.Int(hist[k], "iteration", path);
    h.n_evaluations = r.Int(hist[k], "n_evaluations", path);
    h.f = r.Double(hist[k], "f", path);
    h.violation = r.Double(hist[k], "violation", path);
    h.elapsed_s = r.Double(hist[k], "elapsed_s", path);
    cp.history.push_back(h);
  }
  return cp;
}

void WriteCheckpoint(const std::filesystem::path& path, const Checkpoint& cp) {
  WriteFileAtomic(path, CheckpointToJson(cp));
}

Checkpoint ReadCheckpoint(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InputError("checkpoint " + path.string() + " cannot be opened for reading");
  }
  std::ostringstream s;
  s << in.rdbuf();
  return CheckpointFromJson(s.str(), path);
}

void CheckCheckpointMatches(const Checkpoint& cp, const Problem& problem, const std::string& solver,
                            const std::filesystem::path& path) {
  const std::string head = "checkpoint " + path.string() + " was written for a different run: ";
  const std::string tail = "; delete the file or choose another checkpoint_path";
  if (cp.solver != solver) {
    throw InputError(head + "solver '" + cp.solver + "' there, '" + solver + "' here" + tail);
  }
  if (cp.problem_name != problem.name()) {
    throw InputError(head + "problem '" + cp.problem_name + "' there, '" + problem.name() +
                     "' here" + tail);
  }
  if (cp.variables.size() != problem.n()) {
    throw InputError(head + std::to_string(cp.variables.size()) + " variables there, " +
                     std::to_string(problem.n()) + " here" + tail);
  }
  if (cp.constraints.size() != problem.m()) {
    throw InputError(head + std::to_string(cp.constraints.size()) + " constraints there, " +
                     std::to_string(problem.m()) + " here" + tail);
  }
  auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
  for (std::size_t i = 0; i < problem.n(); ++i) {
    const Variable& a = cp.variables[i];
    const Variable& b = problem.variables()[i];
    const std::string where = "variable " + std::to_string(i) + " ('" + b.name + "') ";
    if (a.name != b.name) {
      throw InputError(head + "variable " + std::to_string(i) + " is '" + a.name + "' there, '" +
                       b.name + "' here" + tail);
    }
    if (!same(a.lower, b.lower) || !same(a.upper, b.upper)) {
      throw InputError(head + where + "has bounds [" + Text(a.lower) + ", " + Text(a.upper) +
                       "] there, [" + Text(b.lower) + ", " + Text(b.upper) + "] here" + tail);
    }
    if (!same(a.initial, b.initial)) {
      throw InputError(head + where + "starts at " + Text(a.initial) + " there, " +
                       Text(b.initial) + " here" + tail);
    }
    if (!same(a.scale, b.scale)) {
      throw InputError(head + where + "has scale " + Text(a.scale) + " there, " + Text(b.scale) +
                       " here" + tail);
    }
  }
  for (std::size_t k = 0; k < problem.m(); ++k) {
    const Constraint& a = cp.constraints[k];
    const Constraint& b = problem.constraints()[k];
    if (a.name != b.name) {
      throw InputError(head + "constraint " + std::to_string(k) + " is '" + a.name + "' there, '" +
                       b.name + "' here" + tail);
    }
    if (!same(a.lower, b.lower) || !same(a.upper, b.upper)) {
      throw InputError(head + "constraint '" + b.name + "' has bounds [" + Text(a.lower) + ", " +
                       Text(a.upper) + "] there, [" + Text(b.lower) + ", " + Text(b.upper) +
                       "] here" + tail);
    }
  }
}

}  // namespace sprung::optim
