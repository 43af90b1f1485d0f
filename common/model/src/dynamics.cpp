#include "dynamics.txx"

namespace gaitsweep::model {

void seedAD(const Vec6T<double>& q, const Vec6T<double>& v, const Vec6T<double>& a,
            Vec6T<AD18>& q_ad, Vec6T<AD18>& v_ad, Vec6T<AD18>& a_ad) {
  using Deriv = Eigen::Matrix<double, 18, 1>;
  for (int i = 0; i < kNumJoints; ++i) {
    q_ad[i] = AD18(q[i], Deriv::Unit(i));
    v_ad[i] = AD18(v[i], Deriv::Unit(kNumJoints + i));
    a_ad[i] = AD18(a[i], Deriv::Unit(2 * kNumJoints + i));
  }
}

#define GAITSWEEP_INSTANTIATE_DYNAMICS(S)                                                     \
  template void forwardKinematics<S>(const Model&, DataTpl<S>&, const Vec6T<S>&,             \
                                     const Vec6T<S>&, const Vec6T<S>&);                      \
  template const Vec6T<S>& inverseDynamics<S>(const Model&, DataTpl<S>&, const Vec6T<S>&,    \
                                              const Vec6T<S>&, const Vec6T<S>&,              \
                                              const ContactT<S>&);

GAITSWEEP_INSTANTIATE_DYNAMICS(double)
GAITSWEEP_INSTANTIATE_DYNAMICS(AD18)
GAITSWEEP_INSTANTIATE_DYNAMICS(AD19)

#undef GAITSWEEP_INSTANTIATE_DYNAMICS

}  // namespace gaitsweep::model
