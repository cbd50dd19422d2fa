#pragma once
// Eigenvalues of dense matrices, through Eigen's solvers, which take long to
// compile (tens of seconds). These are templates so that a file instantiates
// them only when it calls them, and a file compiled with LBL_EIGENVALUES_EXTERN
// leaves them to the one file that instantiates them explicitly (the
// lbl_eigenvalues library of cmake/lblKernels.cmake, which sets that macro for
// everything that links it).
#include <concepts>

#include <Eigen/Eigenvalues>

namespace lbl {

/// Eigen's real eigen-decomposition of m (eigenvectors only when asked).
template <class M = Eigen::MatrixXd>
requires std::same_as<M, Eigen::MatrixXd> Eigen::EigenSolver<M> eigen_decomposition(const M& m, bool eigenvectors) {
    return Eigen::EigenSolver<M>(m, eigenvectors);
}

/// The eigenvalues of a real matrix.
template <class M = Eigen::MatrixXd>
requires std::same_as<M, Eigen::MatrixXd> Eigen::VectorXcd eigenvalues(const M& m) {
    return eigen_decomposition(m, false).eigenvalues();
}

}  // namespace lbl

// The solvers' one instantiation (the lbl_eigenvalues library; prefix extern elsewhere).
#define LBL_EIGENVALUES(prefix)                                                                    \
    prefix template Eigen::EigenSolver<Eigen::MatrixXd> lbl::eigen_decomposition<Eigen::MatrixXd>( \
        const Eigen::MatrixXd&, bool);                                                             \
    prefix template Eigen::VectorXcd lbl::eigenvalues<Eigen::MatrixXd>(const Eigen::MatrixXd&);
#ifdef LBL_EIGENVALUES_EXTERN
LBL_EIGENVALUES(extern)
#endif
