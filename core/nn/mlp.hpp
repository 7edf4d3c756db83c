// A multilayer perceptron on Eigen with batched forward, backward and forward-mode passes.
//
// Batches are column-major matrices with one sample per column (in x B), so every layer is one
// matrix product Z = W A + b. All weights and biases live in one contiguous vector — what the
// learner broadcasts and the optimizer updates — laid out layer by layer as W (out x in,
// column-major) then b (out); each layer's W and b are Eigen::Map views into it.
//
// Templated on the scalar: the learners use float; the tests check every derivative in double
// against finite differences. An Mlp is not thread-safe for writes; const methods may run
// concurrently when each thread has its own Cache.
#pragma once

#include <Eigen/Core>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/io/reader.hpp"
#include "core/io/writer.hpp"

namespace ddsrl::core::nn {

enum class Activation { kIdentity, kTanh, kRelu };

// "identity", "tanh", "relu"; from_string throws std::invalid_argument on anything else.
const char* to_string(Activation a);
Activation activation_from_string(const std::string& name);

struct MlpSpec {
  std::vector<int> sizes;  // [input, hidden..., output]; at least two entries, all >= 1
  Activation hidden = Activation::kTanh;
  Activation output = Activation::kIdentity;

  bool operator==(const MlpSpec&) const = default;
};

template <class Scalar>
class Mlp {
 public:
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using MatrixMap = Eigen::Map<Matrix>;
  using ConstMatrixMap = Eigen::Map<const Matrix>;

  // Activations of one batch, kept by forward() for backward() and jvp(). Reusing a Cache for
  // batches of the same size allocates nothing.
  struct Cache {
    std::vector<Matrix> a;  // a[0] = input, a[l + 1] = output of layer l
    std::vector<Matrix> z;  // pre-activations of layer l
    std::vector<Matrix> grad;  // scratch for backward and jvp
    std::vector<Matrix> tangent;
    const Matrix& output() const { return a.back(); }
  };

  // Throws std::invalid_argument on fewer than two sizes or a size below 1. Parameters start
  // at zero; call init_orthogonal().
  explicit Mlp(MlpSpec spec);

  const MlpSpec& spec() const { return spec_; }
  int layers() const { return static_cast<int>(spec_.sizes.size()) - 1; }
  int input_size() const { return spec_.sizes.front(); }
  int output_size() const { return spec_.sizes.back(); }
  Eigen::Index num_params() const { return params_.size(); }

  Vector& params() { return params_; }
  const Vector& params() const { return params_; }
  MatrixMap weight(int layer);
  ConstMatrixMap weight(int layer) const;
  Eigen::Map<Vector> bias(int layer);
  Eigen::Map<const Vector> bias(int layer) const;
  // Where bias(layer) starts in params(), and so in a gradient of num_params() values.
  Eigen::Index bias_offset(int layer) const { return offsets_[static_cast<std::size_t>(layer)].bias; }

  // Orthogonal weights (Saxe et al., 2014) scaled by gains[layer], zero biases: the
  // initialization of the PPO/A2C implementation details (Huang et al., 2022). `gains` has one
  // entry per layer.
  void init_orthogonal(std::mt19937_64& rng, const std::vector<double>& gains);

  // Runs the batch x (input x B) through the network; the result is cache.output().
  const Matrix& forward(const Eigen::Ref<const Matrix>& x, Cache& cache) const;

  // Given dL/dy (output x B) for the batch last run through `cache`, adds dL/dparams to `grad`
  // (size num_params()) and, when dx is not null, writes dL/dx.
  void backward(Cache& cache, const Eigen::Ref<const Matrix>& dy, Eigen::Ref<Vector> grad,
                Matrix* dx = nullptr) const;

  // dL/dx only, given dL/dy for the batch last run through `cache`: what an actor's loss needs
  // of a critic it does not train (no parameter gradient is formed).
  void backward_input(Cache& cache, const Eigen::Ref<const Matrix>& dy, Matrix& dx) const;

  // Forward-mode derivative: dy = (d output / d params) v for the batch last run through
  // `cache`, v of size num_params(). TRPO's Fisher-vector products use it as J v.
  void jvp(Cache& cache, const Eigen::Ref<const Vector>& v, Matrix& dy) const;

  // The spec and the parameters, exactly: u32 sizeof(Scalar), i32s layer sizes, i32 hidden
  // and output activations, the parameters (an array of Scalar). load() checks everything
  // before it allocates: at most kMaxLayers layers of at most kMaxWidth units, parameters
  // that the bytes left can hold, known activations, finite parameters; it throws
  // io::FormatError naming the field otherwise.
  static constexpr int kMaxLayers = 64;
  static constexpr int kMaxWidth = 1 << 20;
  void save(io::Writer& out) const;
  static Mlp load(io::Reader& in);

 private:
  struct LayerOffsets {
    Eigen::Index weight, bias;
  };

  static void activate(Activation a, const Matrix& z, Matrix& y);
  // Multiplies g in place by the activation's derivative, from z (pre) and y (post).
  static void times_derivative(Activation a, const Matrix& z, const Matrix& y, Matrix& g);
  Activation activation_of(int layer) const {
    return layer + 1 == layers() ? spec_.output : spec_.hidden;
  }

  MlpSpec spec_;
  std::vector<LayerOffsets> offsets_;
  Vector params_;
};

extern template class Mlp<float>;
extern template class Mlp<double>;

}  // namespace ddsrl::core::nn
