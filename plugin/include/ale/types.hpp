// Sizes and fixed-size matrix types of the 8-node ALE–ANCF solid element.
//
// Coordinate layout (seed Eq. 1): q_e = [r1; r1,x; r1,y; r1,z; ...; r8; r8,x; r8,y; r8,z]
// (96 nodal coordinates), then the two axial material coordinates h1, h2 (98 in all).
// Shape function A = 4*node + k (k = 0 position, 1 x-slope, 2 y-slope, 3 h-slope), so
// nodal coordinate 3*A + i is component i of the A-th nodal vector. A 3 x 32 column-major
// matrix `e` whose column A is that vector is therefore bit-identical to q_e.
#pragma once

#include <Eigen/Core>

namespace ale {

constexpr int kNodes = 8;
constexpr int kShapeFunctions = 32;  // 8 nodes x (position + 3 slopes)
constexpr int kNodalDofs = 96;
constexpr int kElementDofs = 98;     // + h1, h2
constexpr int kH1 = 96;              // index of h1 in the 98-vector
constexpr int kH2 = 97;

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec32 = Eigen::Matrix<double, 32, 1>;
using Mat32 = Eigen::Matrix<double, 32, 32>;
using Mat3x32 = Eigen::Matrix<double, 3, 32>;
using Mat32x3 = Eigen::Matrix<double, 32, 3>;
using Vec96 = Eigen::Matrix<double, 96, 1>;
using Mat96 = Eigen::Matrix<double, 96, 96>;
using Vec98 = Eigen::Matrix<double, 98, 1>;
using Mat98 = Eigen::Matrix<double, 98, 98>;

/// View the 96 nodal coordinates of a 98-vector as the 3 x 32 matrix of nodal vectors.
inline Eigen::Map<const Mat3x32> NodalVectors(const Vec98& q) { return Eigen::Map<const Mat3x32>(q.data()); }
inline Eigen::Map<Mat3x32> NodalVectors(Vec98& q) { return Eigen::Map<Mat3x32>(q.data()); }

}  // namespace ale
