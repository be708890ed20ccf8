// The XNNPACK runtime of the examples (examples/common/xnnpack_model.hpp) against OpenCV DNN:
//  - small ONNX graphs written here, which between them use every operator and layout rule the
//    adapter maps (the converter's RELU6 pattern, the pad and clamp folds, grouped and depthwise
//    filters, the three resize modes, depth to space, concatenation on the channels and on the
//    rows of a reshaped tensor), run by both on random input;
//  - each of the four BlazePose models (models/ of scripts/setup_models.sh) on the sample's
//    crops (or, for the person detector, the sample image and one of its pinhole views) and on
//    uniform noise, through the same adapters fishproj_pose uses;
//  - the errors: an operator or option the adapter cannot map fails at load, naming it.
// Where the models have not been made the model tests fail with the command that makes them.
#include <gtest/gtest.h>
#include <onnx/onnx_pb.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fishproj/camera/double_sphere.hpp>
#include <fishproj/interop/opencv.hpp>
#include <fishproj/pose/pipeline.hpp>
#include <fishproj/warp/views.hpp>
#include <fstream>
#include <opencv2/core/utility.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "blazepose_detector.hpp"
#include "crop_network.hpp"
#include "runtime.hpp"
#include "sample.hpp"
#include "xnnpack_model.hpp"

namespace {

using fishproj::examples::Runtime;
using fishproj::examples::XnnpackModel;
namespace sample = fishproj::examples::sample;

// ---------------------------------------------------------------------------------------------
// Small ONNX graphs.

/// An opset-13 ONNX graph with one float input "x", built node by node.
class Graph {
 public:
  explicit Graph(std::vector<std::int64_t> input_shape) {
    model_.set_ir_version(7);
    model_.add_opset_import()->set_version(13);
    auto* in = model_.mutable_graph()->add_input();
    in->set_name("x");
    auto* t = in->mutable_type()->mutable_tensor_type();
    t->set_elem_type(onnx::TensorProto::FLOAT);
    for (const auto d : input_shape) t->mutable_shape()->add_dim()->set_dim_value(d);
  }

  /// A node; returns its output's name (the node's name too).
  std::string node(const std::string& op, const std::vector<std::string>& inputs,
                   const std::vector<onnx::AttributeProto>& attributes = {}) {
    auto* n = model_.mutable_graph()->add_node();
    const std::string name = op + "_" + std::to_string(++count_);
    n->set_op_type(op);
    n->set_name(name);
    for (const auto& i : inputs) n->add_input(i);
    n->add_output(name);
    for (const auto& a : attributes) *n->add_attribute() = a;
    return name;
  }
  std::string floats(const std::vector<std::int64_t>& dims, const std::vector<float>& v) {
    auto* t = model_.mutable_graph()->add_initializer();
    t->set_name("c" + std::to_string(++count_));
    t->set_data_type(onnx::TensorProto::FLOAT);
    for (const auto d : dims) t->add_dims(d);
    for (const float f : v) t->add_float_data(f);
    return t->name();
  }
  /// Random float constant of `dims`, uniform in [-scale, scale].
  std::string random(const std::vector<std::int64_t>& dims, float scale = 1) {
    std::int64_t n = 1;
    for (const auto d : dims) n *= d;
    std::uniform_real_distribution<float> u(-scale, scale);
    std::vector<float> v(static_cast<std::size_t>(n));
    for (float& f : v) f = u(rng_);
    return floats(dims, v);
  }
  std::string ints(const std::vector<std::int64_t>& v) {
    auto* t = model_.mutable_graph()->add_initializer();
    t->set_name("c" + std::to_string(++count_));
    t->set_data_type(onnx::TensorProto::INT64);
    t->add_dims(std::int64_t(v.size()));
    for (const auto i : v) t->add_int64_data(i);
    return t->name();
  }
  /// A graph output (OpenCV's importer wants a shape; neither runtime reads it).
  void output(const std::string& name) {
    auto* o = model_.mutable_graph()->add_output();
    o->set_name(name);
    auto* t = o->mutable_type()->mutable_tensor_type();
    t->set_elem_type(onnx::TensorProto::FLOAT);
    t->mutable_shape()->add_dim()->set_dim_value(1);
  }
  std::string bytes() const { return model_.SerializeAsString(); }

 private:
  onnx::ModelProto model_;
  int count_ = 0;
  std::mt19937 rng_{7};
};

onnx::AttributeProto ints_attr(const std::string& name, const std::vector<std::int64_t>& v) {
  onnx::AttributeProto a;
  a.set_name(name);
  a.set_type(onnx::AttributeProto::INTS);
  for (const auto i : v) a.add_ints(i);
  return a;
}
onnx::AttributeProto int_attr(const std::string& name, std::int64_t v) {
  onnx::AttributeProto a;
  a.set_name(name);
  a.set_type(onnx::AttributeProto::INT);
  a.set_i(v);
  return a;
}
onnx::AttributeProto string_attr(const std::string& name, const std::string& v) {
  onnx::AttributeProto a;
  a.set_name(name);
  a.set_type(onnx::AttributeProto::STRING);
  a.set_s(v);
  return a;
}

/// Conv with `kernel` x `kernel` random weights (OpenCV's importer needs kernel_shape) that keep
/// the values' spread about `gain` times the input's.
std::string conv(Graph& g, const std::string& x, std::int64_t in, std::int64_t out,
                 std::int64_t kernel, std::int64_t group = 1, std::int64_t stride = 1,
                 std::int64_t pad = 0, float gain = 1.5f) {
  const float scale = gain / std::sqrt(float(in / group * kernel * kernel));
  return g.node(
      "Conv", {x, g.random({out, in / group, kernel, kernel}, scale), g.random({out})},
      {ints_attr("kernel_shape", {kernel, kernel}), ints_attr("strides", {stride, stride}),
       ints_attr("pads", {pad, pad, pad, pad}), int_attr("group", group)});
}

/// tools/tflite_to_onnx.py's RELU6: Relu(x) - Relu(x - 6).
std::string relu6(Graph& g, const std::string& x) {
  const std::string above = g.node("Sub", {x, g.floats({}, {6.0f})});
  return g.node("Sub", {g.node("Relu", {x}), g.node("Relu", {above})});
}

/// An NCHW activation as NHWC then flattened to [1, -1], as the converter writes 4-D outputs.
std::string flat(Graph& g, const std::string& x) {
  return g.node("Reshape",
                {g.node("Transpose", {x}, {ints_attr("perm", {0, 2, 3, 1})}), g.ints({1, -1})});
}

/// Random NCHW input of `shape` in [-1, 1], and its NHWC copy for XNNPACK.
cv::Mat random_input(const std::vector<int>& shape, unsigned seed) {
  cv::Mat blob(int(shape.size()), shape.data(), CV_32F);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1, 1);
  for (std::size_t i = 0; i < blob.total(); ++i) blob.ptr<float>()[i] = u(rng);
  return blob;
}
void to_nhwc(const cv::Mat& nchw, float* out) {
  const int c = nchw.size[1], h = nchw.size[2], w = nchw.size[3];
  for (int k = 0; k < c; ++k) {
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        out[(std::size_t(y) * std::size_t(w) + std::size_t(x)) * std::size_t(c) + std::size_t(k)] =
            nchw.ptr<float>()[(std::size_t(k) * std::size_t(h) + std::size_t(y)) * std::size_t(w) +
                              std::size_t(x)];
      }
    }
  }
}

/// Largest |a - b| and largest |b| over n values.
std::pair<double, double> max_diff(const float* a, const float* b, std::size_t n) {
  double d = 0, m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    d = std::max(d, std::abs(double(a[i]) - double(b[i])));
    m = std::max(m, std::abs(double(b[i])));
  }
  return {d, m};
}

/// Runs `g` on a random input of `shape` in both runtimes and compares every output. The bound,
/// 1e-5 of the largest value: these graphs have 2 to 8 layers of float32 sums of up to 200
/// terms; a wrong layout, padding or mode changes outputs by 1e-2 of it and more.
void expect_same_as_opencv(const Graph& g, const std::vector<int>& shape,
                           const std::vector<std::string>& outputs) {
  const std::string bytes = g.bytes();
  XnnpackModel x = XnnpackModel::from_bytes(bytes, outputs);
  const cv::Mat blob = random_input(shape, 11);
  to_nhwc(blob, x.input());
  x.run();
  cv::dnn::Net net = cv::dnn::readNetFromONNX(bytes.data(), bytes.size());
  net.setInput(blob, "x");
  std::vector<cv::Mat> outs;
  net.forward(outs, outputs);
  ASSERT_EQ(outs.size(), outputs.size());
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    ASSERT_EQ(x.output_size(i), outs[i].total()) << outputs[i];
    const auto [d, m] = max_diff(x.output(i), outs[i].ptr<float>(), outs[i].total());
    std::printf("%s: max |xnnpack - opencv| %.3g, largest |value| %.3g\n", outputs[i].c_str(), d,
                m);
    EXPECT_GT(m, 0.1) << outputs[i];
    EXPECT_LE(d, 1e-5 * m) << outputs[i];
  }
}

TEST(XnnpackGraph, ConvolutionsActivationsPadsAndAdds) {
  Graph g({1, 3, 17, 19});
  // Asymmetric zero pads (folded into the convolutions after them), the converter's RELU6 (one
  // clamp, folded too), a depthwise 5x5 with two outputs a channel, a grouped 1x1, a constant
  // added per channel, the sum of two activations, a Sub that is no clip pattern.
  const std::string p = g.node("Pad", {"x", g.ints({0, 0, 1, 0, 0, 0, 2, 1})});
  const std::string c1 = conv(g, p, 3, 8, 3, 1, 2, 0, 12.0f);  // about a third above 6
  const std::string r = relu6(g, c1);
  const std::string p2 = g.node("Pad", {r, g.ints({0, 0, 2, 0, 0, 0, 0, 2})});
  const std::string dw = g.node("Relu", {conv(g, conv(g, p2, 8, 8, 3), 8, 16, 5, 8, 1, 2)});
  const std::string grouped = conv(g, dw, 16, 8, 1, 2);
  const std::string added = g.node("Add", {grouped, g.random({8, 1, 1})});
  const std::string sum = g.node("Add", {added, r});
  const std::string other = g.node("Sigmoid", {g.node("Sub", {c1, g.floats({}, {0.5f})})});
  const std::string o1 = flat(g, sum), o2 = flat(g, other);
  g.output(o1);
  g.output(o2);
  expect_same_as_opencv(g, {1, 3, 17, 19}, {o1, o2});
}

TEST(XnnpackGraph, PoolingAndTheThreeResizeModes) {
  Graph g({1, 4, 10, 12});
  const auto resize = [&](const std::string& x, std::vector<std::int64_t> size, const char* mode) {
    return g.node(
        "Resize", {x, g.floats({0}, {}), g.floats({0}, {}), g.ints(size)},
        {string_attr("mode", "linear"), string_attr("coordinate_transformation_mode", mode)});
  };
  const std::string m1 = g.node("MaxPool", {"x"},
                                {ints_attr("kernel_shape", {3, 3}), ints_attr("strides", {2, 2}),
                                 ints_attr("pads", {1, 1, 1, 1})});
  const std::string r1 = resize(m1, {1, 4, 9, 13}, "half_pixel");
  const std::string r2 = resize(r1, {1, 4, 12, 8}, "align_corners");
  const std::string r3 = resize(r2, {1, 4, 24, 16}, "asymmetric");
  const std::string m2 =
      g.node("MaxPool", {r3}, {ints_attr("kernel_shape", {2, 2}), ints_attr("strides", {2, 2})});
  const std::string o = flat(g, g.node("Relu", {m2}));
  g.output(o);
  expect_same_as_opencv(g, {1, 4, 10, 12}, {o});
}

TEST(XnnpackGraph, DepthToSpaceAndConcatenations) {
  // The detector's shapes in small: a channel concatenation of a depth-to-space and a resized
  // branch, two heads reshaped to rows and concatenated along the rows.
  Graph g({1, 8, 6, 6});
  const std::string d2s = g.node("DepthToSpace", {conv(g, "x", 8, 16, 1)},
                                 {int_attr("blocksize", 2), string_attr("mode", "DCR")});
  const std::string up = g.node(
      "Resize",
      {conv(g, "x", 8, 4, 3, 1, 1, 1), g.floats({0}, {}), g.floats({0}, {}),
       g.ints({1, 4, 12, 12})},
      {string_attr("mode", "linear"), string_attr("coordinate_transformation_mode", "half_pixel")});
  const std::string cat = g.node("Concat", {d2s, up}, {int_attr("axis", 1)});
  const auto rows = [&](const std::string& x) {
    return g.node("Reshape", {g.node("Transpose", {x}, {ints_attr("perm", {0, 2, 3, 1})}),
                              g.ints({1, -1, 4})});
  };
  const std::string heads =
      g.node("Concat", {rows(conv(g, cat, 8, 8, 3, 1, 1, 1)), rows(conv(g, cat, 8, 4, 1))},
             {int_attr("axis", 1)});
  g.output(heads);
  expect_same_as_opencv(g, {1, 8, 6, 6}, {heads});
}

TEST(XnnpackGraph, ClipIsAClamp) {
  // OpenCV 4.6 does not read opset 13's Clip (min and max as inputs): against the clamp itself.
  Graph g({1, 2, 3, 5});
  const std::string c = g.node("Clip", {"x", g.floats({}, {-0.25f}), g.floats({}, {0.5f})});
  const std::string o = flat(g, c);
  g.output(o);
  XnnpackModel x = XnnpackModel::from_bytes(g.bytes(), {o});
  const cv::Mat blob = random_input({1, 2, 3, 5}, 3);
  to_nhwc(blob, x.input());
  std::vector<float> want(x.input(), x.input() + 30);
  for (float& v : want) v = std::clamp(v, -0.25f, 0.5f);
  x.run();
  ASSERT_EQ(x.output_size(0), 30u);
  for (std::size_t i = 0; i < 30; ++i) EXPECT_EQ(x.output(0)[i], want[i]) << i;
}

TEST(XnnpackGraph, FoldsClampsAndPadsIntoTheConvolutions) {
  Graph g({1, 3, 9, 9});
  const std::string p = g.node("Pad", {"x", g.ints({0, 0, 0, 1, 0, 0, 1, 0})});
  const std::string o = flat(g, relu6(g, conv(g, relu6(g, conv(g, p, 3, 4, 3, 1, 2)), 4, 4, 3, 4)));
  g.output(o);
  const XnnpackModel x = XnnpackModel::from_bytes(g.bytes(), {o});
  std::vector<std::string> kinds;
  for (const auto& n : x.nodes()) kinds.push_back(n.kind);
  EXPECT_EQ(kinds, (std::vector<std::string>{"convolution 3x3", "depthwise 3x3", "reshape"}));
}

// ---------------------------------------------------------------------------------------------
// Errors at load.

std::string load_error(const std::string& bytes, const std::vector<std::string>& outputs) {
  try {
    XnnpackModel::from_bytes(bytes, outputs, 1, "the test model");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(XnnpackErrors, AnOperatorItCannotMapIsNamedAtLoad) {
  Graph g({1, 3, 8, 8});
  const std::string o = g.node("Softmax", {conv(g, "x", 3, 4, 1)});
  g.output(o);
  const std::string e = load_error(g.bytes(), {o});
  EXPECT_NE(e.find("the test model: cannot run operator Softmax (node 'Softmax_4')"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("the adapter maps Add, Clip, Concat"), std::string::npos) << e;
}

TEST(XnnpackErrors, AnOptionItCannotMapIsNamedAtLoad) {
  struct Case {
    std::string op;
    std::vector<onnx::AttributeProto> attributes;
    std::string message;
  };
  const std::vector<Case> cases{
      {"MaxPool",
       {ints_attr("kernel_shape", {2, 2}), int_attr("ceil_mode", 1)},
       "MaxPool node 'MaxPool_1' with XNNPACK: ceil_mode 1 is not supported"},
      {"Transpose", {ints_attr("perm", {0, 1, 3, 2})}, "perm [0, 1, 3, 2] of a 4-D activation"},
      {"DepthToSpace",
       {int_attr("blocksize", 2), string_attr("mode", "CRD")},
       "DepthToSpace node 'DepthToSpace_1' with XNNPACK: mode 'CRD'"},
      {"Relu", {int_attr("alpha", 1)}, "Relu node 'Relu_1' with XNNPACK: attribute 'alpha'"},
  };
  for (const Case& c : cases) {
    Graph g({1, 4, 8, 8});
    const std::string y = g.node(c.op, {"x"}, c.attributes);
    const std::string o = flat(g, y);
    g.output(o);
    const std::string e = load_error(g.bytes(), {o});
    EXPECT_NE(e.find(c.message), std::string::npos) << e;
  }
  // Resize's mode, and a 4-D NCHW activation as an output.
  Graph g({1, 4, 8, 8});
  const std::string r =
      g.node("Resize", {"x", g.floats({0}, {}), g.floats({0}, {}), g.ints({1, 4, 16, 16})},
             {string_attr("mode", "nearest")});
  g.output(r);
  const std::string e = load_error(g.bytes(), {r});
  EXPECT_NE(e.find("mode 'nearest' (only linear is supported)"), std::string::npos) << e;
  Graph h({1, 4, 8, 8});
  const std::string c = conv(h, "x", 4, 4, 1);
  h.output(c);
  const std::string f = load_error(h.bytes(), {c});
  EXPECT_NE(f.find("is a 4-D activation, NCHW in ONNX and NHWC here"), std::string::npos) << f;
}

TEST(XnnpackErrors, FilesAndModelsItCannotRead) {
  EXPECT_NE(load_error("not a model", {}).find("is not an ONNX model"), std::string::npos);
  Graph g({1, 3, 4, 4});
  const std::string o = flat(g, g.node("Relu", {"x"}));
  g.output(o);
  EXPECT_NE(load_error(g.bytes(), {"nothing"}).find("no output named 'nothing'"),
            std::string::npos);
  try {
    XnnpackModel("/nonexistent/model.onnx", {});
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'/nonexistent/model.onnx' not found"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(XnnpackModel::from_bytes(g.bytes(), {o}, 0), std::invalid_argument);
  // Sizes no model has: refused at load, before any buffer is sized by them.
  Graph h({1, 3, 4, 4});
  const std::string p = flat(h, h.node("Pad", {"x", h.ints({0, 0, 0, 0, 0, 0, 1LL << 40, 0})}));
  h.output(p);
  EXPECT_NE(load_error(h.bytes(), {p}).find("Pad node 'Pad_2' with XNNPACK: pads"),
            std::string::npos)
      << load_error(h.bytes(), {p});
  Graph k({1, 3, 4, 4});
  const std::string r =
      k.node("Reshape", {k.node("Transpose", {"x"}, {ints_attr("perm", {0, 2, 3, 1})}),
                         k.ints({1LL << 33, 1LL << 33, -1})});
  k.output(r);
  EXPECT_NE(load_error(k.bytes(), {r}).find("Reshape node 'Reshape_3' with XNNPACK: shape"),
            std::string::npos)
      << load_error(k.bytes(), {r});
}

TEST(XnnpackErrors, AMachineWhereXnnpackCannotInitialiseIsToldSo) {
  // xnn_initialize() fails only on processors without SSE2 (x86) or NEON (ARM); the message the
  // adapter throws then:
  const std::string m =
      fishproj::examples::detail::xnnpack_init_message(5 /* xnn_status_unsupported_hardware */);
  EXPECT_NE(m.find("XNNPACK cannot initialise on this machine (xnn_initialize: unsupported "
                   "hardware): the processor lacks"),
            std::string::npos)
      << m;
  EXPECT_NE(fishproj::examples::detail::xnnpack_init_message(6).find("out of memory"),
            std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// The BlazePose models.

const std::string kModelDir = FISHPROJ_MODEL_DIR;

bool have_model(const std::string& file) {
  return std::filesystem::is_regular_file(kModelDir + "/" + file);
}
#define REQUIRE_MODEL(file)                                 \
  ASSERT_TRUE(have_model(file)) << kModelDir << "/" << file \
                                << " is missing: make it with bash scripts/setup_models.sh"

cv::Mat noise_rgb(int size, unsigned seed) {
  cv::Mat m(size, size, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

/// The sample fisheye image (sample.hpp) and its people's crops as fishproj_pose makes them:
/// both people through the PH crop the hybrid rule picks for them, the full-view person also
/// through DS; and a crop of uniform noise.
struct Sample {
  cv::Mat fisheye;  ///< 8-bit RGB
  std::vector<std::string> names;
  std::vector<cv::Mat> crops;  ///< 256 x 256 8-bit RGB
};

const Sample& the_sample() {
  static const Sample s = [] {
    Sample out;
    const cv::Mat bgr = cv::imread(sample::kPhotoPath, cv::IMREAD_COLOR);
    if (bgr.empty()) return out;
    cv::Mat photo;
    cv::cvtColor(bgr, photo, cv::COLOR_BGR2RGB);
    const Eigen::Matrix3d R = sample::sample_rotation();
    const auto fish = sample::render_fisheye(fishproj::interop::view<const std::uint8_t>(photo), R);
    out.fisheye = fishproj::interop::to_mat(fish.view()).clone();
    const fishproj::DoubleSphere<double> lens = sample::fisheye_camera();
    fishproj::CropOptions options;
    options.width = options.height = 256;
    options.margin = 0.25;  // BlazePoseNetwork::crop_options()
    const std::vector<std::pair<std::string, fishproj::Box>> people{
        {"full view", sample::fisheye_box(sample::full_view_box(), R)},
        {"close-up", sample::fisheye_box(sample::close_up_box(), R)}};
    for (const auto& [name, box] : people) {
      for (const auto p : {fishproj::Projection::kPinhole, fishproj::Projection::kDoubleSphere}) {
        if (name == "close-up" && p != fishproj::Projection::kPinhole) continue;
        const auto crop = fishproj::make_crop_camera(lens, sample::fisheye_size(), box, p, options);
        const auto img = fishproj::warp_crop(std::as_const(fish).view(), crop, lens,
                                             fishproj::PersonOptions().warp);
        out.names.push_back(name + ", " + std::string(fishproj::short_name(p)) + " crop");
        out.crops.push_back(fishproj::interop::to_mat(img.view()).clone());
      }
    }
    out.names.push_back("uniform noise");
    out.crops.push_back(noise_rgb(256, 5));
    return out;
  }();
  return s;
}

/// The bound of the model tests: XNNPACK and OpenCV DNN round each of the 100 to 300 float32
/// layers differently (other summation orders, clamps fused into the convolutions, implicit
/// padding), and the network carries those differences to its outputs. Measured (this file's
/// output): up to 3.9e-5 of max(1, the output's largest |value|); each runtime's own difference
/// from the float64 reference of tools/tflite_reference.py is of the same order (OpenCV's:
/// docs/network.md). A mapping fault (a filter laid out wrongly, a padding or resize mode off)
/// moves the outputs by 1e-2 of it or more.
constexpr double kModelBound = 1e-4;

void expect_outputs_agree(const std::vector<std::string>& names, const float* const* xnn,
                          const std::vector<cv::Mat>& cv_out, const std::string& what) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto [d, m] = max_diff(xnn[i], cv_out[i].ptr<float>(), cv_out[i].total());
    std::printf("%-40s %-16s max |xnnpack - opencv| %.2e, largest |value| %.3g, ratio %.2e\n",
                what.c_str(), names[i].c_str(), d, m, d / std::max(1.0, m));
    EXPECT_LE(d, kModelBound * std::max(1.0, m)) << what << ", " << names[i];
  }
}

/// The ONNX nodes of a model file: how many Conv nodes, and how many Pad nodes that pad the
/// channels (heavy's residual adds onto more channels), which no convolution can take.
std::pair<int, int> convs_and_channel_pads(const std::string& path) {
  onnx::ModelProto m;
  std::ifstream f(path, std::ios::binary);
  EXPECT_TRUE(m.ParseFromIstream(&f)) << path;
  int convs = 0, channel_pads = 0;
  for (const auto& n : m.graph().node()) {
    convs += n.op_type() == "Conv";
    if (n.op_type() != "Pad") continue;
    for (const auto& t : m.graph().initializer()) {
      if (t.name() != n.input(1)) continue;
      std::vector<std::int64_t> p(std::size_t(t.raw_data().size() / 8));
      std::memcpy(p.data(), t.raw_data().data(), t.raw_data().size());
      channel_pads += p.size() == 8 && (p[1] != 0 || p[5] != 0);
    }
  }
  return {convs, channel_pads};
}

class XnnpackLandmarks : public ::testing::TestWithParam<std::string> {};

TEST_P(XnnpackLandmarks, AgreesWithOpenCvDnnOnTheSampleAndOnNoise) {
  const std::string variant = GetParam();
  REQUIRE_MODEL("blazepose_" + variant + ".onnx");
  const Sample& s = the_sample();
  ASSERT_FALSE(s.fisheye.empty()) << sample::kPhotoPath << " (Debian's opencv-doc) is missing";
  cv::setNumThreads(1);
  fishproj::examples::BlazePoseNetwork cv_net(kModelDir, variant, Runtime::kOpenCV);
  fishproj::examples::BlazePoseNetwork xnn_net(kModelDir, variant, Runtime::kXnnpack);
  EXPECT_EQ(xnn_net.runtime(), Runtime::kXnnpack);
  for (std::size_t k = 0; k < s.crops.size(); ++k) {
    const auto view = fishproj::interop::view<const std::uint8_t>(s.crops[k]);
    const std::vector<cv::Mat> a = cv_net.run(view), b = xnn_net.run(view);
    ASSERT_EQ(a.size(), 3u);
    ASSERT_EQ(b.size(), 3u);
    std::vector<const float*> xnn;
    for (std::size_t i = 0; i < 3; ++i) {
      ASSERT_EQ(a[i].total(), b[i].total());
      xnn.push_back(b[i].ptr<float>());
    }
    expect_outputs_agree({"landmarks", "presence", "world_landmarks"}, xnn.data(), a,
                         variant + ", " + s.names[k]);
    // What fishproj_pose uses of them: the 2D joints and the 3D offsets.
    const auto pa = cv_net.predict(view), pb = xnn_net.predict(view);
    EXPECT_LT((pa.uv_crop - pb.uv_crop).cwiseAbs().maxCoeff(), 0.05) << s.names[k];
    EXPECT_LT((pa.offsets_mm - pb.offsets_mm).cwiseAbs().maxCoeff(), 0.5) << s.names[k];
  }
}

TEST_P(XnnpackLandmarks, EveryClampAndRowPadIsFoldedIntoAConvolution) {
  const std::string variant = GetParam();
  REQUIRE_MODEL("blazepose_" + variant + ".onnx");
  const std::string path = kModelDir + "/blazepose_" + variant + ".onnx";
  const XnnpackModel m(path, {"landmarks", "presence", "world_landmarks"});
  int convolutions = 0, pads = 0;
  for (const auto& n : m.nodes()) {
    EXPECT_NE(n.kind, "clamp") << n.source;
    EXPECT_NE(n.kind, "subtract") << n.source;
    convolutions += n.kind.rfind("convolution", 0) == 0 || n.kind.rfind("depthwise", 0) == 0;
    pads += n.kind == "pad";
  }
  const auto [convs, channel_pads] = convs_and_channel_pads(path);
  EXPECT_EQ(convolutions, convs);
  EXPECT_EQ(pads, channel_pads);
}

INSTANTIATE_TEST_SUITE_P(BlazePose, XnnpackLandmarks, ::testing::Values("lite", "full", "heavy"));

TEST(XnnpackDetector, AgreesWithOpenCvDnnOnTheSampleAndOnNoise) {
  REQUIRE_MODEL("blazepose_detector.onnx");
  const Sample& s = the_sample();
  ASSERT_FALSE(s.fisheye.empty()) << sample::kPhotoPath << " (Debian's opencv-doc) is missing";
  cv::setNumThreads(1);
  const std::string path = kModelDir + "/blazepose_detector.onnx";
  const std::vector<std::string> outputs{"regressors", "scores"};
  XnnpackModel x(path, outputs);
  cv::dnn::Net net = fishproj::examples::detail::load_onnx(path, "");
  // The detector's inputs: the whole sample image, the level pinhole view that looks nearest
  // the full-view person, uniform noise; letterboxed as BlazePoseDetector does.
  fishproj::ViewOptions vo;
  vo.set = fishproj::ViewSet::kPinhole;
  vo.up = Eigen::Vector3d(0, -1, 0);
  const auto views = fishproj::make_views(sample::fisheye_camera(), sample::fisheye_size(), vo);
  ASSERT_FALSE(views.empty());
  const Eigen::Vector3d person =
      sample::sample_rotation() * sample::photo_ray(sample::full_view_box().center());
  std::size_t nearest = 0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const Eigen::Vector3d a = views[i].R_crop_cam * person, b = views[nearest].R_crop_cam * person;
    if (a.z() / a.norm() > b.z() / b.norm()) nearest = i;
  }
  const auto fish = fishproj::interop::view<const std::uint8_t>(s.fisheye);
  const auto view_img =
      fishproj::warp_crop(fish, views[nearest], sample::fisheye_camera(), fishproj::WarpOptions{});
  const std::vector<std::pair<std::string, cv::Mat>> images{
      {"detector, the sample image", s.fisheye},
      {"detector, a pinhole view", fishproj::interop::to_mat(view_img.view()).clone()},
      {"detector, uniform noise", noise_rgb(224, 9)}};
  for (const auto& [name, image] : images) {
    const auto lb = fishproj::examples::letterbox(image, 224, 224, cv::Scalar::all(127.5));
    const cv::Mat blob = cv::dnn::blobFromImage(lb.input, 1.0 / 127.5, cv::Size(),
                                                cv::Scalar::all(127.5), false, false, CV_32F);
    fishproj::examples::detail::fill_input(lb.input.data, 224, 224, lb.input.step, x, 1.0 / 127.5,
                                           127.5);
    // The adapter's input is OpenCV's blob, value for value (NHWC against NCHW).
    std::vector<float> nhwc(224 * 224 * 3);
    to_nhwc(blob, nhwc.data());
    ASSERT_TRUE(std::equal(nhwc.begin(), nhwc.end(), x.input())) << name;
    x.run();
    net.setInput(blob, "input");
    std::vector<cv::Mat> outs;
    net.forward(outs, outputs);
    const float* xnn[] = {x.output(0), x.output(1)};
    expect_outputs_agree(outputs, xnn, outs, name);
  }
  // Through BlazePoseDetector, on the pinhole view: the same people.
  const fishproj::examples::BlazePoseDetector a(path, {}, Runtime::kOpenCV),
      b(path, {}, Runtime::kXnnpack);
  const auto ca = a.candidates(images[1].second), cb = b.candidates(images[1].second);
  ASSERT_EQ(ca.size(), cb.size());
  ASSERT_FALSE(ca.empty());
  for (std::size_t i = 0; i < ca.size(); ++i) {
    EXPECT_NEAR(ca[i].score, cb[i].score, 1e-5);
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_LT((ca[i].keypoints[k] - cb[i].keypoints[k]).norm(), 0.01) << i << " " << k;
    }
  }
}

TEST(XnnpackModel, TheSameOutputsWithAnyNumberOfThreads) {
  REQUIRE_MODEL("blazepose_full.onnx");
  const std::string path = kModelDir + "/blazepose_full.onnx";
  XnnpackModel one(path, {}, 1), two(path, {}, 2);
  EXPECT_EQ(two.threads(), 2);
  const cv::Mat noise = noise_rgb(256, 21);
  for (XnnpackModel* m : {&one, &two}) {
    fishproj::examples::detail::fill_input(noise.data, 256, 256, noise.step, *m, 1.0 / 255, 0);
    m->run();
  }
  ASSERT_EQ(one.output_count(), 3u);  // all of the graph's outputs
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(one.output_name(i), two.output_name(i));
    EXPECT_TRUE(std::equal(one.output(i), one.output(i) + one.output_size(i), two.output(i)))
        << one.output_name(i);
  }
}

TEST(XnnpackModel, TimesEachNodeOnTheValuesOfTheRun) {
  REQUIRE_MODEL("blazepose_lite.onnx");
  XnnpackModel m(kModelDir + "/blazepose_lite.onnx", {"landmarks", "world_landmarks"});
  EXPECT_EQ(m.input_name(), "input");
  EXPECT_EQ(m.input_shape(), (std::vector<std::size_t>{1, 256, 256, 3}));
  EXPECT_EQ(m.output_shape(0), (std::vector<std::size_t>{1, 195}));
  const cv::Mat a = noise_rgb(256, 4), b = noise_rgb(256, 8);
  fishproj::examples::detail::fill_input(a.data, 256, 256, a.step, m, 1.0 / 255, 0);
  m.run();
  const std::vector<float> landmarks(m.output(0), m.output(0) + 195);
  fishproj::examples::detail::fill_input(b.data, 256, 256, b.step, m, 1.0 / 255, 0);
  m.run();
  ASSERT_FALSE(std::equal(landmarks.begin(), landmarks.end(), m.output(0)));
  // The nodes one by one, each in a runtime of its own, on input a: a's outputs.
  fishproj::examples::detail::fill_input(a.data, 256, 256, a.step, m, 1.0 / 255, 0);
  const std::vector<double> ms = m.time_nodes(1);
  ASSERT_EQ(ms.size(), m.nodes().size());
  double total = 0;
  for (const double t : ms) {
    EXPECT_GT(t, 0.0);
    total += t;
  }
  EXPECT_LT(total, 1e4);
  EXPECT_TRUE(std::equal(landmarks.begin(), landmarks.end(), m.output(0)));
}

}  // namespace
