// The integrators measured against problems with known solutions.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <vector>

#include "envs/ode/dormand_prince.hpp"
#include "envs/ode/explicit_euler.hpp"
#include "envs/ode/rk4.hpp"
#include "envs/ode/semi_implicit_euler.hpp"
#include "envs/ode/sparse_solver.hpp"
#include "envs/ode/theta_method.hpp"

namespace ode = ddsrl::envs::ode;
using Vec2 = Eigen::Vector2d;
constexpr double kPi = std::numbers::pi;

namespace {

// Harmonic oscillator q'' = -q from (1, 0): q = cos t, q' = -sin t.
void oscillator(double, const Vec2& y, Vec2& dy) { dy << y[1], -y[0]; }

template <class Integrator>
double oscillator_error(Integrator& integrator, double dt, double t_end) {
  Vec2 y(1.0, 0.0);
  const int steps = static_cast<int>(std::lround(t_end / dt));
  for (int i = 0; i < steps; ++i) integrator.step(oscillator, i * dt, y, dt);
  return (y - Vec2(std::cos(t_end), -std::sin(t_end))).norm();
}

// Observed order: log2 of the error ratio when dt halves.
template <class Integrator>
double observed_order(double dt) {
  Integrator coarse, fine;
  const double e1 = oscillator_error(coarse, dt, 2.0);
  const double e2 = oscillator_error(fine, dt / 2, 2.0);
  return std::log2(e1 / e2);
}

}  // namespace

TEST(Integrators, ExplicitEulerIsFirstOrder) {
  const double order = observed_order<ode::ExplicitEuler<Vec2>>(1e-3);
  EXPECT_NEAR(order, 1.0, 0.05);
}

TEST(Integrators, SemiImplicitEulerIsFirstOrderAndKeepsEnergyBounded) {
  struct Accel {
    void operator()(double, const Vec2& y, Eigen::Matrix<double, 1, 1>& a) const { a[0] = -y[0]; }
  };
  auto run = [](double dt, double t_end) {
    ode::SemiImplicitEuler<Vec2> integrator;
    Vec2 y(1.0, 0.0);  // [q; v]
    double max_energy = 0.5;
    const int steps = static_cast<int>(std::lround(t_end / dt));
    for (int i = 0; i < steps; ++i) {
      integrator.step(Accel{}, i * dt, y, dt);
      max_energy = std::max(max_energy, 0.5 * y.squaredNorm());
    }
    return std::pair((y - Vec2(std::cos(t_end), -std::sin(t_end))).norm(), max_energy);
  };
  const auto [e1, energy1] = run(1e-3, 2.0);
  const auto [e2, energy2] = run(5e-4, 2.0);
  EXPECT_NEAR(std::log2(e1 / e2), 1.0, 0.1);
  // Symplectic: over 100 periods with a coarse step the energy stays within a few percent,
  // where explicit Euler would have grown it by a factor e^(100 * 2 pi * dt) ~ 500.
  const auto [e3, energy3] = run(0.01, 200 * kPi);
  EXPECT_LT(energy3, 0.5 * 1.05);
  (void)e3;
  (void)energy1;
  (void)energy2;
}

TEST(Integrators, Rk4IsFourthOrder) {
  // Halving dt divides the error by about 16.
  const double order = observed_order<ode::Rk4<Vec2>>(0.02);
  EXPECT_NEAR(order, 4.0, 0.1);
}

TEST(Integrators, Rk4WorksOnDynamicSizeStates) {
  ode::Rk4<Eigen::VectorXd> integrator(2);
  Eigen::VectorXd y(2);
  y << 1.0, 0.0;
  auto f = [](double, const Eigen::VectorXd& s, Eigen::VectorXd& ds) { ds.resize(2); ds << s[1], -s[0]; };
  for (int i = 0; i < 200; ++i) integrator.step(f, i * 0.01, y, 0.01);
  EXPECT_NEAR(y[0], std::cos(2.0), 1e-9);
  EXPECT_NEAR(y[1], -std::sin(2.0), 1e-9);
}

TEST(Integrators, DormandPrinceMeetsItsTolerance) {
  // y' = -2 t y^2... use the oscillator and a decaying exponential together: known solutions.
  using Vec3 = Eigen::Vector3d;
  auto f = [](double, const Vec3& y, Vec3& dy) { dy << y[1], -y[0], -0.5 * y[2]; };
  for (double tol : {1e-4, 1e-6, 1e-8, 1e-10}) {
    ode::DormandPrince<Vec3> integrator({tol, tol});
    Vec3 y(1.0, 0.0, 1.0);
    const double t_end = 10.0;
    integrator.integrate(f, 0.0, t_end, y);
    const Vec3 exact(std::cos(t_end), -std::sin(t_end), std::exp(-0.5 * t_end));
    const double error = (y - exact).cwiseAbs().maxCoeff();
    // The global error over a few dozen steps stays within a small multiple of the local
    // tolerance; it must also shrink as the tolerance does.
    EXPECT_LT(error, 20 * tol) << "tol " << tol;
    EXPECT_GT(integrator.stats().accepted, 0);
  }
}

TEST(Integrators, DormandPrinceTakesFewerStepsWhenLooser) {
  using Vec3 = Eigen::Vector3d;
  auto f = [](double, const Vec3& y, Vec3& dy) { dy << y[1], -y[0], -0.5 * y[2]; };
  auto steps = [&](double tol) {
    ode::DormandPrince<Vec3> integrator({tol, tol});
    Vec3 y(1.0, 0.0, 1.0);
    integrator.integrate(f, 0.0, 10.0, y);
    return integrator.stats().accepted;
  };
  EXPECT_LT(steps(1e-4), steps(1e-10));
}

TEST(Integrators, DormandPrinceContinuesAcrossShortIntervals) {
  // Many short integrate() calls (as an environment makes) agree with one long one.
  using Vec3 = Eigen::Vector3d;
  auto f = [](double, const Vec3& y, Vec3& dy) { dy << y[1], -y[0], -0.5 * y[2]; };
  ode::DormandPrince<Vec3> pieces({1e-10, 1e-10});
  Vec3 y(1.0, 0.0, 1.0);
  for (int i = 0; i < 500; ++i) pieces.integrate(f, i * 0.01, (i + 1) * 0.01, y);
  EXPECT_NEAR(y[0], std::cos(5.0), 1e-8);
  EXPECT_NEAR(y[2], std::exp(-2.5), 1e-8);
}

// The heat equation u_t = nu u_xx on (0, 1), u = 0 at both ends, N interior points: stiff.
struct HeatEquation {
  int n;
  double nu;
  ode::SparseMatrix a;

  HeatEquation(int n_, double nu_) : n(n_), nu(nu_) {
    const double dx = 1.0 / (n + 1);
    std::vector<Eigen::Triplet<double, int>> t;
    for (int i = 0; i < n; ++i) {
      t.emplace_back(i, i, -2.0 * nu / (dx * dx));
      if (i > 0) t.emplace_back(i, i - 1, nu / (dx * dx));
      if (i + 1 < n) t.emplace_back(i, i + 1, nu / (dx * dx));
    }
    a.resize(n, n);
    a.setFromTriplets(t.begin(), t.end());
    a.makeCompressed();
  }
  Eigen::Index size() const { return n; }
  bool linear() const { return true; }
  void rhs(double, const Eigen::VectorXd& u, Eigen::VectorXd& du) const { du.noalias() = a * u; }
  void jacobian(double, const Eigen::VectorXd&, ode::SparseMatrix& j) const { j = a; }

  Eigen::VectorXd sine_mode(int k) const {
    Eigen::VectorXd u(n);
    for (int i = 0; i < n; ++i) u[i] = std::sin(k * kPi * (i + 1) / (n + 1.0));
    return u;
  }
  // The semi-discrete decay rate of mode k (the eigenvalue of the difference operator); it
  // tends to nu (k pi)^2 as N grows.
  double rate(int k) const {
    const double dx = 1.0 / (n + 1);
    return 4 * nu / (dx * dx) * std::pow(std::sin(k * kPi * dx / 2), 2);
  }
};

TEST(Integrators, ExplicitEulerBlowsUpOnTheStiffHeatEquation) {
  HeatEquation heat(63, 1.0);
  const double dt = 1e-3;  // 8x the stability limit dx^2 / (2 nu) = 1.2e-4
  ode::ExplicitEuler<Eigen::VectorXd> euler(heat.n);
  Eigen::VectorXd u = heat.sine_mode(1) + 1e-6 * heat.sine_mode(63);  // a trace of the stiffest mode
  auto f = [&](double t, const Eigen::VectorXd& y, Eigen::VectorXd& dy) { heat.rhs(t, y, dy); };
  for (int i = 0; i < 100; ++i) euler.step(f, i * dt, u, dt);
  EXPECT_GT(u.cwiseAbs().maxCoeff(), 1e6);
}

TEST(Integrators, ImplicitSchemesAreStableAndMatchTheSineModeDecay) {
  HeatEquation heat(63, 1.0);
  const double dt = 1e-3, t_end = 0.1;
  const int steps = 100;
  for (double theta : {1.0, 0.5}) {
    ode::ThetaMethod<HeatEquation> scheme(heat, theta);
    Eigen::VectorXd u = heat.sine_mode(1) + 1e-6 * heat.sine_mode(63);
    for (int i = 0; i < steps; ++i) scheme.step(i * dt, u, dt);
    // Stable: the stiff mode did not grow.
    EXPECT_LT(u.cwiseAbs().maxCoeff(), 1.0);
    // The sine mode decays like exp(-nu pi^2 t) (continuous), to the scheme's accuracy.
    const double exact = std::exp(-kPi * kPi * t_end);
    const double amplitude = u.dot(heat.sine_mode(1)) / heat.sine_mode(1).squaredNorm();
    const double tolerance = theta == 1.0 ? 0.01 : 2e-4;  // first vs second order in dt
    EXPECT_NEAR(amplitude / exact, 1.0, tolerance) << "theta " << theta;
    // A constant matrix is factorized once.
    EXPECT_EQ(scheme.factorizations(), 1) << "theta " << theta;
  }
}

TEST(Integrators, CrankNicolsonIsSecondOrderBackwardEulerFirst) {
  HeatEquation heat(31, 1.0);
  const double t_end = 0.05;
  auto error = [&](double theta, int steps) {
    ode::ThetaMethod<HeatEquation> scheme(heat, theta);
    Eigen::VectorXd u = heat.sine_mode(1);
    const double dt = t_end / steps;
    for (int i = 0; i < steps; ++i) scheme.step(i * dt, u, dt);
    // Against the semi-discrete solution, so only the time error is measured.
    return std::abs(u.dot(heat.sine_mode(1)) / heat.sine_mode(1).squaredNorm() -
                    std::exp(-heat.rate(1) * t_end));
  };
  EXPECT_NEAR(std::log2(error(1.0, 20) / error(1.0, 40)), 1.0, 0.1);
  EXPECT_NEAR(std::log2(error(0.5, 20) / error(0.5, 40)), 2.0, 0.1);
}

// u_t = u_xx + u - u^3: Newton on a fixed pattern, KLU refactorizing the values.
struct AllenCahn : HeatEquation {
  explicit AllenCahn(int n_) : HeatEquation(n_, 1.0) {}
  bool linear() const { return false; }
  void rhs(double, const Eigen::VectorXd& u, Eigen::VectorXd& du) const {
    du.noalias() = a * u;
    du += u - u.cwiseProduct(u).cwiseProduct(u);
  }
  void jacobian(double, const Eigen::VectorXd& u, ode::SparseMatrix& j) const {
    j = a;
    for (int i = 0; i < n; ++i) j.coeffRef(i, i) += 1.0 - 3.0 * u[i] * u[i];
  }
};

TEST(Integrators, NewtonConvergesOnTheNonlinearSystemAndMatchesRk4) {
  AllenCahn ac(31);
  Eigen::VectorXd u0 = 2.0 * ac.sine_mode(1);
  const double t_end = 0.05;

  ode::ThetaMethod<AllenCahn> cn(ac, 0.5);
  Eigen::VectorXd u = u0;
  for (int i = 0; i < 50; ++i) cn.step(i * 1e-3, u, 1e-3);
  EXPECT_GT(cn.factorizations(), 50);  // refactorized inside Newton
  EXPECT_LE(cn.newton_iterations(), 50 * 6);

  // Reference: RK4 with a step well inside its stability region.
  ode::Rk4<Eigen::VectorXd> rk4(ac.n);
  Eigen::VectorXd ref = u0;
  auto f = [&](double t, const Eigen::VectorXd& y, Eigen::VectorXd& dy) { ac.rhs(t, y, dy); };
  const int steps = 5000;
  for (int i = 0; i < steps; ++i) rk4.step(f, i * t_end / steps, ref, t_end / steps);
  EXPECT_LT((u - ref).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(SparseSolvers, KluAndCholmodSolveTheSameSystem) {
  HeatEquation heat(50, 1.0);
  ode::SparseMatrix m = -heat.a;  // symmetric positive definite
  Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(50, -1.0, 2.0);
  for (auto make : {ode::make_klu_solver, ode::make_cholmod_solver}) {
    auto solver = make();
    solver->analyze(m);
    ASSERT_TRUE(solver->factorize(m)) << solver->name();
    Eigen::VectorXd x = b;
    solver->solve(x);
    EXPECT_LT((m * x - b).norm() / b.norm(), 1e-12) << solver->name();
  }
}

TEST(SparseSolvers, CholmodRefusesAnIndefiniteMatrix) {
  HeatEquation heat(10, 1.0);
  auto solver = ode::make_cholmod_solver();
  solver->analyze(heat.a);
  EXPECT_FALSE(solver->factorize(heat.a));  // negative definite
}
