// Export the rigid-body dynamics of a fixed-base URDF robot as serialized
// casadi Functions, using Pinocchio's casadi scalar support.
//
// usage: pin_casadi_export URDF_PATH OUT_DIR [GX GY GZ]
//
// GX GY GZ is the gravity vector in the base frame in [m/s^2]; Pinocchio's
// default (0, 0, -9.81) is used when it is not given.
// Writes OUT_DIR/{M,C,G,aba,rnea}.casadi, each the output of
// casadi::Function::serialize(), and OUT_DIR/info.txt (nq, nv, joint names).
// The friction/damping term is not exported: it is built in Python from the
// model's damping vector, which keeps this program model-agnostic.

#include <pinocchio/autodiff/casadi.hpp>

#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/aba.hpp>

#include <casadi/casadi.hpp>

#include <fstream>
#include <iostream>
#include <string>

namespace {

using SX = casadi::SX;
using ADModel = pinocchio::ModelTpl<SX>;
using ADData = pinocchio::DataTpl<SX>;
using ADVector = ADModel::VectorXs;

SX to_sx(const ADVector &x) {
  SX out = SX::zeros(x.size(), 1);
  for (Eigen::Index i = 0; i < x.size(); ++i) out(i) = x[i];
  return out;
}

template <typename Mat> SX to_sx_matrix(const Mat &m) {
  SX out = SX::zeros(m.rows(), m.cols());
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) out(i, j) = m(i, j);
  return out;
}

ADVector from_sx(const SX &x) {
  ADVector out(x.size1());
  for (casadi_int i = 0; i < x.size1(); ++i) out[i] = x(i);
  return out;
}

void write(const casadi::Function &f, const std::string &path) {
  std::ofstream file(path);
  if (!file) throw std::runtime_error("cannot write " + path);
  file << f.serialize();
}

}  // namespace

int main(int argc, char **argv) {
  if (argc != 3 && argc != 6) {
    std::cerr << "usage: " << argv[0] << " URDF_PATH OUT_DIR [GX GY GZ]\n";
    return 2;
  }
  const std::string urdf_path = argv[1];
  const std::string out_dir = argv[2];
  try {
    pinocchio::Model model;
    pinocchio::urdf::buildModel(urdf_path, model);
    if (argc == 6) {
      model.gravity.linear() << std::stod(argv[3]), std::stod(argv[4]),
          std::stod(argv[5]);
    }
    if (model.nq != model.nv) {
      std::cerr << "error: nq=" << model.nq << " differs from nv=" << model.nv
                << " (continuous or spherical joints are not supported)\n";
      return 3;
    }
    const int n = model.nv;
    ADModel ad_model = model.cast<SX>();
    ADData ad_data(ad_model);

    SX q = SX::sym("q", n);
    SX v = SX::sym("v", n);
    SX tau = SX::sym("tau", n);
    SX a = SX::sym("a", n);
    ADVector q_ad = from_sx(q), v_ad = from_sx(v), tau_ad = from_sx(tau),
             a_ad = from_sx(a);

    pinocchio::crba(ad_model, ad_data, q_ad, pinocchio::Convention::WORLD);
    ad_data.M.triangularView<Eigen::StrictlyLower>() =
        ad_data.M.transpose().triangularView<Eigen::StrictlyLower>();
    SX M = to_sx_matrix(ad_data.M);

    pinocchio::computeCoriolisMatrix(ad_model, ad_data, q_ad, v_ad);
    SX C = to_sx_matrix(ad_data.C);

    pinocchio::computeGeneralizedGravity(ad_model, ad_data, q_ad);
    SX G = to_sx(ad_data.g);

    pinocchio::aba(ad_model, ad_data, q_ad, v_ad, tau_ad,
                   pinocchio::Convention::WORLD);
    SX ddq = to_sx(ad_data.ddq);

    pinocchio::rnea(ad_model, ad_data, q_ad, v_ad, a_ad);
    SX rnea_tau = to_sx(ad_data.tau);

    write(casadi::Function("M", {q}, {M}, {"q"}, {"M"}), out_dir + "/M.casadi");
    write(casadi::Function("C", {q, v}, {C}, {"q", "v"}, {"C"}),
          out_dir + "/C.casadi");
    write(casadi::Function("G", {q}, {G}, {"q"}, {"G"}), out_dir + "/G.casadi");
    write(casadi::Function("aba", {q, v, tau}, {ddq}, {"q", "v", "tau"},
                           {"ddq"}),
          out_dir + "/aba.casadi");
    write(casadi::Function("rnea", {q, v, a}, {rnea_tau}, {"q", "v", "a"},
                           {"tau"}),
          out_dir + "/rnea.casadi");

    std::ofstream info(out_dir + "/info.txt");
    info << "nq " << model.nq << "\nnv " << model.nv << "\n";
    for (std::size_t j = 1; j < model.names.size(); ++j)
      info << "joint " << model.names[j] << "\n";
  } catch (const std::exception &exc) {
    std::cerr << "error: " << exc.what() << "\n";
    return 1;
  }
  return 0;
}
