// fishproj — wide-angle camera geometry. BSD-3-Clause.
// Crop cameras, warps and point transfer of the Python module.
#include <pybind11/stl.h>

#include <cctype>
#include <optional>
#include <stdexcept>

#include "bindings.hpp"
#include "fishproj/warp/fused_warp.hpp"
#include "fishproj/warp/warp_map.hpp"

namespace fishproj::python {

Projection projection_arg(const py::handle& obj) {
  if (py::isinstance<py::str>(obj)) {
    std::string name = obj.cast<std::string>();
    for (char& c : name) c = char(std::toupper(static_cast<unsigned char>(c)));
    try {
      return parse_projection(name);
    } catch (const std::invalid_argument&) {
      throw py::value_error("unknown projection '" + obj.cast<std::string>() +
                            "' (known: 'PH', 'EF', 'DS', 'CC', 'EC')");
    }
  }
  if (py::isinstance<Projection>(obj)) return obj.cast<Projection>();
  throw py::type_error("projection: expected a fishproj.Projection or a name such as 'DS'");
}

Box box_arg(const py::handle& obj) {
  if (py::isinstance<Box>(obj)) return obj.cast<Box>();
  const Rows<double> r =
      rows_any<double>(as_array(obj).attr("reshape")(1, -1), 4, "box (x, y, width, height)");
  if (r.n != 1) throw py::value_error("box: expected (x, y, width, height)");
  return Box{r.data[0], r.data[1], r.data[2], r.data[3]};
}

AntiAlias anti_alias_arg(const std::string& name) {
  for (const AntiAlias a : {AntiAlias::kNone, AntiAlias::kSupersample, AntiAlias::kPyramid}) {
    if (name == anti_alias_name(a)) return a;
  }
  throw py::value_error("anti_alias: expected 'none', 'supersample' or 'pyramid', got '" + name +
                        "'");
}

const char* anti_alias_name(AntiAlias a) {
  switch (a) {
    case AntiAlias::kNone:
      return "none";
    case AntiAlias::kSupersample:
      return "supersample";
    case AntiAlias::kPyramid:
      return "pyramid";
  }
  return "?";
}

namespace {

Eigen::Vector2i size_arg(const py::handle& obj, const char* what) {
  const auto v = obj.cast<std::vector<long long>>();
  if (v.size() != 2 || v[0] < 1 || v[1] < 1 || v[0] > (1 << 24) || v[1] > (1 << 24)) {
    throw py::value_error(std::string(what) + ": expected (width, height), both positive");
  }
  return {int(v[0]), int(v[1])};
}

Crop make_crop(const Camera& input, const py::handle& image_size, const py::handle& box,
               const py::handle& projection, int width, int height, double margin,
               const py::object& up, const py::object& ds_xi_alpha) {
  CropOptions o;
  o.width = width;
  o.height = height;
  o.margin = margin;
  if (!up.is_none()) {
    const Rows<double> u = rows_any<double>(as_array(up).attr("reshape")(1, -1), 3, "up");
    o.up = Eigen::Vector3d(u.data[0], u.data[1], u.data[2]);
  }
  if (!ds_xi_alpha.is_none()) {
    const Rows<double> u =
        rows_any<double>(as_array(ds_xi_alpha).attr("reshape")(1, -1), 2, "ds_xi_alpha");
    o.ds_xi_alpha = Eigen::Vector2d(u.data[0], u.data[1]);
  }
  const Eigen::Vector2i size = size_arg(image_size, "image_size");
  Crop c{make_crop_camera(input.d(), size, box_arg(box), projection_arg(projection), o), input.d(),
         size};
  return c;
}

constexpr BatchNames kToInputNames{"to_input", "uv", "uv_input", ""};
constexpr BatchNames kFromInputNames{"from_input", "uv", "uv_crop", ""};

/// Crop -> input (to_input = true) or input -> crop pixels of every row of `uv`.
py::tuple transfer(const Crop& c, const py::handle& obj, bool to_input, const py::handle& out) {
  const py::array a = as_array(obj);
  const Rows<double> in = rows_any<double>(a, 2, to_input ? "to_input: uv" : "from_input: uv");
  const BatchOutputs<double> o =
      batch_outputs<double>(to_input ? kToInputNames : kFromInputNames, in.n, 2, 0, false, out, a);
  {
    py::gil_scoped_release release;
    for (Eigen::Index i = 0; i < in.n; ++i) {
      const Eigen::Map<const Eigen::Vector2d> p(in.data + i * in.stride);
      Eigen::Map<Eigen::Vector2d> q(o.values_data + i * o.values_stride);
      o.valid_data[i] =
          to_input ? crop_to_input(c.crop, c.input, p, q) : input_to_crop(c.crop, c.input, p, q);
    }
  }
  return o.result();
}

/// A read-only view of an (H, W) or (H, W, C) image array; copied when its pixels are not
/// interleaved rows (a step inside a row, or channels apart).
template <class E>
ImageView<const E> image_view(py::array& a) {
  if (a.ndim() != 2 && a.ndim() != 3) {
    throw py::value_error("image: expected an (H, W) or (H, W, C) array, got " +
                          std::to_string(a.ndim()) + " dimensions");
  }
  const int channels = a.ndim() == 3 ? int(a.shape(2)) : 1;
  if (channels != 1 && channels != 3 && channels != 4) {
    throw py::value_error("image: expected 1, 3 or 4 channels, got " + std::to_string(channels));
  }
  if (a.shape(0) < 1 || a.shape(1) < 1 || a.shape(0) > (1 << 24) || a.shape(1) > (1 << 24)) {
    throw py::value_error("image: width and height must be positive");
  }
  const py::ssize_t item = sizeof(E);
  const bool interleaved = (a.ndim() == 2 || a.strides(2) == item) &&
                           a.strides(1) == channels * item && a.strides(0) > 0 &&
                           a.strides(0) % item == 0 && a.strides(0) >= a.shape(1) * channels * item;
  if (!interleaved) a = py::array_t<E, py::array::c_style | py::array::forcecast>::ensure(a);
  return ImageView<const E>(static_cast<const E*>(a.data()), int(a.shape(1)), int(a.shape(0)),
                            channels, std::ptrdiff_t(a.strides(0)));
}

template <class E>
py::array warp_typed(py::array a, const Crop& c, const WarpOptions& o) {
  const ImageView<const E> src = image_view<E>(a);
  std::vector<py::ssize_t> shape{c.crop.height, c.crop.width};
  if (a.ndim() == 3) shape.push_back(src.channels);
  py::array_t<E> out(shape);
  const ImageView<E> dst(out.mutable_data(), c.crop.width, c.crop.height, src.channels);
  if (src.width != c.image_size.x() || src.height != c.image_size.y()) {
    throw py::value_error("warp_crop: the image is " + std::to_string(src.width) + "x" +
                          std::to_string(src.height) + ", the crop was made for " +
                          std::to_string(c.image_size.x()) + "x" +
                          std::to_string(c.image_size.y()));
  }
  py::gil_scoped_release release;
  warp_crop(src, c.crop, c.input, dst, o);
  return std::move(out);
}

py::array warp(const py::handle& image, const Crop& c, const std::string& anti_alias,
               const py::object& border, bool exact) {
  WarpOptions o;
  o.anti_alias = anti_alias_arg(anti_alias);
  if (exact) o.map.mode = MapMode::kExact;
  if (!border.is_none()) {
    const auto b = border.cast<std::vector<double>>();
    if (b.empty() || b.size() > 4) throw py::value_error("border: expected 1 to 4 values");
    for (std::size_t k = 0; k < 4; ++k) o.sample.border[k] = b[std::min(k, b.size() - 1)];
  }
  py::array a = as_array(image);
  if (a.dtype().is(py::dtype::of<std::uint8_t>())) return warp_typed<std::uint8_t>(a, c, o);
  if (a.dtype().is(py::dtype::of<float>())) return warp_typed<float>(a, c, o);
  throw py::type_error("warp_crop: expected a uint8 or float32 image, got dtype " +
                       std::string(py::str(a.dtype())));
}

py::tuple warp_map(const Crop& c, bool exact) {
  MapOptions o;
  if (exact) o.mode = MapMode::kExact;
  WarpMap map;
  {
    py::gil_scoped_release release;
    map = make_warp_map(c.crop, c.input, c.image_size, o);
  }
  py::array_t<float> x({map.height, map.width}), y({map.height, map.width});
  py::array_t<bool> valid({map.height, map.width});
  std::copy(map.x.begin(), map.x.end(), x.mutable_data());
  std::copy(map.y.begin(), map.y.end(), y.mutable_data());
  std::transform(map.valid.begin(), map.valid.end(), valid.mutable_data(),
                 [](std::uint8_t v) { return v != 0; });
  return py::make_tuple(x, y, valid);
}

}  // namespace

void init_crops(py::module_& m) {
  py::enum_<Projection>(m, "Projection", "The crop projections of the paper.")
      .value("PH", Projection::kPinhole)
      .value("EF", Projection::kEquidistant)
      .value("DS", Projection::kDoubleSphere)
      .value("CC", Projection::kCentralCylindrical)
      .value("EC", Projection::kEquidistantCylindrical);

  py::class_<Box>(m, "Box", R"(An axis-aligned box in input-image pixels: top-left corner (x, y)
and size. With pixel centres at integer coordinates, a box around pixels 10..19 has x = 9.5,
width = 10. Functions that take a box also take a sequence (x, y, width, height).)")
      .def(py::init([](double x, double y, double w, double h) {
             return Box{x, y, w, h};
           }),
           py::arg("x"), py::arg("y"), py::arg("width"), py::arg("height"))
      .def_readwrite("x", &Box::x)
      .def_readwrite("y", &Box::y)
      .def_readwrite("width", &Box::width)
      .def_readwrite("height", &Box::height)
      .def_property_readonly(
          "center", [](const Box& b) { return to_vector(b.center()); }, "(x, y) of the centre.")
      .def("__repr__", [](const Box& b) {
        return "fishproj.Box(" + std::string(py::str(py::float_(b.x))) + ", " +
               std::string(py::str(py::float_(b.y))) + ", " +
               std::string(py::str(py::float_(b.width))) + ", " +
               std::string(py::str(py::float_(b.height))) + ")";
      });

  py::class_<Crop>(m, "CropCamera", R"(The virtual camera of a person crop (make_crop_camera()):
the output model, R_crop_cam (p_crop = R_crop_cam @ p_cam), its size, and the input camera and
image size it was made for.)")
      .def_property_readonly(
          "camera", [](const Crop& c) { return wrap_camera(c.crop.camera); },
          "The crop's own camera model (focal length in pixels, principal point at the centre).")
      .def_property_readonly(
          "R_crop_cam", [](const Crop& c) { return to_matrix(c.crop.R_crop_cam); },
          "3x3 rotation from the input camera frame into the crop frame.")
      .def_property_readonly("width", [](const Crop& c) { return c.crop.width; })
      .def_property_readonly("height", [](const Crop& c) { return c.crop.height; })
      .def_property_readonly("projection", [](const Crop& c) { return c.crop.projection; })
      .def_property_readonly(
          "input", [](const Crop& c) { return wrap_camera(c.input); }, "The input camera.")
      .def_property_readonly(
          "image_size",
          [](const Crop& c) { return py::make_tuple(c.image_size.x(), c.image_size.y()); },
          "(width, height) of the input image.")
      .def(
          "to_input",
          [](const Crop& c, const py::handle& uv, const py::handle& out) {
            return transfer(c, uv, true, out);
          },
          py::arg("uv"), py::kw_only(), py::arg("out") = py::none(),
          "Crop pixels (N, 2) to input-image pixels: (uv_input, valid) float64 and bool; valid "
          "is False where either model is invalid. out: (uv_input, valid) arrays to write "
          "into, with Camera.project's rules.")
      .def(
          "from_input",
          [](const Crop& c, const py::handle& uv, const py::handle& out) {
            return transfer(c, uv, false, out);
          },
          py::arg("uv"), py::kw_only(), py::arg("out") = py::none(),
          "Input-image pixels (N, 2) to crop pixels: (uv_crop, valid); out as to_input's.");

  m.def("make_crop_camera", &make_crop, py::arg("input"), py::arg("image_size"), py::arg("box"),
        py::arg("projection"), py::arg("width") = 256, py::arg("height") = 256,
        py::arg("margin") = 0.0, py::arg("up") = py::none(), py::arg("ds_xi_alpha") = py::none(),
        R"(The crop camera for `box` in an image of image_size = (width, height) seen by `input`.

The crop looks at the box centre without roll (`up`: the up direction in the input camera's
frame, default (0, -1, 0)); its focal length puts the box's side midpoints inside the crop
(`margin` leaves extra room). projection: fishproj.Projection or 'PH', 'EF', 'DS', 'CC', 'EC';
ds_xi_alpha: the DS crop's (xi, alpha), by default the input's own when it is DS.
Raises ValueError for a NaN, empty or off-image box, or a box the models cannot see.)");
  m.def("warp_crop", &warp, py::arg("image"), py::arg("crop"), py::arg("anti_alias") = "none",
        py::arg("border") = py::none(), py::arg("exact") = false,
        R"(Warps `image` ((H, W) or (H, W, C) uint8 or float32, C = 1, 3 or 4; the size the crop
was made for) into a new crop-sized image of the same dtype, bilinear, `border` (one value or one
per channel, default 0) outside. anti_alias: 'none', 'supersample' or 'pyramid'; exact=True maps
every pixel exactly instead of the interpolated grid (within 0.05 px). GIL released.)");
  m.def("make_warp_map", &warp_map, py::arg("crop"), py::arg("exact") = false,
        R"(The backward map of the crop: (map_x, map_y, valid), each (height, width); map_x and
map_y are float32 input-image coordinates that cv2.remap(image, map_x, map_y, cv2.INTER_LINEAR)
takes; valid is True where the mapping is valid and on the image.)");
}

}  // namespace fishproj::python
