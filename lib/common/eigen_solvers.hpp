#pragma once
// Eigen's solvers for the fixed-size matrices several files decompose, compiled once (eigen_solvers.cpp)
// instead of in every file that uses them: include this after or instead of <Eigen/Eigenvalues>.
//
// Why: each instantiation is compiled in full in each file (SelfAdjointEigenSolver<Matrix4d> ~7 s of
// g++ at -O2 -g, Matrix3d ~0.8 s, JacobiSVD<Matrix3d> ~1 s). Only solvers given a matrix of exactly
// that type match the declarations below (an expression argument, such as A * A.transpose(),
// instantiates its own compute()); the numbers are the same either way.
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

namespace Eigen {
extern template SelfAdjointEigenSolver<Matrix3d>& SelfAdjointEigenSolver<Matrix3d>::compute(const EigenBase<Matrix3d>&, int);
extern template SelfAdjointEigenSolver<Matrix4d>& SelfAdjointEigenSolver<Matrix4d>::compute(const EigenBase<Matrix4d>&, int);
extern template JacobiSVD<Matrix3d>& JacobiSVD<Matrix3d>::compute(const Matrix3d&, unsigned int);
}  // namespace Eigen
