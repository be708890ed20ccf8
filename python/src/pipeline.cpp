// fishproj — wide-angle camera geometry. BSD-3-Clause.
// The per-person pipeline of the Python module over a crop network written in Python.
#include "fishproj/pose/pipeline.hpp"

#include <pybind11/stl.h>

#include <optional>
#include <string>

#include "bindings.hpp"

namespace fishproj::python {

namespace {

/// A crop network for estimate_person(): a Python callable that takes the crop, an (H, W, 3)
/// uint8 RGB array, and returns (uv_crop (J, 2), offsets_mm (J, 3)[, confidence (J,)
/// [, presence]]) or a dict with those keys. Runs with the GIL held.
class PythonNetwork {
 public:
  PythonNetwork(py::object fn, const CropOptions& options)
      : fn_(std::move(fn)), options_(options) {}
  CropOptions crop_options() const { return options_; }

  CropPrediction predict(const ImageView<const std::uint8_t>& crop) {
    py::array_t<std::uint8_t> image({crop.height, crop.width, crop.channels});
    for (int r = 0; r < crop.height; ++r) {
      std::copy(crop.row(r), crop.row(r) + std::size_t(crop.width) * std::size_t(crop.channels),
                image.mutable_data(r));
    }
    const py::object out = fn_(image);
    py::object uv, offsets, confidence = py::none(), presence = py::none();
    if (py::isinstance<py::dict>(out)) {
      const py::dict d = out;
      if (!d.contains("uv_crop") || !d.contains("offsets_mm")) {
        throw py::value_error("the network returned a dict without 'uv_crop' and 'offsets_mm'");
      }
      uv = d["uv_crop"];
      offsets = d["offsets_mm"];
      if (d.contains("confidence")) confidence = d["confidence"];
      if (d.contains("presence")) presence = d["presence"];
    } else if (py::isinstance<py::tuple>(out) || py::isinstance<py::list>(out)) {
      const py::sequence s = out;
      if (s.size() < 2 || s.size() > 4) {
        throw py::value_error("the network returned " + std::to_string(s.size()) +
                              " values; expected (uv_crop, offsets_mm[, confidence[, presence]])");
      }
      uv = s[0];
      offsets = s[1];
      if (s.size() > 2) confidence = s[2];
      if (s.size() > 3) presence = s[3];
    } else {
      throw py::type_error("the network must return a tuple (uv_crop, offsets_mm, ...) or a dict");
    }
    CropPrediction p;
    const Rows<double> q = rows_any<double>(uv, 2, "network uv_crop");
    const Rows<double> o = rows_any<double>(offsets, 3, "network offsets_mm");
    p.uv_crop = q.matrix(2);
    p.offsets_mm = o.matrix(3);
    if (confidence.is_none()) {
      p.confidence = Eigen::RowVectorXd::Ones(q.n);
    } else {
      const Rows<double> c =
          rows_any<double>(as_array(confidence).attr("reshape")(-1, 1), 1, "network confidence");
      p.confidence.resize(c.n);
      for (Eigen::Index i = 0; i < c.n; ++i) p.confidence[i] = c.data[i * c.stride];
    }
    p.presence = presence.is_none() ? 1.0 : presence.cast<double>();
    return p;
  }

 private:
  py::object fn_;
  CropOptions options_;
};

/// The crop options `network` says it needs: its attribute `crop_options`, a mapping (or a
/// callable returning one) with any of the keys width, height and margin; CropOptions' defaults
/// for the rest, or for all of them where the network has no such attribute.
CropOptions network_crop_options(const py::object& network) {
  CropOptions o;
  if (!py::hasattr(network, "crop_options")) return o;
  py::object options = network.attr("crop_options");
  if (PyCallable_Check(options.ptr())) options = options();
  const py::object mapping = py::module_::import("collections.abc").attr("Mapping");
  if (!py::isinstance(options, mapping)) {
    throw py::type_error(
        "network.crop_options must be a mapping (or return one) with the keys "
        "width, height, margin; got " +
        std::string(py::str(options.get_type().attr("__name__"))));
  }
  for (const auto& item : options.attr("items")()) {
    const auto kv = py::reinterpret_borrow<py::tuple>(item);
    const std::string key = py::str(kv[0]);
    const py::handle value = kv[1];
    const std::string where = "network.crop_options['" + key + "']";
    if (key == "width" || key == "height") {
      if (!py::isinstance<py::int_>(value) || py::isinstance<py::bool_>(value)) {
        throw py::type_error(where + " must be an int");
      }
      (key == "width" ? o.width : o.height) = value.cast<int>();
    } else if (key == "margin") {
      if (!py::isinstance<py::float_>(value) && !py::isinstance<py::int_>(value)) {
        throw py::type_error(where + " must be a number");
      }
      o.margin = value.cast<double>();
    } else {
      throw py::value_error("network.crop_options: unknown key '" + key +
                            "' (known: width, height, margin)");
    }
  }
  return o;
}

py::dict estimate(const py::object& network, const Camera& input, const py::handle& image_obj,
                  const py::handle& box, const py::object& projection, double threshold_deg,
                  std::optional<int> width, std::optional<int> height, std::optional<double> margin,
                  const std::string& anti_alias) {
  py::array image = as_array(image_obj);
  if (!image.dtype().is(py::dtype::of<std::uint8_t>()) || image.ndim() != 3 ||
      image.shape(2) != 3) {
    throw py::type_error("estimate_person: the image must be an (H, W, 3) uint8 RGB array");
  }
  image = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(image);
  const ImageView<const std::uint8_t> view(static_cast<const std::uint8_t*>(image.data()),
                                           int(image.shape(1)), int(image.shape(0)), 3);
  CropOptions crop = network_crop_options(network);
  if (width) crop.width = *width;
  if (height) crop.height = *height;
  if (margin) crop.margin = *margin;
  PersonOptions o;
  if (!std::isfinite(threshold_deg)) throw py::value_error("threshold_deg must be finite");
  o.rule = HybridRule::degrees(threshold_deg);
  if (!projection.is_none()) o.projection = projection_arg(projection);
  o.warp.anti_alias = anti_alias_arg(anti_alias);
  PythonNetwork net(network, crop);
  const PersonEstimate e = estimate_person(net, input.d(), view, box_arg(box), o);
  py::dict d;
  d["box"] = e.box;
  d["projection"] = e.projection;
  d["mbba_deg"] = e.mbba_rad * 180.0 / EIGEN_PI;
  d["crop"] = Crop{e.crop, input.d(), Eigen::Vector2i(view.width, view.height)};
  py::array_t<std::uint8_t> crop_image({e.crop_rgb.height(), e.crop_rgb.width(), 3});
  std::copy(
      e.crop_rgb.data(),
      e.crop_rgb.data() + std::size_t(e.crop_rgb.width()) * std::size_t(e.crop_rgb.height()) * 3,
      crop_image.mutable_data());
  d["crop_image"] = crop_image;
  d["uv_crop"] = to_rows(e.prediction.uv_crop);
  d["offsets_mm"] = to_rows(e.prediction.offsets_mm);
  d["confidence"] = to_vector(e.prediction.confidence.transpose());
  d["presence"] = e.prediction.presence;
  d["joints_mm"] = to_rows(e.pose.joints);
  d["root_mm"] = to_vector(e.root_mm());
  d["residuals_mm"] = to_vector(e.pose.residuals.transpose());
  d["uv_input"] = to_rows(e.uv_input);
  d["uv_valid"] = to_flags(e.uv_valid);
  py::dict times;
  times["crop_camera_ms"] = e.times.crop_camera_ms;
  times["warp_ms"] = e.times.warp_ms;
  times["network_ms"] = e.times.network_ms;
  times["solve_ms"] = e.times.solve_ms;
  d["times"] = times;
  return d;
}

}  // namespace

void init_pipeline(py::module_& m) {
  const CropOptions crop;
  const PersonOptions person;
  const std::string crop_default = std::to_string(crop.width) + " x " +
                                   std::to_string(crop.height) + ", margin " +
                                   std::string(py::str(py::float_(crop.margin)));
  m.def("estimate_person", &estimate, py::arg("network"), py::arg("camera"), py::arg("image"),
        py::arg("box"), py::kw_only(), py::arg("projection") = py::none(),
        py::arg("threshold_deg") = 110.0, py::arg("width") = py::none(),
        py::arg("height") = py::none(), py::arg("margin") = py::none(),
        py::arg("anti_alias") = anti_alias_name(person.warp.anti_alias),
        (R"(The per-person pipeline: projection (fixed, or the hybrid rule on the box's MBBA with
threshold_deg), crop camera (width x height, margin), warp, network, absolute-pose solve. The
defaults are the C++ pipeline's (fishproj::estimate_person, PersonOptions).

network: a callable taking the crop, an (height, width, 3) uint8 RGB array, and returning
(uv_crop (J, 2) crop pixels with pixel centres at integers, offsets_mm (J, 3) metric 3D relative
to any root in the crop camera's axes[, confidence (J,)[, presence]]) or a dict with those keys;
it may run any runtime (cv2.dnn, onnxruntime, PyTorch). A network says the crop it needs, as a
C++ network's crop_options() does, with an attribute crop_options: a mapping, or a callable
returning one, with any of the keys 'width', 'height' (ints) and 'margin' (the room around the
box: its side midpoints land at 1 / (1 + margin) of the way from the crop centre to the
border); BlazePose's is {'width': 256, 'height': 256, 'margin': 0.25}. width, height and margin
given here override the network's; what neither gives is )" +
         crop_default + R"(. anti_alias: 'none', 'supersample'
or 'pyramid' (the pyramid level of the crop's zoom: as accurate as supersampling on BlazePose's
crops, at a seventh of the time). image: (H, W, 3) uint8 RGB seen by `camera`.
Returns a dict: box, projection, mbba_deg, crop (a CropCamera), crop_image, uv_crop,
offsets_mm, confidence, presence, joints_mm (J, 3, input camera frame), root_mm, residuals_mm,
uv_input (J, 2 image pixels), uv_valid, times (ms per stage).
Raises ValueError for a box outside the image or the lens or a bad crop option, TypeError for a
crop_options that is not a mapping of numbers, RuntimeError when the solve fails, and whatever
the network raises.)")
            .c_str());
}

}  // namespace fishproj::python
