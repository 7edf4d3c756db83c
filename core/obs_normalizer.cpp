#include "core/obs_normalizer.hpp"

#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>

namespace ddsrl::core {

ObsNormalizer::ObsNormalizer(int dim, float clip, float epsilon)
    : mean_(Eigen::VectorXd::Zero(dim)), var_(Eigen::VectorXd::Ones(dim)), clip_(clip), epsilon_(epsilon) {}

void ObsNormalizer::update(const Eigen::Ref<const Eigen::MatrixXf>& batch) {
  if (!enabled() || batch.cols() == 0) return;
  const Eigen::MatrixXd x = batch.cast<double>();
  const double n = static_cast<double>(x.cols());
  const Eigen::VectorXd batch_mean = x.rowwise().mean();
  const Eigen::VectorXd batch_var = (x.colwise() - batch_mean).array().square().rowwise().mean();
  const Eigen::VectorXd delta = batch_mean - mean_;
  const double total = count_ + n;
  mean_ += delta * (n / total);
  const Eigen::VectorXd m2 = var_ * count_ + batch_var * n + delta.array().square().matrix() * (count_ * n / total);
  var_ = m2 / total;
  count_ = total;
}

void ObsNormalizer::normalize(const Eigen::Ref<const Eigen::MatrixXf>& in, Eigen::MatrixXf& out) const {
  if (!enabled()) {
    out = in;
    return;
  }
  const Eigen::VectorXf mean = mean_.cast<float>();
  const Eigen::VectorXf inv_std = (var_.array() + epsilon_).rsqrt().cast<float>();
  out = ((in.colwise() - mean).array().colwise() * inv_std.array()).cwiseMax(-clip_).cwiseMin(clip_);
}

void ObsNormalizer::save(std::ostream& out) const {
  const std::uint32_t dim = static_cast<std::uint32_t>(mean_.size());
  out.write(reinterpret_cast<const char*>(&dim), sizeof dim);
  out.write(reinterpret_cast<const char*>(&count_), sizeof count_);
  out.write(reinterpret_cast<const char*>(&clip_), sizeof clip_);
  out.write(reinterpret_cast<const char*>(&epsilon_), sizeof epsilon_);
  out.write(reinterpret_cast<const char*>(mean_.data()), static_cast<std::streamsize>(sizeof(double) * dim));
  out.write(reinterpret_cast<const char*>(var_.data()), static_cast<std::streamsize>(sizeof(double) * dim));
}

ObsNormalizer ObsNormalizer::load(std::istream& in) {
  std::uint32_t dim = 0;
  ObsNormalizer n;
  if (!in.read(reinterpret_cast<char*>(&dim), sizeof dim) || dim > (1u << 24) ||
      !in.read(reinterpret_cast<char*>(&n.count_), sizeof n.count_) ||
      !in.read(reinterpret_cast<char*>(&n.clip_), sizeof n.clip_) ||
      !in.read(reinterpret_cast<char*>(&n.epsilon_), sizeof n.epsilon_)) {
    throw std::runtime_error("observation normalizer truncated or malformed");
  }
  n.mean_.resize(dim);
  n.var_.resize(dim);
  if (!in.read(reinterpret_cast<char*>(n.mean_.data()), static_cast<std::streamsize>(sizeof(double) * dim)) ||
      !in.read(reinterpret_cast<char*>(n.var_.data()), static_cast<std::streamsize>(sizeof(double) * dim))) {
    throw std::runtime_error("observation normalizer truncated");
  }
  return n;
}

}  // namespace ddsrl::core
