#pragma once

/// @file
/// Dynamic float32 Eigen types used throughout agent/. Batches are
/// column-major with one column per sample: a batch of B states of size n is
/// a Matrix of n rows and B columns.

#include <Eigen/Core>

namespace armtwin::agent {

/// A float32 matrix, column-major; in batches one column per sample (rows ×
/// batch size).
using Matrix = Eigen::MatrixXf;
/// A float32 column vector: one sample, or one value per sample of a batch.
using Vector = Eigen::VectorXf;

}  // namespace armtwin::agent
