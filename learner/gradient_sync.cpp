#include "learner/gradient_sync.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace ddsrl::learner {

void GradientSync::mean(Eigen::Ref<Eigen::VectorXf> values) {
  scratch_.resize(static_cast<std::size_t>(values.size()));
  Eigen::Map<Eigen::VectorXd>(scratch_.data(), values.size()) = values.cast<double>();
  combine(Op::kMean, scratch_);
  values = Eigen::Map<const Eigen::VectorXd>(scratch_.data(), values.size()).cast<float>();
}

double GradientSync::max(double value) {
  combine(Op::kMax, std::span<double>(&value, 1));
  return value;
}

class InProcessSyncGroup::Member final : public GradientSync {
 public:
  Member(InProcessSyncGroup& group, int index) : group_(group), index_(index) {}
  void combine(Op op, std::span<double> values) override { group_.combine(index_, op, values); }

 private:
  InProcessSyncGroup& group_;
  int index_;
};

InProcessSyncGroup::InProcessSyncGroup(int members) {
  if (members < 1) throw std::invalid_argument("a learner group needs at least one member");
  for (int i = 0; i < members; ++i) members_.push_back(std::make_unique<Member>(*this, i));
  parts_.resize(static_cast<std::size_t>(members));
}

InProcessSyncGroup::~InProcessSyncGroup() = default;

GradientSync& InProcessSyncGroup::member(int index) { return *members_.at(static_cast<std::size_t>(index)); }

void InProcessSyncGroup::combine(int member, GradientSync::Op op, std::span<double> values) {
  std::unique_lock<std::mutex> lock(mutex_);
  // The previous round's result is read by every member before the next round may begin.
  changed_.wait(lock, [&] { return leaving_ == 0; });
  parts_[static_cast<std::size_t>(member)].assign(values.begin(), values.end());
  const std::uint64_t round = round_;
  if (++arrived_ == static_cast<int>(parts_.size())) {
    result_.assign(values.size(), op == GradientSync::Op::kMax ? -std::numeric_limits<double>::infinity() : 0.0);
    for (const std::vector<double>& part : parts_) {
      if (part.size() != values.size()) throw std::logic_error("learners combined values of different lengths");
      for (std::size_t i = 0; i < part.size(); ++i) {
        result_[i] = op == GradientSync::Op::kMax ? std::max(result_[i], part[i]) : result_[i] + part[i];
      }
    }
    if (op == GradientSync::Op::kMean) {
      for (double& v : result_) v /= static_cast<double>(parts_.size());
    }
    arrived_ = 0;
    leaving_ = static_cast<int>(parts_.size());
    ++round_;
    changed_.notify_all();
  } else {
    changed_.wait(lock, [&] { return round_ != round; });
  }
  std::copy(result_.begin(), result_.end(), values.begin());
  if (--leaving_ == 0) changed_.notify_all();
}

}  // namespace ddsrl::learner
