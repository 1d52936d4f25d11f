#include "agent/rl/mlp.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace armtwin::agent {
namespace {

std::string ShapeString(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + "x" + std::to_string(cols);
}

// dst = lhs · rhs (dst already sized). Eigen's matrix-matrix kernel tiles
// the result in blocks of 3 SIMD packets of rows (48 rows with AVX-512, 12
// with SSE), so a result of only a few rows (a thin output layer, the input
// gradient of a small input) wastes most of each tile: up to 6 rows, one
// vector-matrix product per row over the whole batch is 1.1-5x faster on
// the development machine (64 columns of the other operand, batch 100), with
// or without -march=native; from 8 rows on the matrix-matrix kernel wins.
constexpr Eigen::Index kMaxRowsForRowProducts = 6;

template <typename Lhs, typename Rhs, typename Dst>
void MultiplyInto(const Lhs& lhs, const Rhs& rhs, Dst& dst) {
  if (dst.rows() <= kMaxRowsForRowProducts) {
    for (Eigen::Index i = 0; i < dst.rows(); ++i) dst.row(i).noalias() = lhs.row(i) * rhs;
  } else {
    dst.noalias() = lhs * rhs;
  }
}

// ---------------------------------------------------------------------------
// A register-blocked product for the hidden layers' shapes (64 × 64 times
// 64 × B and the like). Eigen's general product packs both operands into
// blocks, zeroes the result and then accumulates into it; at these sizes
// (everything fits in L1) packing and zeroing cost about half as much again
// as the multiply-adds themselves. Here the left operand is read in place
// (its columns are contiguous), the right one is broadcast one coefficient
// at a time through two strides (so that a transposed right operand needs no
// copy), the accumulators live in registers for the whole reduction, and
// bias, ReLU or ReLU mask are applied as the result is stored, so that the
// result is written once. Every entry is reduced in the order k = 0, 1, …
// with one multiply-add per term, independent of the tile it falls in:
// deterministic run to run.

namespace ei = Eigen::internal;
using Packet = ei::packet_traits<float>::type;
constexpr int kPacketSize = ei::packet_traits<float>::size;
// The register tile: kTilePackets packets of rows × kTileCols columns of
// accumulators, plus kTilePackets registers for the left operand and one
// for the broadcast. AVX-512 has 32 vector registers (24 + 4 + 1 used),
// SSE and AVX 16 (12 + 3 + 1).
#ifdef EIGEN_VECTORIZE_AVX512
constexpr int kTilePackets = 4;
constexpr int kTileCols = 6;
#else
constexpr int kTilePackets = 3;
constexpr int kTileCols = 4;
#endif

// What happens to each entry of the product as it is stored.
enum class Epilogue {
  kStore,        // c = Σ
  kAddBiasRelu,  // c = max(Σ + bias, 0), bias per row
  kReluMask,     // c = mask > 0 ? Σ : 0, mask of the result's shape
};

// C = A · B with C (m × n) and A (m × depth) column-major with leading
// dimensions ldc and lda, and B(k, j) = b[k·b_row_stride + j·b_col_stride].
// m must be a multiple of kPacketSize (see UsesTiledProduct).
struct TiledProduct {
  Eigen::Index m, n, depth;
  const float* a;
  Eigen::Index lda;
  const float* b;
  Eigen::Index b_row_stride, b_col_stride;
  float* c;
  Eigen::Index ldc;
  const float* bias = nullptr;  // kAddBiasRelu: dim m
  const float* mask = nullptr;  // kReluMask: m × n, leading dimension ldc
};

bool UsesTiledProduct(Eigen::Index rows) { return rows % kPacketSize == 0; }

template <Epilogue kEpilogue>
EIGEN_STRONG_INLINE Packet Finish(const TiledProduct& p, const Packet& sum, Eigen::Index i, Eigen::Index j) {
  if constexpr (kEpilogue == Epilogue::kAddBiasRelu) {
    // The same packet operations as Eigen's (z.colwise() + b).cwiseMax(0).
    return ei::pmax(ei::padd(sum, ei::ploadu<Packet>(p.bias + i)), ei::pzero(sum));
  } else if constexpr (kEpilogue == Epilogue::kReluMask) {
    // a_l > 0 exactly where its pre-activation is; NaN compares false.
    const Packet keep = ei::pcmp_lt(ei::pzero(sum), ei::ploadu<Packet>(p.mask + i + j * p.ldc));
    return ei::pand(sum, keep);
  } else {
    return sum;
  }
}

// One tile: rows [i, i + kPackets·kPacketSize) × columns [j, j + kCols).
template <int kPackets, int kCols, Epilogue kEpilogue>
void Tile(const TiledProduct& p, Eigen::Index i, Eigen::Index j) {
  Packet acc[kPackets][kCols];
#pragma GCC unroll 8
  for (int c = 0; c < kCols; ++c) {
#pragma GCC unroll 8
    for (int r = 0; r < kPackets; ++r) acc[r][c] = ei::pset1<Packet>(0.0f);
  }
  const float* a = p.a + i;
  const float* b = p.b + j * p.b_col_stride;
  for (Eigen::Index k = 0; k < p.depth; ++k, a += p.lda, b += p.b_row_stride) {
    Packet a_k[kPackets];
#pragma GCC unroll 8
    for (int r = 0; r < kPackets; ++r) a_k[r] = ei::ploadu<Packet>(a + r * kPacketSize);
#pragma GCC unroll 8
    for (int c = 0; c < kCols; ++c) {
      const Packet b_kc = ei::pset1<Packet>(b[c * p.b_col_stride]);
#pragma GCC unroll 8
      for (int r = 0; r < kPackets; ++r) acc[r][c] = ei::pmadd(a_k[r], b_kc, acc[r][c]);
    }
  }
#pragma GCC unroll 8
  for (int c = 0; c < kCols; ++c) {
#pragma GCC unroll 8
    for (int r = 0; r < kPackets; ++r) {
      const Eigen::Index row = i + r * kPacketSize;
      ei::pstoreu(p.c + row + (j + c) * p.ldc, Finish<kEpilogue>(p, acc[r][c], row, j + c));
    }
  }
}

// The last n − j < kTileCols columns of a band of tiles, in one narrower tile.
template <int kPackets, int kCols, Epilogue kEpilogue>
void ColumnTail(const TiledProduct& p, Eigen::Index i, Eigen::Index j) {
  if constexpr (kCols > 0) {
    if (p.n - j == kCols) {
      Tile<kPackets, kCols, kEpilogue>(p, i, j);
    } else {
      ColumnTail<kPackets, kCols - 1, kEpilogue>(p, i, j);
    }
  }
}

template <int kPackets, Epilogue kEpilogue>
void Band(const TiledProduct& p, Eigen::Index i) {
  Eigen::Index j = 0;
  for (; j + kTileCols <= p.n; j += kTileCols) Tile<kPackets, kTileCols, kEpilogue>(p, i, j);
  ColumnTail<kPackets, kTileCols - 1, kEpilogue>(p, i, j);
}

// The last (m − i) / kPacketSize < kTilePackets packets of rows, in one band.
template <int kPackets, Epilogue kEpilogue>
void RowTail(const TiledProduct& p, Eigen::Index i) {
  if constexpr (kPackets > 0) {
    if (p.m - i == kPackets * kPacketSize) {
      Band<kPackets, kEpilogue>(p, i);
    } else {
      RowTail<kPackets - 1, kEpilogue>(p, i);
    }
  }
}

// dst (cols × rows) = srcᵀ, both column-major. Eigen's transposed
// assignment moves one float at a time (a third of Backward's time at
// 64 × 64); in square blocks of one packet per column it is a few shuffles
// per packet.
void TransposeInto(const float* src, Eigen::Index rows, Eigen::Index cols, float* dst) {
  if (rows % kPacketSize != 0 || cols % kPacketSize != 0) {
    Eigen::Map<Matrix>(dst, cols, rows).noalias() = Eigen::Map<const Matrix>(src, rows, cols).transpose();
    return;
  }
  // GCC warns that PacketBlock's template argument (an __m512-like vector
  // type) loses its alignment attribute; Eigen's own kernels instantiate the
  // same PacketBlock and the block is only ever a local.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wignored-attributes"
  ei::PacketBlock<Packet, kPacketSize> block;
#pragma GCC diagnostic pop
  for (Eigen::Index j = 0; j < cols; j += kPacketSize) {
    for (Eigen::Index i = 0; i < rows; i += kPacketSize) {
      for (int c = 0; c < kPacketSize; ++c) block.packet[c] = ei::ploadu<Packet>(src + i + (j + c) * rows);
      ei::ptranspose(block);
      for (int r = 0; r < kPacketSize; ++r) ei::pstoreu(dst + j + (i + r) * cols, block.packet[r]);
    }
  }
}

template <Epilogue kEpilogue>
void Multiply(const TiledProduct& p) {
  constexpr Eigen::Index kBandRows = kTilePackets * kPacketSize;
  Eigen::Index i = 0;
  for (; i + kBandRows <= p.m; i += kBandRows) Band<kTilePackets, kEpilogue>(p, i);
  RowTail<kTilePackets - 1, kEpilogue>(p, i);
}

// A result of at most kMaxRowsForRowProducts rows (an output layer, the
// action rows of the critic's input gradient): dst = L · R with
// L(i, k) = l[i·l_row_stride + k·l_col_stride] and R (depth × n) column-major
// with contiguous columns, as dot products of L's rows with R's columns.
// Unlike one vector-matrix product per row, every column of R is read once
// for all rows of L, and four columns at a time keep enough independent
// accumulators in flight. depth must be a multiple of kPacketSize and at
// most kMaxThinDepth (see UsesThinProduct).
constexpr Eigen::Index kMaxThinDepth = 256;

bool UsesThinProduct(Eigen::Index rows, Eigen::Index depth) {
  return rows <= kMaxRowsForRowProducts && depth % kPacketSize == 0 && depth <= kMaxThinDepth;
}

template <int kRows, int kCols>
void ThinTile(const float* l, const float* r, Eigen::Index depth, Eigen::Index j, float* dst, Eigen::Index ldd) {
  Packet acc[kRows][kCols];
#pragma GCC unroll 8
  for (int i = 0; i < kRows; ++i) {
#pragma GCC unroll 8
    for (int c = 0; c < kCols; ++c) acc[i][c] = ei::pset1<Packet>(0.0f);
  }
  for (Eigen::Index k = 0; k < depth; k += kPacketSize) {
    Packet r_k[kCols];
#pragma GCC unroll 8
    for (int c = 0; c < kCols; ++c) r_k[c] = ei::ploadu<Packet>(r + (j + c) * depth + k);
#pragma GCC unroll 8
    for (int i = 0; i < kRows; ++i) {
      const Packet l_ik = ei::ploadu<Packet>(l + i * depth + k);
#pragma GCC unroll 8
      for (int c = 0; c < kCols; ++c) acc[i][c] = ei::pmadd(l_ik, r_k[c], acc[i][c]);
    }
  }
#pragma GCC unroll 8
  for (int c = 0; c < kCols; ++c) {
#pragma GCC unroll 8
    for (int i = 0; i < kRows; ++i) dst[i + (j + c) * ldd] = ei::predux(acc[i][c]);
  }
}

template <int kRows>
void ThinRows(const float* l, const float* r, Eigen::Index depth, Eigen::Index n, float* dst, Eigen::Index ldd) {
  constexpr int kCols = 4;
  Eigen::Index j = 0;
  for (; j + kCols <= n; j += kCols) ThinTile<kRows, kCols>(l, r, depth, j, dst, ldd);
  for (; j < n; ++j) ThinTile<kRows, 1>(l, r, depth, j, dst, ldd);
}

// dst (rows × n, leading dimension ldd) = L · R as described above.
void ThinProduct(Eigen::Index rows, Eigen::Index n, Eigen::Index depth, const float* l, Eigen::Index l_row_stride,
                 Eigen::Index l_col_stride, const float* r, float* dst, Eigen::Index ldd) {
  // L's rows, contiguous (they are strided in W_l's column-major storage).
  alignas(64) float l_rows[kMaxRowsForRowProducts * kMaxThinDepth];
  for (Eigen::Index i = 0; i < rows; ++i) {
    for (Eigen::Index k = 0; k < depth; ++k) l_rows[i * depth + k] = l[i * l_row_stride + k * l_col_stride];
  }
  switch (rows) {
    case 1: ThinRows<1>(l_rows, r, depth, n, dst, ldd); break;
    case 2: ThinRows<2>(l_rows, r, depth, n, dst, ldd); break;
    case 3: ThinRows<3>(l_rows, r, depth, n, dst, ldd); break;
    case 4: ThinRows<4>(l_rows, r, depth, n, dst, ldd); break;
    case 5: ThinRows<5>(l_rows, r, depth, n, dst, ldd); break;
    default: ThinRows<6>(l_rows, r, depth, n, dst, ldd); break;
  }
}

std::string SizesString(const std::vector<int>& sizes) {
  std::string out = "{";
  for (std::size_t i = 0; i < sizes.size(); ++i) out += (i > 0 ? ", " : "") + std::to_string(sizes[i]);
  return out + "}";
}

}  // namespace

Mlp::Mlp(std::vector<int> sizes, OutputActivation output, Vector output_scale, Rng& rng)
    : sizes_(std::move(sizes)), output_(output) {
  if (sizes_.size() < 2) {
    throw std::invalid_argument("Mlp: sizes needs at least 2 entries {input, output}, got " +
                                std::to_string(sizes_.size()));
  }
  for (std::size_t i = 0; i < sizes_.size(); ++i) {
    if (sizes_[i] <= 0) {
      throw std::invalid_argument("Mlp: sizes[" + std::to_string(i) + "] = " + std::to_string(sizes_[i]) +
                                  " must be > 0");
    }
  }
  if (output_ == OutputActivation::kTanh) {
    if (output_scale.size() != output_size()) {
      throw std::invalid_argument("Mlp: output_scale has " + std::to_string(output_scale.size()) +
                                  " entries, the tanh output needs " + std::to_string(output_size()));
    }
    output_scale_ = std::move(output_scale);
  } else {
    output_scale_ = Vector::Ones(output_size());
  }

  const int num_layers = this->num_layers();
  offsets_.resize(num_layers);
  for (int l = 0; l < num_layers; ++l) {
    offsets_[l] = num_params_;
    num_params_ += Eigen::Index{sizes_[l + 1]} * (Eigen::Index{sizes_[l]} + 1);
  }
  params_.resize(num_params_);
  // One draw per parameter in the order of params_: W_0, b_0, W_1, b_1, …
  for (int l = 0; l < num_layers; ++l) {
    const double r = l + 1 < num_layers ? 1.0 / std::sqrt(static_cast<double>(sizes_[l])) : 3e-3;
    const Eigen::Index end = offsets_[l] + Eigen::Index{sizes_[l + 1]} * (Eigen::Index{sizes_[l]} + 1);
    for (Eigen::Index i = offsets_[l]; i < end; ++i) params_(i) = static_cast<float>(rng.Uniform(-r, r));
  }
}

Mlp::MatrixMap Mlp::Weight(int l) const {
  return MatrixMap(params_.data() + offsets_[l], sizes_[l + 1], sizes_[l]);
}

Mlp::VectorMap Mlp::Bias(int l) const {
  return VectorMap(params_.data() + offsets_[l] + Eigen::Index{sizes_[l + 1]} * sizes_[l], sizes_[l + 1]);
}

void Mlp::CheckParamsSize() const {
  if (params_.size() != num_params_) {
    throw std::logic_error("Mlp: params() was resized to " + std::to_string(params_.size()) + ", the network has " +
                           std::to_string(num_params_) + " parameters");
  }
}

const Matrix& Mlp::Forward(const Eigen::Ref<const Matrix>& X, MlpWorkspace* ws) const {
  if (ws == nullptr) throw std::invalid_argument("Mlp::Forward: ws is null");
  if (X.rows() != input_size() || X.cols() == 0) {
    throw std::invalid_argument("Mlp::Forward: X is " + ShapeString(X.rows(), X.cols()) + ", expected " +
                                std::to_string(input_size()) + "xB with B >= 1");
  }
  CheckParamsSize();
  const int num_layers = this->num_layers();
  const Eigen::Index batch = X.cols();
  std::vector<Matrix>& a = ws->activations;
  a.resize(sizes_.size());
  a[0] = X;  // resize() inside the assignment keeps the buffer when the shape is unchanged
  for (int l = 0; l + 1 < num_layers; ++l) {
    Matrix& next = a[l + 1];
    const Eigen::Index rows = sizes_[l + 1], cols = sizes_[l];
    next.resize(rows, batch);
    if (UsesTiledProduct(rows)) {
      TiledProduct p{rows, batch, cols, Weight(l).data(), rows, a[l].data(), 1, cols, next.data(), rows};
      p.bias = Bias(l).data();
      Multiply<Epilogue::kAddBiasRelu>(p);
    } else {
      MultiplyInto(Weight(l), a[l], next);
      next = (next.colwise() + Bias(l)).cwiseMax(0.0f);
    }
  }
  const int last = num_layers - 1;
  Matrix& y = a[num_layers];
  y.resize(output_size(), batch);
  // z = W_{L−1} a_{L−1} (+ b below) into y or, for tanh, into tanh_output.
  const auto output_product = [&](Matrix& z) {
    const Eigen::Index rows = output_size(), depth = sizes_[last];
    if (UsesThinProduct(rows, depth)) {
      ThinProduct(rows, batch, depth, Weight(last).data(), 1, rows, a[last].data(), z.data(), rows);
    } else {
      MultiplyInto(Weight(last), a[last], z);
    }
  };
  if (output_ == OutputActivation::kLinear) {
    output_product(y);
    y.colwise() += Bias(last);
    ws->tanh_output.resize(0, 0);
  } else {
    Matrix& t = ws->tanh_output;
    t.resize(output_size(), batch);
    output_product(t);
    // Bias and tanh in two passes: over a matrix of output_size() < one
    // packet of rows the broadcast expression only runs scalar, and Eigen's
    // tanh is vectorised only over a plain (linear) matrix.
    t.colwise() += Bias(last);
    t.array() = t.array().tanh();
    y = output_scale_.asDiagonal() * t;
  }
  return y;
}

void Mlp::Backward(const MlpWorkspace& ws, const Eigen::Ref<const Matrix>& dY, Vector* grad, Matrix* dX,
                   int dx_first_row) const {
  const int num_layers = this->num_layers();
  const std::vector<Matrix>& a = ws.activations;
  if (a.size() != sizes_.size()) {
    throw std::invalid_argument("Mlp::Backward: the workspace holds a pass of " + std::to_string(a.size()) +
                                " activations, this network has " + std::to_string(sizes_.size()) +
                                "; call Forward with it first");
  }
  const Eigen::Index batch = a[0].cols();
  for (std::size_t l = 0; l < sizes_.size(); ++l) {
    if (a[l].rows() != sizes_[l] || a[l].cols() != batch) {
      throw std::invalid_argument("Mlp::Backward: workspace activation " + std::to_string(l) + " is " +
                                  ShapeString(a[l].rows(), a[l].cols()) + ", this network needs " +
                                  ShapeString(sizes_[l], batch));
    }
  }
  if (output_ == OutputActivation::kTanh &&
      (ws.tanh_output.rows() != output_size() || ws.tanh_output.cols() != batch)) {
    throw std::invalid_argument("Mlp::Backward: the workspace holds no tanh output of this network");
  }
  if (dY.rows() != output_size() || dY.cols() != batch) {
    throw std::invalid_argument("Mlp::Backward: dY is " + ShapeString(dY.rows(), dY.cols()) + ", expected " +
                                ShapeString(output_size(), batch) + " (the batch of the last Forward)");
  }
  if (dx_first_row < 0 || dx_first_row >= input_size()) {
    throw std::invalid_argument("Mlp::Backward: dx_first_row = " + std::to_string(dx_first_row) +
                                " must be in [0, " + std::to_string(input_size()) + ")");
  }
  CheckParamsSize();
  if (grad == nullptr && dX == nullptr) return;

  std::vector<Matrix>& delta = ws.deltas;
  delta.resize(num_layers);
  const int last = num_layers - 1;
  Matrix& delta_out = delta[last];
  delta_out.resize(output_size(), batch);
  if (output_ == OutputActivation::kLinear) {
    delta_out = dY;
  } else {
    // d/dz [s tanh(z)] = s (1 − tanh²(z)).
    delta_out.array() = (dY.array().colwise() * output_scale_.array()) * (1.0f - ws.tanh_output.array().square());
  }
  if (grad != nullptr) grad->resize(num_params_);

  for (int l = last; l >= 0; --l) {
    const Matrix& d = delta[l];
    const Eigen::Index rows = sizes_[l + 1], cols = sizes_[l];
    if (grad != nullptr) {
      float* grad_W = grad->data() + offsets_[l];
      float* grad_b = grad_W + rows * cols;
      if (UsesTiledProduct(rows)) {
        // ∂L/∂W_l = d · a_lᵀ, reduced over the batch: B(k, j) = a_l(j, k).
        Multiply<Epilogue::kStore>(TiledProduct{rows, cols, batch, d.data(), rows, a[l].data(), cols, 1, grad_W, rows});
        // ∂L/∂b_l = d · 1: the same kernel with a stride-0 column of ones.
        static constexpr float kOne = 1.0f;
        Multiply<Epilogue::kStore>(TiledProduct{rows, 1, batch, d.data(), rows, &kOne, 0, 0, grad_b, rows});
      } else {
        MutableMatrixMap grad_W_map(grad_W, rows, cols);
        MultiplyInto(d, a[l].transpose(), grad_W_map);
        MutableVectorMap(grad_b, rows).noalias() = d.rowwise().sum();
      }
    }
    if (l > 0) {
      Matrix& prev = delta[l - 1];
      prev.resize(cols, batch);
      if (UsesTiledProduct(cols)) {
        // The tiled product reads its left operand by columns: W_lᵀ is copied
        // to column-major order once (rows × cols floats, against the
        // rows × cols × B multiply-adds that read it).
        Vector& scratch = ws.transposed_weight;
        if (scratch.size() < rows * cols) scratch.resize(rows * cols);
        TransposeInto(Weight(l).data(), rows, cols, scratch.data());
        TiledProduct p{cols, batch, rows, scratch.data(), cols, d.data(), 1, rows, prev.data(), cols};
        p.mask = a[l].data();  // ReLU mask: a_l > 0 exactly where its pre-activation is.
        Multiply<Epilogue::kReluMask>(p);
      } else {
        MultiplyInto(Weight(l).transpose(), d, prev);
        // ReLU mask: a_l > 0 exactly where its pre-activation is.
        prev = (a[l].array() > 0.0f).select(prev, 0.0f);
      }
    } else if (dX != nullptr) {
      const Eigen::Index dx_rows = cols - dx_first_row;
      dX->resize(dx_rows, batch);
      if (UsesThinProduct(dx_rows, rows)) {
        // Row i of W_0ᵀ is column dx_first_row + i of W_0.
        ThinProduct(dx_rows, batch, rows, Weight(0).data() + dx_first_row * rows, rows, 1, d.data(), dX->data(),
                    dx_rows);
      } else {
        MultiplyInto(Weight(0).middleCols(dx_first_row, dx_rows).transpose(), d, *dX);
      }
    }
  }
}

Vector Mlp::Forward(const Eigen::Ref<const Vector>& x) const {
  if (x.size() != input_size()) {
    throw std::invalid_argument("Mlp::Forward: x has " + std::to_string(x.size()) + " entries, expected " +
                                std::to_string(input_size()));
  }
  CheckParamsSize();
  const int last = num_layers() - 1;
  Vector a = x;
  for (int l = 0; l < last; ++l) a = (Weight(l) * a + Bias(l)).cwiseMax(0.0f);
  Vector y = Weight(last) * a + Bias(last);
  if (output_ == OutputActivation::kTanh) y = output_scale_.cwiseProduct(y.array().tanh().matrix());
  return y;
}

void Mlp::SoftUpdateFrom(const Mlp& source, float rho) {
  if (source.sizes_ != sizes_) {
    throw std::invalid_argument("Mlp::SoftUpdateFrom: source sizes " + SizesString(source.sizes_) +
                                " differ from " + SizesString(sizes_));
  }
  if (!(rho >= 0.0f && rho <= 1.0f)) {
    throw std::invalid_argument("Mlp::SoftUpdateFrom: rho = " + std::to_string(rho) + " must be in [0, 1]");
  }
  CheckParamsSize();
  source.CheckParamsSize();
  params_ = rho * source.params_ + (1.0f - rho) * params_;
}

}  // namespace armtwin::agent
