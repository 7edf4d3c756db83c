// Data-parallel learners (issue #11 item 1, `fleet.learners`, not wired into the fleet yet):
// L learners make one update together, each on its own 1/L of the batch, as DD-PPO and RLlib's
// LearnerGroup do. Wherever an update's arithmetic spans the whole batch, an algorithm asks its
// GradientSync to combine every learner's value at that point: the mean gradient (before
// clipping, so the clip sees the gradient one learner on the whole batch would have), and the
// batch statistics an update normalizes with (PPO's advantage mean and spread, PER's largest
// importance weight) or stops on (PPO's KL). With equal parts, the mean of the parts' mean
// gradients is the whole batch's, so L learners on B/L each make the update one learner makes
// on B, to float rounding (tests/learner/gradient_sync_test.cpp), and their weights stay
// identical.
//
// Contract for every implementation: every learner of the group makes the same calls in the
// same order with values of the same length; combine() returns when every learner has made
// the matching call, each with the same result. Not thread-safe per member: one member is one
// learner's.
#pragma once

#include <Eigen/Core>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

namespace ddsrl::learner {

class GradientSync {
 public:
  enum class Op { kMean, kSum, kMax };
  virtual ~GradientSync() = default;
  // Replaces each of `values` by its mean, sum or largest value over the group's learners.
  virtual void combine(Op op, std::span<double> values) = 0;

  // combine() on floats (a gradient): through doubles, so the mean does not depend on the order
  // in which the learners' parts are added as much.
  void mean(Eigen::Ref<Eigen::VectorXf> values);
  double max(double value);

 private:
  std::vector<double> scratch_;
};

// A group of learners in one process (threads): the reference the DDS group must match, and
// what tests run. Thread-safe: each member is used by its own thread.
class InProcessSyncGroup {
 public:
  explicit InProcessSyncGroup(int members);
  ~InProcessSyncGroup();
  InProcessSyncGroup(const InProcessSyncGroup&) = delete;
  InProcessSyncGroup& operator=(const InProcessSyncGroup&) = delete;
  // Member `index` (0 .. members - 1); the group must outlive it.
  GradientSync& member(int index);

 private:
  class Member;
  void combine(int member, GradientSync::Op op, std::span<double> values);

  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<std::unique_ptr<Member>> members_;
  std::vector<std::vector<double>> parts_;
  std::vector<double> result_;
  int arrived_ = 0, leaving_ = 0;
  std::uint64_t round_ = 0;
};

}  // namespace ddsrl::learner
