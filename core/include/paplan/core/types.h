// Shared Eigen aliases. SI units throughout (SPEC §1): metres, seconds, radians.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace paplan::core {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec2 = Eigen::Vector2d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

inline constexpr double kGravity = 9.81;  // m/s², along -z of the world frame (SPEC §1)
inline constexpr double kPi = 3.14159265358979323846;

// S(w): the skew-symmetric matrix with S(w) x = w × x.
inline Mat3 Skew(const Vec3& w) {
  Mat3 s;
  s << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return s;
}

// vee(S(w)) = w.
inline Vec3 Vee(const Mat3& s) { return Vec3(s(2, 1), s(0, 2), s(1, 0)); }

}  // namespace paplan::core
