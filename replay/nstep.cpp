#include "replay/nstep.hpp"

#include <cmath>
#include <stdexcept>

namespace ddsrl::replay {

NStepBuilder::NStepBuilder(int n, float gamma) : n_(n), gamma_(gamma) {
  if (n < 1) throw std::invalid_argument("n-step: n must be >= 1");
  if (!(gamma >= 0.0f && gamma <= 1.0f)) throw std::invalid_argument("n-step: gamma must be in [0, 1]");
  ring_.resize(static_cast<std::size_t>(n));
}

void NStepBuilder::emit_front(std::span<const float> next_obs, bool terminated, std::vector<Transition>& out) {
  float reward = 0.0f, weight = 1.0f;
  for (std::size_t i = 0; i < count_; ++i) {
    reward += weight * at(i).reward;
    weight *= gamma_;
  }
  Transition& t = at(0);
  t.reward = reward;
  t.next_obs.assign(next_obs.begin(), next_obs.end());
  t.discount = terminated ? 0.0f : weight;  // weight = gamma^m now
  out.push_back(std::move(t));
  head_ = (head_ + 1) % ring_.size();
  --count_;
}

void NStepBuilder::save_state(core::io::Writer& out) const {
  out.u64(count_);
  for (std::size_t i = 0; i < count_; ++i) {
    const Transition& s = at(i);
    out.floats(s.obs);
    out.floats(s.action);
    out.f32(s.reward);
  }
}

void NStepBuilder::load_state(core::io::Reader& in) {
  const std::size_t count = in.count("n-step pending steps", 20, static_cast<std::size_t>(n_ - 1));
  std::vector<Transition> ring(static_cast<std::size_t>(n_));
  for (std::size_t i = 0; i < count; ++i) {
    Transition& s = ring[i];
    s.obs = in.floats("n-step obs", 1 << 20);
    s.action = in.floats("n-step action", 1 << 20);
    s.reward = in.finite_f32("n-step reward");
  }
  ring_ = std::move(ring);
  head_ = 0;
  count_ = count;
}

void NStepBuilder::push(std::span<const float> obs, std::span<const float> action, float reward,
                        std::span<const float> next_obs, bool terminated, bool truncated,
                        std::vector<Transition>& out, std::vector<Transition>* spare) {
  Transition& t = ring_[(head_ + count_) % ring_.size()];  // count_ < n here: a free slot
  if (spare != nullptr && !spare->empty() && t.obs.capacity() == 0) {
    t = std::move(spare->back());
    spare->pop_back();
  }
  t.obs.assign(obs.begin(), obs.end());
  t.action.assign(action.begin(), action.end());
  t.reward = reward;
  ++count_;
  if (terminated || truncated) {
    while (count_ > 0) emit_front(next_obs, terminated, out);
    return;
  }
  if (static_cast<int>(count_) == n_) emit_front(next_obs, false, out);
}

}  // namespace ddsrl::replay
