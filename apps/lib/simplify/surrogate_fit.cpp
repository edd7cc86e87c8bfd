#include "apps/lib/simplify/surrogate_fit.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>
#include <ceres/ceres.h>

namespace st {

namespace {

// r = features . c - target, whose Jacobian is the feature row itself.
class LinearResidual final : public ceres::CostFunction {
 public:
  LinearResidual(const double* features, int count, double target) : features_(features), target_(target) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(count);
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const int count = parameter_block_sizes()[0];
    double r = -target_;
    for (int k = 0; k < count; ++k) r += features_[k] * parameters[0][k];
    residuals[0] = r;
    if (jacobians && jacobians[0]) std::copy(features_, features_ + count, jacobians[0]);
    return true;
  }

 private:
  const double* features_;
  double target_;
};

// The robust scale of residuals: 1.4826 times their median absolute value.
double robust_sigma(std::vector<double> r) {
  if (r.empty()) return 0;
  for (double& v : r) v = std::abs(v);
  std::nth_element(r.begin(), r.begin() + long(r.size() / 2), r.end());
  return 1.4826 * r[r.size() / 2];
}

// Minimises a robust sum of (features_i . c - y_i) from the ordinary least-squares
// solution: first with a Huber loss (convex, so it cannot go astray from there), then twice
// with a Cauchy loss, which ignores gross outliers where Huber only bounds their pull, each
// time at the scale of the residuals the previous round left.
std::vector<double> robust_linear_fit(const Eigen::MatrixXd& features, const Eigen::VectorXd& y, int max_iterations) {
  const int count = int(features.cols());
  const Eigen::VectorXd start = features.colPivHouseholderQr().solve(y);
  std::vector<double> c(start.data(), start.data() + count);
  // Row-major copy: each residual reads its own contiguous feature row.
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows = features;
  for (int round = 0; round < 3; ++round) {
    const Eigen::VectorXd residual = features * Eigen::Map<const Eigen::VectorXd>(c.data(), count) - y;
    const double sigma = robust_sigma(std::vector<double>(residual.data(), residual.data() + residual.size()));
    if (!(sigma > 1e-12 * (1 + y.cwiseAbs().maxCoeff())) || !std::isfinite(sigma)) break;  // exact: nothing to down-weight
    ceres::Problem::Options problem_options;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    ceres::HuberLoss huber(1.345 * sigma);
    ceres::CauchyLoss cauchy(2.385 * sigma);
    ceres::LossFunction* loss = round == 0 ? static_cast<ceres::LossFunction*>(&huber) : &cauchy;
    for (Eigen::Index i = 0; i < rows.rows(); ++i)
      problem.AddResidualBlock(new LinearResidual(rows.row(i).data(), count, y[i]), loss, c.data());
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = max_iterations;
    options.logging_type = ceres::SILENT;
    options.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
  }
  return c;
}

}  // namespace

FitResult fit_polynomial(std::span<const double> x, std::span<const double> y, const std::vector<uint32_t>& inputs,
                         const FitOptions& options) {
  const size_t d = inputs.size();
  const size_t count = y.size();
  if (x.size() != count * d) throw std::invalid_argument("fit_polynomial: one row of inputs per sample");
  Polynomial p;
  p.inputs = inputs;
  p.terms = Polynomial::all_terms(d, options.degree);
  if (count < p.terms.size()) throw std::invalid_argument("fit_polynomial: fewer samples than terms");
  p.offset.assign(d, 0);
  p.scale.assign(d, 1);
  for (size_t j = 0; j < d; ++j) {
    double mean = 0, var = 0;
    for (size_t i = 0; i < count; ++i) mean += x[i * d + j];
    mean /= double(count);
    for (size_t i = 0; i < count; ++i) var += (x[i * d + j] - mean) * (x[i * d + j] - mean);
    const double sd = std::sqrt(var / double(count));
    p.offset[j] = mean;
    p.scale[j] = sd > 0 ? 1 / sd : 1;
  }
  Eigen::MatrixXd features(Eigen::Index(count), Eigen::Index(p.terms.size()));
  Eigen::VectorXd target(static_cast<Eigen::Index>(count));
  for (size_t i = 0; i < count; ++i) {
    target[Eigen::Index(i)] = y[i];
    for (size_t k = 0; k < p.terms.size(); ++k) {
      double f = 1;
      for (size_t j = 0; j < d; ++j)
        for (int e = 0; e < p.terms[k][j]; ++e) f *= (x[i * d + j] - p.offset[j]) * p.scale[j];
      features(Eigen::Index(i), Eigen::Index(k)) = f;
    }
  }
  p.coefficients = robust_linear_fit(features, target, options.max_iterations);
  FitResult result;
  const Eigen::VectorXd c = Eigen::Map<const Eigen::VectorXd>(p.coefficients.data(), Eigen::Index(p.coefficients.size()));
  result.rms_error = std::sqrt((features * c - target).squaredNorm() / double(count));
  result.polynomial = std::move(p);
  return result;
}

double fit_extrapolation(std::span<const double> before, std::span<const double> kept, std::span<const double> full) {
  const size_t count = full.size();
  if (before.size() != count || kept.size() != count)
    throw std::invalid_argument("fit_extrapolation: one value of each kind per sample");
  Eigen::MatrixXd features(static_cast<Eigen::Index>(count), 1);
  Eigen::VectorXd target(static_cast<Eigen::Index>(count));
  bool moves = false;
  for (size_t i = 0; i < count; ++i) {
    features(Eigen::Index(i), 0) = kept[i] - before[i];
    target[Eigen::Index(i)] = full[i] - before[i];
    moves |= kept[i] != before[i];
  }
  if (!moves) return 1;
  const double s = robust_linear_fit(features, target, 20)[0];
  return std::isfinite(s) ? s : 1;
}

}  // namespace st
