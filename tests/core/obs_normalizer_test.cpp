// Running observation statistics: batch updates agree with the statistics of all data seen.
#include <gtest/gtest.h>

#include <sstream>

#include "core/obs_normalizer.hpp"

using ddsrl::core::ObsNormalizer;

TEST(ObsNormalizer, RunningStatisticsMatchTheWholeData) {
  ObsNormalizer n(3);
  Eigen::MatrixXf all(3, 0);
  for (int b = 0; b < 10; ++b) {
    Eigen::MatrixXf batch = Eigen::MatrixXf::Random(3, 7 + b);
    batch.row(0).array() += 5.0f;
    batch.row(2) *= 20.0f;
    n.update(batch);
    Eigen::MatrixXf grown(3, all.cols() + batch.cols());
    grown << all, batch;
    all = grown;
  }
  const Eigen::VectorXd mean = all.cast<double>().rowwise().mean();
  const Eigen::VectorXd var = (all.cast<double>().colwise() - mean).array().square().rowwise().mean();
  EXPECT_LT((n.mean() - mean).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT(((n.var() - var).array() / var.array()).abs().maxCoeff(), 1e-4);

  Eigen::MatrixXf z;
  n.normalize(all, z);
  EXPECT_LT(z.rowwise().mean().cwiseAbs().maxCoeff(), 1e-3f);
  EXPECT_NEAR(z.row(2).squaredNorm() / z.cols(), 1.0f, 1e-2f);
  Eigen::MatrixXf far = Eigen::MatrixXf::Constant(3, 1, 1e6f);
  n.normalize(far, z);
  EXPECT_EQ(z.maxCoeff(), 10.0f);  // clipped

  std::stringstream file;
  n.save(file);
  const ObsNormalizer back = ObsNormalizer::load(file);
  EXPECT_EQ(back.mean(), n.mean());
  EXPECT_EQ(back.var(), n.var());
  ObsNormalizer off;
  EXPECT_FALSE(off.enabled());
  off.normalize(far, z);
  EXPECT_EQ(z, far);
}
