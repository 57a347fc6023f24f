// Ipopt back-end: a TNLP over the Evaluator. No exception leaves a TNLP
// callback: failures of the model return false (Ipopt backtracks), hook and
// IO exceptions are stored and rethrown after OptimizeTNLP returns.
#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <cmath>
#include <exception>

#include "adapters.h"
#include "run_context.h"
#include "sprung/errors.h"

namespace sprung::optim::internal {
namespace {

using Ipopt::Index;
using Ipopt::Number;

constexpr double kIpoptInf = 2e19;  // beyond nlp_{lower,upper}_bound_inf = -+1e19

double ToIpoptBound(double b) {
  if (b == kInf) return kIpoptInf;
  if (b == -kInf) return -kIpoptInf;
  return b;
}

class SprungTnlp : public Ipopt::TNLP {
 public:
  explicit SprungTnlp(RunContext& ctx)
      : ctx_(ctx),
        n_(ctx.problem().n()),
        m_(ctx.problem().m()),
        last_x_(ctx.problem().InitialPoint()) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = static_cast<Index>(n_);
    m = static_cast<Index>(m_);
    nnz_jac_g = static_cast<Index>(n_ * m_);
    nnz_h_lag = 0;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    const auto& vars = ctx_.problem().variables();
    for (std::size_t i = 0; i < n_; ++i) {
      x_l[i] = ToIpoptBound(vars[i].lower / ctx_.scale()[i]);
      x_u[i] = ToIpoptBound(vars[i].upper / ctx_.scale()[i]);
    }
    const auto& cons = ctx_.problem().constraints();
    for (std::size_t j = 0; j < m_; ++j) {
      g_l[j] = ToIpoptBound(cons[j].lower);
      g_u[j] = ToIpoptBound(cons[j].upper);
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L, Number* z_U,
                          Index m, bool init_lambda, Number* lambda) override {
    if (init_z || init_lambda) return false;  // no multiplier warm start
    if (init_x) ctx_.ToSolver(ctx_.problem().InitialPoint(), x);
    return true;
  }

  bool eval_f(Index n, const Number* y, bool new_x, Number& obj_value) override {
    try {
      if (ctx_.stopping()) return false;
      std::vector<double> x = ctx_.ToUser(y);
      Evaluation e = ctx_.evaluator().Evaluate(x);
      if (!e.ok) return false;
      last_x_ = std::move(x);  // the iterate Ipopt accepts was evaluated successfully
      obj_value = e.f;
      return true;
    } catch (...) {
      ctx_.StoreException(std::current_exception());
      return false;
    }
  }

  bool eval_g(Index n, const Number* y, bool new_x, Index m, Number* g) override {
    try {
      if (ctx_.stopping()) return false;
      Evaluation e = ctx_.evaluator().Evaluate(ctx_.ToUser(y));
      if (!e.ok) return false;
      for (std::size_t j = 0; j < m_; ++j) g[j] = e.g[j];
      return true;
    } catch (...) {
      ctx_.StoreException(std::current_exception());
      return false;
    }
  }

  bool eval_grad_f(Index n, const Number* y, bool new_x, Number* grad_f) override {
    try {
      if (ctx_.stopping()) return false;
      if (!Gradient(y)) return false;
      for (std::size_t i = 0; i < n_; ++i) grad_f[i] = grad_[i] * ctx_.scale()[i];
      return true;
    } catch (...) {
      ctx_.StoreException(std::current_exception());
      return false;
    }
  }

  bool eval_jac_g(Index n, const Number* y, bool new_x, Index m, Index nele_jac, Index* i_row,
                  Index* j_col, Number* values) override {
    try {
      if (values == nullptr) {
        for (std::size_t j = 0; j < m_; ++j) {
          for (std::size_t i = 0; i < n_; ++i) {
            i_row[j * n_ + i] = static_cast<Index>(j);
            j_col[j * n_ + i] = static_cast<Index>(i);
          }
        }
        return true;
      }
      if (ctx_.stopping()) return false;
      if (!Gradient(y)) return false;
      for (std::size_t j = 0; j < m_; ++j) {
        for (std::size_t i = 0; i < n_; ++i) {
          values[j * n_ + i] = jac_[j * n_ + i] * ctx_.scale()[i];
        }
      }
      return true;
    } catch (...) {
      ctx_.StoreException(std::current_exception());
      return false;
    }
  }

  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number obj_value, Number inf_pr,
                             Number inf_du, Number mu, Number d_norm, Number regularization_size,
                             Number alpha_du, Number alpha_pr, Index ls_trials,
                             const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    try {
      Evaluation e;
      double violation = inf_pr;
      double f = obj_value;
      if (ctx_.evaluator().Cached(last_x_, &e) && e.ok) {
        violation = ctx_.problem().Violation(e.g);
        if (mode == Ipopt::RegularMode) f = e.f;
      }
      return ctx_.OnIteration(static_cast<int>(iter), last_x_, f, violation);
    } catch (...) {
      ctx_.StoreException(std::current_exception());
      return false;
    }
  }

  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* y, const Number* z_l,
                         const Number* z_u, Index m, const Number* g, const Number* lambda,
                         Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    finalized_ = true;
    x_final_ = ctx_.ToUser(y);
    z_lower_.assign(n_, 0.0);
    z_upper_.assign(n_, 0.0);
    lambda_.assign(m_, 0.0);
    // y = x / s: dL/dx = dL/dy / s, so bound multipliers scale by 1 / s.
    for (std::size_t i = 0; i < n_; ++i) {
      if (z_l) z_lower_[i] = z_l[i] / ctx_.scale()[i];
      if (z_u) z_upper_[i] = z_u[i] / ctx_.scale()[i];
    }
    for (std::size_t j = 0; j < m_; ++j) {
      if (lambda) lambda_[j] = lambda[j];
    }
  }

  bool finalized() const { return finalized_; }
  const std::vector<double>& x_final() const { return finalized_ ? x_final_ : last_x_; }
  std::vector<double> lambda_;
  std::vector<double> z_lower_;
  std::vector<double> z_upper_;

 private:
  bool Gradient(const Number* y) {
    std::vector<double> x = ctx_.ToUser(y);
    if (x == grad_x_ && grad_ok_) return true;
    grad_ok_ = ctx_.evaluator().Gradient(x, grad_, jac_);
    grad_x_ = std::move(x);
    return grad_ok_;
  }

  RunContext& ctx_;
  std::size_t n_;
  std::size_t m_;
  std::vector<double> last_x_;
  std::vector<double> grad_x_;
  bool grad_ok_ = false;
  std::vector<double> grad_;
  std::vector<double> jac_;
  bool finalized_ = false;
  std::vector<double> x_final_;
};

Status MapStatus(Ipopt::ApplicationReturnStatus s, std::string* message) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      *message = "Ipopt: optimal solution found";
      return Status::kSuccess;
    case Ipopt::Solved_To_Acceptable_Level:
      *message = "Ipopt: solved to the acceptable level only";
      return Status::kAcceptable;
    case Ipopt::Feasible_Point_Found:
      *message = "Ipopt: feasible point found (square problem)";
      return Status::kSuccess;
    case Ipopt::Infeasible_Problem_Detected:
      *message =
          "Ipopt: converged to a point of local infeasibility; the constraints may be "
          "inconsistent";
      return Status::kInfeasible;
    case Ipopt::Search_Direction_Becomes_Too_Small:
      *message = "Ipopt: search direction became too small";
      return Status::kSolverFailed;
    case Ipopt::Diverging_Iterates:
      *message = "Ipopt: iterates diverge (unbounded problem?)";
      return Status::kSolverFailed;
    case Ipopt::User_Requested_Stop:
      *message = "Ipopt: stopped by the intermediate callback";
      return Status::kStoppedByRequest;
    case Ipopt::Maximum_Iterations_Exceeded:
      *message = "Ipopt: iteration limit (max_iterations) reached";
      return Status::kMaxIterations;
    case Ipopt::Maximum_CpuTime_Exceeded:
      *message = "Ipopt: CPU time limit (max_cpu_time_s) reached";
      return Status::kTimeBudgetReached;
    case Ipopt::Restoration_Failed:
      *message = "Ipopt: restoration phase failed";
      return Status::kSolverFailed;
    case Ipopt::Error_In_Step_Computation:
      *message = "Ipopt: error in step computation";
      return Status::kSolverFailed;
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      *message = "Ipopt: not enough degrees of freedom (too many equality constraints)";
      return Status::kSolverFailed;
    case Ipopt::Invalid_Problem_Definition:
      *message = "Ipopt: invalid problem definition";
      return Status::kSolverFailed;
    case Ipopt::Invalid_Option:
      *message = "Ipopt: invalid option";
      return Status::kSolverFailed;
    case Ipopt::Invalid_Number_Detected:
      *message = "Ipopt: invalid number (NaN/inf) or failed evaluation detected";
      return Status::kSolverFailed;
    default:
      *message = "Ipopt: internal error (return code " + std::to_string(static_cast<int>(s)) + ")";
      return Status::kSolverFailed;
  }
}

}  // namespace

Result SolveIpopt(const Problem& problem, const SolverOptions& options) {
  RunContext ctx(problem, options, "ipopt");
  const std::vector<double> x0 = problem.InitialPoint();
  if (std::optional<Result> failed = ctx.EvaluateInitialPoint(x0)) return std::move(*failed);

  Ipopt::SmartPtr<SprungTnlp> tnlp = new SprungTnlp(ctx);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->RethrowNonIpoptException(false);
  auto opts = app->Options();
  bool ok = true;
  ok = ok && opts->SetNumericValue("tol", options.tol);
  ok = ok && opts->SetNumericValue("constr_viol_tol", options.constraint_tol);
  ok = ok && opts->SetIntegerValue("max_iter", options.max_iterations);
  ok = ok && opts->SetNumericValue("max_cpu_time", options.max_cpu_time_s);
  ok = ok && opts->SetStringValue("hessian_approximation", options.hessian_approximation);
  ok = ok && opts->SetIntegerValue("print_level", options.print_level);
  ok = ok && opts->SetStringValue("sb", "yes");
  // Ipopt relaxes every bound by bound_relax_factor * max(1, |bound|)
  // (default 1e-8); keep that below a tenth of constraint_tol so a converged
  // design passes our feasibility test.
  double max_bound = 1.0;
  for (const Constraint& c : problem.constraints()) {
    if (std::isfinite(c.lower)) max_bound = std::max(max_bound, std::abs(c.lower));
    if (std::isfinite(c.upper)) max_bound = std::max(max_bound, std::abs(c.upper));
  }
  for (const Variable& v : problem.variables()) {
    if (std::isfinite(v.lower)) max_bound = std::max(max_bound, std::abs(v.lower / v.scale));
    if (std::isfinite(v.upper)) max_bound = std::max(max_bound, std::abs(v.upper / v.scale));
  }
  ok = ok && opts->SetNumericValue("bound_relax_factor",
                                   std::min(1e-8, 0.1 * options.constraint_tol / max_bound));
  if (!ok) {
    throw InputError(
        "Ipopt rejected an option derived from SolverOptions (tol, constraint_tol, "
        "max_iterations, max_cpu_time_s, hessian_approximation, print_level)");
  }
  Ipopt::ApplicationReturnStatus init = app->Initialize("");
  if (init != Ipopt::Solve_Succeeded) {
    return ctx.Finish(
        Status::kSolverFailed,
        "Ipopt failed to initialise (code " + std::to_string(static_cast<int>(init)) + ")", x0, {},
        {}, {});
  }
  Ipopt::ApplicationReturnStatus s = app->OptimizeTNLP(tnlp);
  std::string message;
  Status status = MapStatus(s, &message);
  std::vector<double> lambda, zl, zu;
  if (tnlp->finalized() && Converged(status)) {
    lambda = tnlp->lambda_;
    zl = tnlp->z_lower_;
    zu = tnlp->z_upper_;
  }
  const std::vector<double> x_final = tnlp->x_final();
  Result r = ctx.Finish(status, message, x_final, lambda, zl, zu);
  r.n_iterations = std::max(r.n_iterations, ctx.iterations());
  ctx.RethrowIfAny();
  return r;
}

}  // namespace sprung::optim::internal
