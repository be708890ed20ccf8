// fishproj — wide-angle camera geometry. BSD-3-Clause.
// Absolute pose, MPJA / MBBA / CoMD, the hybrid rule and the HPE metrics of the Python module.
#include <pybind11/stl.h>

#include <cmath>

#include "bindings.hpp"
#include "fishproj/pose/absolute_pose.hpp"
#include "fishproj/pose/extent.hpp"
#include "fishproj/pose/hybrid.hpp"
#include "fishproj/pose/metrics.hpp"

namespace fishproj::python {

namespace {

using Joints = Eigen::Matrix<double, 3, Eigen::Dynamic>;

/// (J, 3) joints (any numeric array) as a 3 x J matrix.
Joints joints_arg(const py::handle& obj, const char* what) {
  return rows_any<double>(obj, 3, what).matrix(3);
}

PoseFormulation formulation_arg(const std::string& name) {
  if (name == "ray") return PoseFormulation::kRay;
  if (name == "pinhole") return PoseFormulation::kPinhole;
  if (name == "weak_perspective") return PoseFormulation::kWeakPerspective;
  throw py::value_error("formulation: expected 'ray', 'pinhole' or 'weak_perspective', got '" +
                        name + "'");
}

struct Pose {
  PoseResult<double> r;
};

Pose solve(const Crop& crop, const py::handle& uv_obj, const py::handle& offsets_obj,
           const py::object& weights_obj, const std::string& formulation, double in_crop_border,
           double out_of_crop_weight, double ridge, double fusion_3d_weight) {
  const Rows<double> uv = rows_any<double>(uv_obj, 2, "uv_crop");
  const Joints offsets = joints_arg(offsets_obj, "offsets");
  Eigen::Matrix<double, 1, Eigen::Dynamic> weights =
      Eigen::Matrix<double, 1, Eigen::Dynamic>::Ones(uv.n);
  if (!weights_obj.is_none()) {
    const Rows<double> w =
        rows_any<double>(as_array(weights_obj).attr("reshape")(-1, 1), 1, "weights");
    weights.resize(w.n);
    for (Eigen::Index i = 0; i < w.n; ++i) weights[i] = w.data[i * w.stride];
  }
  if (offsets.cols() != uv.n || weights.size() != uv.n) {
    throw py::value_error("solve_absolute_pose: uv_crop has " + std::to_string(uv.n) +
                          " joints, offsets " + std::to_string(offsets.cols()) + ", weights " +
                          std::to_string(weights.size()));
  }
  PoseOptions o;
  o.formulation = formulation_arg(formulation);
  o.in_crop_border = in_crop_border;
  o.out_of_crop_weight = out_of_crop_weight;
  o.ridge = ridge;
  o.fusion_3d_weight = fusion_3d_weight;
  const Eigen::Matrix<double, 2, Eigen::Dynamic> q = uv.matrix(2);
  return Pose{solve_absolute_pose(crop.crop, q, offsets, weights, o)};
}

MetricOptions metric_options(const std::string& centering, int root_joint, double pck_threshold,
                             double auc_max, double auc_step) {
  MetricOptions o;
  if (centering == "root") {
    o.centering = Centering::kRootJoint;
  } else if (centering == "mean") {
    o.centering = Centering::kMean;
  } else {
    throw py::value_error("centering: expected 'root' or 'mean', got '" + centering + "'");
  }
  o.root_joint = root_joint;
  o.pck_threshold = pck_threshold;
  o.auc_max = auc_max;
  o.auc_step = auc_step;
  return o;
}

py::dict summary_dict(const MetricSummary& s) {
  py::dict d;
  d["mpjpe"] = s.mpjpe;
  d["a_mpjpe"] = s.a_mpjpe;
  d["pa_mpjpe"] = s.pa_mpjpe;
  d["pck"] = s.pck;
  d["a_pck"] = s.a_pck;
  d["auc"] = s.auc;
  d["a_auc"] = s.a_auc;
  d["num_samples"] = s.num_samples;
  d["num_joints"] = s.num_joints;
  return d;
}

py::array_t<double> row_array(const JointRow<double>& r) { return to_vector(r.transpose()); }

JointRow<double> row_arg(const py::handle& obj, const char* what) {
  const Rows<double> r = rows_any<double>(as_array(obj).attr("reshape")(-1, 1), 1, what);
  JointRow<double> out(r.n);
  for (Eigen::Index i = 0; i < r.n; ++i) out[i] = r.data[i * r.stride];
  return out;
}

#define FISHPROJ_METRIC_ARGS                                                   \
  py::kw_only(), py::arg("centering") = "root", py::arg("root_joint") = 0,     \
                 py::arg("pck_threshold") = 150.0, py::arg("auc_max") = 150.0, \
                 py::arg("auc_step") = 5.0

}  // namespace

void init_pose(py::module_& m) {
  py::class_<Pose>(m, "PoseResult", "The result of solve_absolute_pose().")
      .def_property_readonly(
          "ok", [](const Pose& p) { return p.r.ok(); }, "True when the pose was solved.")
      .def_property_readonly(
          "status", [](const Pose& p) { return std::string(to_string(p.r.status)); },
          "'ok' or a sentence saying why no pose was solved.")
      .def_property_readonly(
          "joints", [](const Pose& p) { return to_rows(p.r.joints); },
          "(J, 3) absolute joints in the INPUT camera frame (unit of the offsets); NaN unless ok.")
      .def_property_readonly(
          "translation", [](const Pose& p) { return to_vector(p.r.translation); },
          "t, the offsets' reference point in the crop frame.")
      .def_property_readonly(
          "translation_cam", [](const Pose& p) { return to_vector(p.r.translation_cam); },
          "t in the input camera frame.")
      .def_property_readonly(
          "residuals", [](const Pose& p) { return row_array(p.r.residuals); },
          "(J,) point-to-ray distances; NaN where a joint has no ray.")
      .def_property_readonly("has_ray", [](const Pose& p) { return to_flags(p.r.has_ray); })
      .def_property_readonly("in_crop", [](const Pose& p) { return to_flags(p.r.in_crop); })
      .def_property_readonly("used", [](const Pose& p) { return to_flags(p.r.used); })
      .def_property_readonly("num_used", [](const Pose& p) { return p.r.num_used; });

  m.def("solve_absolute_pose", &solve, py::arg("crop"), py::arg("uv_crop"), py::arg("offsets"),
        py::arg("weights") = py::none(), py::kw_only(), py::arg("formulation") = "ray",
        py::arg("in_crop_border") = 24.0 / 256.0, py::arg("out_of_crop_weight") = 1e-4,
        py::arg("ridge") = 0.0, py::arg("fusion_3d_weight") = 0.5,
        R"(Absolute 3D pose from a crop network's output (strong perspective, MeTRAbs).

crop: a fishproj.CropCamera; uv_crop (J, 2) crop pixels; offsets (J, 3) metric 3D joints in the
crop camera's orientation relative to any reference point; weights (J,) >= 0 (default 1).
formulation: 'ray' (any model, any angle), 'pinhole' or 'weak_perspective' (MeTRAbs's).
Returns a PoseResult: check .ok / .status; .joints are in the input camera frame.
Raises ValueError when the arrays' joint counts differ.)");

  m.def(
      "max_pairwise_angle",
      [](const py::handle& d) { return max_pairwise_angle(joints_arg(d, "directions")); },
      py::arg("directions"), "The largest angle (radians) between two of the (N, 3) directions.");
  m.def(
      "mpja", [](const py::handle& j) { return mpja(joints_arg(j, "joints")); }, py::arg("joints"),
      "Maximum Pairwise Joint Angle (radians) of (J, 3) joints in the camera frame.");
  m.def(
      "mbba",
      [](const Camera& camera, const py::handle& box) { return mbba(camera.d(), box_arg(box)); },
      py::arg("camera"), py::arg("box"),
      "Maximum Bounding Box Angle (radians): the widest angle between the rays of the box's "
      "corners and side midpoints. Raises ValueError for a bad box or one the camera cannot "
      "unproject.");
  m.def(
      "comd", [](const py::handle& j) { return comd(joints_arg(j, "joints")); }, py::arg("joints"),
      "Mean distance of the (J, 3) joints from the camera centre.");

  py::class_<HybridRule>(m, "HybridRule", R"(The hybrid projection rule H(alpha_t): `below` where
the angle is under the threshold, `above` from it on (paper: PH / DS, 110 deg best MPJPE, 135 deg
best PCK).)")
      .def(py::init([](double threshold_deg, const py::handle& below, const py::handle& above) {
             if (!std::isfinite(threshold_deg)) {
               throw py::value_error("HybridRule: the threshold must be finite");
             }
             return HybridRule::degrees(threshold_deg, projection_arg(below),
                                        projection_arg(above));
           }),
           py::arg("threshold_deg") = 110.0, py::arg("below") = "PH", py::arg("above") = "DS")
      .def_readonly("below", &HybridRule::below)
      .def_readonly("above", &HybridRule::above)
      .def_property_readonly("threshold_deg",
                             [](const HybridRule& r) { return r.threshold * 180.0 / EIGEN_PI; })
      .def("choose", &HybridRule::choose, py::arg("angle"),
           "The projection for an extent of `angle` radians. Raises ValueError for NaN.")
      .def(
          "choose_for_box",
          [](const HybridRule& r, const Camera& camera, const py::handle& box) {
            return choose_projection(r, camera.d(), box_arg(box));
          },
          py::arg("camera"), py::arg("box"), "The rule applied to mbba(camera, box).")
      .def_property_readonly(
          "name", [](const HybridRule& r) { return hybrid_name(r); },
          "The name as in the paper's tables, e.g. 'H_MBBA_110'.");

  m.def(
      "joint_errors",
      [](const py::handle& p, const py::handle& g) {
        return row_array(joint_errors(joints_arg(p, "pred"), joints_arg(g, "gt")));
      },
      py::arg("pred"), py::arg("gt"), "|pred_j - gt_j| per joint, no alignment ((J, 3) poses).");
  m.def(
      "relative_joint_errors",
      [](const py::handle& p, const py::handle& g, const std::string& c, int root, double t,
         double am, double as) {
        return row_array(relative_joint_errors(joints_arg(p, "pred"), joints_arg(g, "gt"),
                                               metric_options(c, root, t, am, as)));
      },
      py::arg("pred"), py::arg("gt"), FISHPROJ_METRIC_ARGS,
      "Per-joint errors after centring both poses on the root joint ('root') or their mean.");
  m.def(
      "procrustes_aligned",
      [](const py::handle& p, const py::handle& g) {
        return to_rows(procrustes_aligned(joints_arg(p, "pred"), joints_arg(g, "gt")));
      },
      py::arg("pred"), py::arg("gt"), "pred after the similarity transform closest to gt.");
  m.def(
      "pck", [](const py::handle& e, double t) { return pck(row_arg(e, "errors"), t); },
      py::arg("errors"), py::arg("threshold") = 150.0,
      "The share (percent) of errors <= threshold.");
  m.def(
      "auc",
      [](const py::handle& e, double max, double step) {
        return auc(row_arg(e, "errors"), max, step);
      },
      py::arg("errors"), py::arg("max") = 150.0, py::arg("step") = 5.0,
      "Mean PCK (percent) over the thresholds 0, step, ..., max.");
  m.def(
      "sample_metrics",
      [](const py::handle& p, const py::handle& g, const std::string& c, int root, double t,
         double am, double as) {
        return summary_dict(sample_metrics(joints_arg(p, "pred"), joints_arg(g, "gt"),
                                           metric_options(c, root, t, am, as)));
      },
      py::arg("pred"), py::arg("gt"), FISHPROJ_METRIC_ARGS,
      "MPJPE, A-MPJPE, PA-MPJPE, PCK, A-PCK, AUC, A-AUC of one (J, 3) pose pair, as a dict.");

  py::class_<MetricAccumulator>(m, "MetricAccumulator",
                                "Accumulates the HPE metrics over a data set.")
      .def(py::init([](const std::string& c, int root, double t, double am, double as) {
             return MetricAccumulator(metric_options(c, root, t, am, as));
           }),
           FISHPROJ_METRIC_ARGS)
      .def(
          "add",
          [](MetricAccumulator& a, const py::handle& p, const py::handle& g) {
            a.add(sample_errors(joints_arg(p, "pred"), joints_arg(g, "gt"), a.options()));
          },
          py::arg("pred"), py::arg("gt"), "Adds one (J, 3) predicted and ground-truth pose.")
      .def(
          "summary", [](const MetricAccumulator& a) { return summary_dict(a.summary()); },
          "The metrics so far, as a dict (NaN values while empty).")
      .def("per_joint_mpjpe", &MetricAccumulator::per_joint_mpjpe)
      .def("per_joint_a_mpjpe", &MetricAccumulator::per_joint_a_mpjpe);
}

}  // namespace fishproj::python
