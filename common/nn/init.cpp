// init.cpp — orthogonal initialisers via Householder QR in double precision, sign-fixed like PyTorch
// (q *= sign(diag(r))), so the distribution is Haar.
#include "common/nn/init.h"

#include <Eigen/QR>
#include <algorithm>

namespace rcac::nn {

template <class T>
void orthogonal_init(T* w, int rows, int cols, double gain, NumpyRandomState& rng) {
  const bool tall = rows >= cols;
  const int m = tall ? rows : cols, n = tall ? cols : rows;  // factor an m×n (m ≥ n) Gaussian matrix
  Eigen::MatrixXd g(m, n);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) g(i, j) = rng.randn();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(g);
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(m, n);
  const Eigen::MatrixXd r = qr.matrixQR().topRows(n).triangularView<Eigen::Upper>();
  for (int j = 0; j < n; ++j)
    if (r(j, j) < 0) q.col(j) *= -1.0;
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) w[static_cast<size_t>(i) * cols + j] = static_cast<T>(gain * (tall ? q(i, j) : q(j, i)));
}

template <class T>
void delta_orthogonal_init(T* w, int a, int b, double gain, NumpyRandomState& rng) {
  std::fill(w, w + static_cast<size_t>(a) * b * 9, T(0));
  std::vector<T> centre(static_cast<size_t>(a) * b);
  orthogonal_init(centre.data(), a, b, gain, rng);
  for (int i = 0; i < a; ++i)
    for (int j = 0; j < b; ++j) w[(static_cast<size_t>(i) * b + j) * 9 + 4] = centre[static_cast<size_t>(i) * b + j];
}

template void orthogonal_init<float>(float*, int, int, double, NumpyRandomState&);
template void orthogonal_init<double>(double*, int, int, double, NumpyRandomState&);
template void delta_orthogonal_init<float>(float*, int, int, double, NumpyRandomState&);
template void delta_orthogonal_init<double>(double*, int, int, double, NumpyRandomState&);

}  // namespace rcac::nn
