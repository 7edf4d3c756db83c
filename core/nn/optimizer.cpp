#include "core/nn/optimizer.hpp"

#include <cmath>

namespace ddsrl::core::nn {

Adam::Adam(Eigen::Index size, AdamOptions options)
    : options_(options), m_(Vectorf::Zero(size)), v_(Vectorf::Zero(size)) {}

void Adam::step(Eigen::Ref<Vectorf> params, const Eigen::Ref<const Vectorf>& grad, float lr) {
  const AdamOptions& o = options_;
  ++t_;
  m_ = o.beta1 * m_ + (1.0f - o.beta1) * grad;
  v_ = o.beta2 * v_ + (1.0f - o.beta2) * grad.cwiseAbs2();
  const float c1 = 1.0f - std::pow(o.beta1, static_cast<float>(t_));
  const float c2 = 1.0f - std::pow(o.beta2, static_cast<float>(t_));
  const float step = (lr > 0.0f ? lr : o.lr) / c1;
  const float root_c2 = std::sqrt(c2);
  params.array() -= step * m_.array() / (v_.array().sqrt() / root_c2 + o.eps);
}

RmsProp::RmsProp(Eigen::Index size, RmsPropOptions options) : options_(options), v_(Vectorf::Zero(size)) {}

void RmsProp::step(Eigen::Ref<Vectorf> params, const Eigen::Ref<const Vectorf>& grad, float lr) {
  v_ = options_.alpha * v_ + (1.0f - options_.alpha) * grad.cwiseAbs2();
  params.array() -= (lr > 0.0f ? lr : options_.lr) * grad.array() / (v_.array().sqrt() + options_.eps);
}

float clip_grad_norm(Eigen::Ref<Vectorf> grad, float max_norm) {
  const float norm = grad.norm();
  if (norm > max_norm && norm > 0.0f) grad *= max_norm / norm;
  return norm;
}

}  // namespace ddsrl::core::nn

namespace ddsrl::core::nn {

float clip_grad_norm(std::initializer_list<Vectorf*> grads, float max_norm) {
  double squared = 0;
  for (const Vectorf* g : grads) squared += g->squaredNorm();
  const float norm = static_cast<float>(std::sqrt(squared));
  if (norm > max_norm && norm > 0.0f) {
    for (Vectorf* g : grads) *g *= max_norm / norm;
  }
  return norm;
}

}  // namespace ddsrl::core::nn
