// Tests of the per-person pipeline (fishproj/pose/pipeline.hpp) with a geometric crop network
// that knows the person's true joints: the pipeline must give them back exactly for every
// projection, from box crops and from crops aligned to a region of interest, with a DS input
// and with UCM, EUCM, FOV, radtan and omni inputs fitted to it, carry the 2D joints into the
// input image, refuse bad boxes and malformed network output with clear errors, and, for the
// people of one image, list the failure of one person and go on with the others.
#include <gtest/gtest.h>

#include <cmath>
#include <fishproj/calib/convert.hpp>
#include <fishproj/pose/pipeline.hpp>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "lenses.hpp"
#include "skeleton.hpp"

namespace fishproj {
namespace {

using examples::h36m::kNumJoints;

/// A crop network that sees the truth: it rebuilds the crop camera the pipeline builds (same
/// box, projection and options) and reports each joint projected into the crop and its offset
/// from the pelvis in the crop frame. It also checks that the crop it gets has its size.
template <class Camera>
struct OracleNetwork {
  const Camera& input;
  Eigen::Vector2i image_size;
  Box box;
  Projection projection;
  examples::Pose joints_cam;
  std::optional<RayRoi> roi = std::nullopt;  // the crop is the region's, not the box's
  int calls = 0;
  bool bad_sizes = false;   // report one 3D joint fewer than 2D joints
  bool not_finite = false;  // report a NaN joint
  double presence = 1;

  CropOptions crop_options() const {
    CropOptions o;
    o.margin = 0.25;
    return o;
  }
  CropPrediction predict(const ImageView<const std::uint8_t>& crop_rgb) {
    ++calls;
    EXPECT_EQ(crop_rgb.width, 256);
    EXPECT_EQ(crop_rgb.height, 256);
    EXPECT_EQ(crop_rgb.channels, 3);
    const auto crop = roi ? make_crop_camera(input, *roi, projection, crop_options())
                          : make_crop_camera(input, image_size, box, projection, crop_options());
    CropPrediction p;
    const Eigen::Matrix3Xd in_crop = crop.R_crop_cam * joints_cam;
    p.uv_crop.resize(2, kNumJoints);
    for (int j = 0; j < kNumJoints; ++j) {
      Eigen::Vector2d q;
      EXPECT_TRUE(crop.camera.project(Eigen::Vector3d(in_crop.col(j)), q));
      p.uv_crop.col(j) = q;
    }
    p.offsets_mm = in_crop.colwise() - in_crop.col(examples::h36m::kPelvis);
    if (bad_sizes) p.offsets_mm.conservativeResize(3, kNumJoints - 1);
    if (not_finite) p.uv_crop(0, 3) = std::nan("");
    p.confidence = Eigen::RowVectorXd::Ones(kNumJoints);
    p.presence = presence;
    return p;
  }
};

template <class Camera>
OracleNetwork(const Camera&, Eigen::Vector2i, Box, Projection, examples::Pose)
    -> OracleNetwork<Camera>;

class PipelineTest : public ::testing::Test {
 protected:
  const examples::Lens& lens = examples::lens("mv_2p4mp_195");
  const DoubleSphere<double> camera = lens.camera();
  const Eigen::Vector2i size{lens.width, lens.height};
  Image<std::uint8_t> image{lens.width, lens.height, 3, 128};

  /// A standing person `distance_mm` from the camera, `off_axis_deg` to the right of the axis.
  examples::Pose person(double distance_mm, double off_axis_deg) const {
    std::mt19937 rng(7);
    examples::Pose pose =
        examples::random_pose(examples::PoseKind::kStanding, examples::average_body(), rng);
    // Body frame: z up, y forward (towards the camera's view). Camera frame: y down, z forward.
    Eigen::Matrix3d R_cam_body;
    R_cam_body << 1, 0, 0, 0, 0, -1, 0, 1, 0;
    const double a = off_axis_deg * EIGEN_PI / 180.0;
    const Eigen::Vector3d at(distance_mm * std::sin(a), 0, distance_mm * std::cos(a));
    const Eigen::Vector3d pelvis = pose.col(examples::h36m::kPelvis);
    return (R_cam_body * (pose.colwise() - pelvis)).colwise() + at;
  }
  Box box_of(const examples::Pose& joints) const { return box_of(camera, joints); }
  template <class Camera>
  Box box_of(const Camera& input, const examples::Pose& joints) const {
    Eigen::Matrix2Xd uv(2, kNumJoints);
    for (int j = 0; j < kNumJoints; ++j) {
      Eigen::Vector2d q;
      EXPECT_TRUE(input.project(Eigen::Vector3d(joints.col(j)), q));
      uv.col(j) = q;
    }
    return examples::person_box(uv, 0.1, size);
  }

  /// The pipeline with an oracle network gives back the true pose, root and 2D joints for
  /// every projection of a person `angle` degrees off the axis of `input`.
  template <class Camera>
  void expect_true_pose(const Camera& input, std::initializer_list<double> angles) const;
};

TEST_F(PipelineTest, RecoversTheTruePoseForEveryProjection) {
  expect_true_pose(camera, {0.0, 45.0, 80.0});
}

template <class Camera>
void PipelineTest::expect_true_pose(const Camera& input,
                                    std::initializer_list<double> angles) const {
  for (const double angle : angles) {
    const examples::Pose truth = person(2500, angle);
    const Box box = box_of(input, truth);
    for (Projection p : kProjections) {
      OracleNetwork net{input, size, box, p, truth};
      PersonOptions options;
      options.projection = p;
      const PersonEstimate e = estimate_person(net, input, image.view(), box, options);
      ASSERT_EQ(net.calls, 1);
      ASSERT_TRUE(e.pose.ok());
      EXPECT_EQ(e.projection, p);
      // Exact input: the solve is a 3x3 linear system in double, so the joints come back to
      // rounding (1e-6 mm at 2.5 m is a relative 4e-10).
      EXPECT_LT((e.pose.joints - truth).cwiseAbs().maxCoeff(), 1e-6)
          << short_name(p) << " at " << angle << " deg";
      EXPECT_LT((e.root_mm() - Eigen::Vector3d(truth.col(examples::h36m::kPelvis))).norm(), 1e-6);
      // The 2D joints carried into the image are the true joints' pixels (to the round trip
      // of project / unproject, well under a micro-pixel).
      for (int j = 0; j < kNumJoints; ++j) {
        Eigen::Vector2d q;
        ASSERT_TRUE(input.project(Eigen::Vector3d(truth.col(j)), q));
        ASSERT_TRUE(e.uv_valid[j]);
        EXPECT_LT((e.uv_input.col(j) - q).norm(), 1e-6);
      }
      EXPECT_EQ(e.crop_rgb.width(), 256);
      EXPECT_GE(e.times.network_ms, 0.0);
    }
  }
}

// The other input models, as AnyCamera: each fitted to the DS lens over its field of view
// (radtan, a pinhole model, over 60 degrees), so that a person stands where the lens sees it.
class PipelineOtherModel : public PipelineTest,
                           public ::testing::WithParamInterface<const char*> {};

TEST_P(PipelineOtherModel, RecoversTheTruePoseForEveryProjection) {
  const std::string model = GetParam();
  ConversionOptions o;
  o.max_angle_deg = model == "radtan" ? 60 : lens.approx_fov_deg / 2;
  const AnyCamera<double> input = convert_camera(camera, lens.width, lens.height, model, o).camera;
  ASSERT_EQ(input.name(), model);
  if (model == "radtan") {
    expect_true_pose(input, {0.0, 30.0});
  } else {
    expect_true_pose(input, {0.0, 45.0, 80.0});
  }
  // The hybrid rule on this camera: a near person's box spans more than 110 degrees (the
  // radtan camera, 120 degrees wide, sees a person 5 m away, whose box spans less).
  const examples::Pose near = model == "radtan" ? person(5000, 0) : person(450, 60);
  const Box near_box = box_of(input, near);
  OracleNetwork net{input, size, near_box, Projection::kDoubleSphere, near};
  const PersonEstimate e = estimate_person(net, input, image.view(), near_box);
  EXPECT_EQ(e.projection,
            e.mbba_rad >= 110 * EIGEN_PI / 180 ? Projection::kDoubleSphere : Projection::kPinhole);
}

INSTANTIATE_TEST_SUITE_P(Pipeline, PipelineOtherModel,
                         ::testing::Values("ucm", "eucm", "fov", "radtan", "omni"));

TEST_F(PipelineTest, HybridRuleFollowsTheBoxAngle) {
  const examples::Pose near = person(450, 60), far = person(5000, 0);
  const Box near_box = box_of(near), far_box = box_of(far);
  OracleNetwork net_far{camera, size, far_box, Projection::kPinhole, far};
  const PersonEstimate e_far = estimate_person(net_far, camera, image.view(), far_box);
  EXPECT_LT(e_far.mbba_rad, 110 * EIGEN_PI / 180);
  EXPECT_EQ(e_far.projection, Projection::kPinhole);
  OracleNetwork net_near{camera, size, near_box, Projection::kDoubleSphere, near};
  const PersonEstimate e_near = estimate_person(net_near, camera, image.view(), near_box);
  EXPECT_GE(e_near.mbba_rad, 110 * EIGEN_PI / 180);
  EXPECT_EQ(e_near.projection, Projection::kDoubleSphere);
  EXPECT_LT((e_near.pose.joints - near).cwiseAbs().maxCoeff(), 1e-6);
}

// A person at the rim of a circular fisheye: the TUM-VI lens's DS shape at f = 267 px, whose
// 195 degree image circle (538 px) lies inside the 1920 x 1200 sensor and whose unprojection
// ends 619 px from the centre. The box of a person 1.5 m away, 90 degrees off the axis, has
// an outer corner beyond that (only the crop's points, the centre and the side midpoints,
// inside): the pipeline still gives the true pose for every projection.
TEST_F(PipelineTest, PersonAtTheRimOfACircularFisheye) {
  DoubleSphere<double>::Params k;
  k << 267, 267, 959.5, 599.5, -0.172, 0.593;
  const DoubleSphere<double> circular(k);
  const examples::Pose truth = person(1500, 90);
  const Box box = box_of(circular, truth);
  Eigen::Vector3d ray;
  int outside = 0;
  for (const Eigen::Vector2d& corner : box.corners()) outside += !circular.unproject(corner, ray);
  ASSERT_GE(outside, 1);
  for (Projection p : kProjections) {
    OracleNetwork net{circular, size, box, p, truth};
    PersonOptions options;
    options.projection = p;
    const PersonEstimate e = estimate_person(net, circular, image.view(), box, options);
    ASSERT_TRUE(e.pose.ok()) << short_name(p);
    EXPECT_LT((e.pose.joints - truth).cwiseAbs().maxCoeff(), 1e-6) << short_name(p);
  }
}

TEST_F(PipelineTest, RefusesBadBoxesAndMalformedOutput) {
  const examples::Pose truth = person(2500, 30);
  const Box box = box_of(truth);
  OracleNetwork net{camera, size, box, Projection::kPinhole, truth};
  PersonOptions options;
  options.projection = Projection::kPinhole;
  const auto message = [&](const Box& b) {
    try {
      estimate_person(net, camera, image.view(), b, options);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(Box{3000, 100, 50, 50}).find("outside the image"), std::string::npos);
  EXPECT_NE(message(Box{-400, 100, 300, 50}).find("outside the image"), std::string::npos);
  EXPECT_NE(message(Box{std::nan(""), 100, 50, 50}).find("finite"), std::string::npos);
  EXPECT_NE(message(Box{100, 100, 0, 50}).find("positive"), std::string::npos);
  // A box reaching far beyond the lens's domain: its corner cannot be unprojected.
  EXPECT_NE(message(Box{-1000, 500, 2200, 200}).find("unproject"), std::string::npos);
  EXPECT_EQ(net.calls, 0);

  net.bad_sizes = true;
  try {
    estimate_person(net, camera, image.view(), box, options);
    ADD_FAILURE() << "no error for a malformed network output";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("the same number"), std::string::npos) << e.what();
  }
  Image<std::uint8_t> grey(lens.width, lens.height, 1);
  EXPECT_THROW(estimate_person(net, camera, grey.view(), box, options), std::invalid_argument);
}

/// A crop aligned to a region of interest (centred on the pelvis's ray, up towards the head's)
/// gives back the true pose for every projection as the box crop does; the crop is the
/// region's: the pelvis at its centre, the head straight above it.
TEST_F(PipelineTest, AlignedCropRecoversTheTruePose) {
  for (const double angle : {0.0, 60.0}) {
    const examples::Pose truth = person(2500, angle);
    const Box box = box_of(truth);
    const auto roi =
        roi_from_rays(truth.col(examples::h36m::kPelvis), truth.col(examples::h36m::kHead));
    ASSERT_TRUE(roi.has_value());
    for (Projection p : kProjections) {
      OracleNetwork net{camera, size, box, p, truth};
      net.roi = roi;
      PersonOptions options;
      options.projection = p;
      const PersonEstimate e =
          estimate_person(net, camera, image.view(), PersonRegion{box, roi}, options);
      ASSERT_TRUE(e.roi.has_value());
      EXPECT_LT((e.pose.joints - truth).cwiseAbs().maxCoeff(), 1e-6) << short_name(p);
      Eigen::Vector2d pelvis, head;
      ASSERT_TRUE(e.crop.camera.project(
          Eigen::Vector3d(e.crop.R_crop_cam * truth.col(examples::h36m::kPelvis)), pelvis));
      ASSERT_TRUE(e.crop.camera.project(
          Eigen::Vector3d(e.crop.R_crop_cam * truth.col(examples::h36m::kHead)), head));
      EXPECT_NEAR((pelvis - Eigen::Vector2d(127.5, 127.5)).norm(), 0, 1e-9);
      EXPECT_NEAR(head.x(), 127.5, 1e-9);
      EXPECT_NEAR(head.y(), 127.5 - 128 / 1.25, 1e-8);  // the oracle's margin, 0.25
    }
  }
}

/// A crowd of three oracles, one per region, in order; one of them can throw, give a NaN or
/// a low presence.
struct Crowd {
  std::vector<OracleNetwork<DoubleSphere<double>>> people;
  int call = 0, fails = -1;
  CropOptions crop_options() const { return people.front().crop_options(); }
  CropPrediction predict(const ImageView<const std::uint8_t>& crop) {
    const int i = call++;
    if (i == fails) throw std::runtime_error("the runtime failed on this crop");
    return people[std::size_t(i)].predict(crop);
  }
};

/// The people of one image each on their own: a network that throws for one of three, a NaN
/// output, a pose below the minimum presence, a region outside the image and an exception that
/// is no std::exception each skip that person with the reason, and the others come back,
/// exact, in their order.
TEST_F(PipelineTest, PeopleAreEstimatedEachOnTheirOwn) {
  const std::vector<examples::Pose> truth{person(2500, -40), person(3000, 10), person(2000, 50)};
  std::vector<PersonRegion> regions;
  Crowd crowd;
  for (const auto& t : truth) {
    regions.push_back({box_of(t), std::nullopt});
    crowd.people.push_back(
        OracleNetwork{camera, size, regions.back().box, Projection::kPinhole, t});
  }
  PeopleOptions options;
  options.person.projection = Projection::kPinhole;
  const auto expect_all_but = [&](const PeopleEstimate& r, std::size_t left_out,
                                  const std::string& reason, bool bad_region) {
    ASSERT_EQ(r.people.size(), 2u);
    ASSERT_EQ(r.skipped.size(), 1u);
    EXPECT_EQ(r.skipped[0].index, left_out);
    EXPECT_NE(r.skipped[0].reason.find(reason), std::string::npos) << r.skipped[0].reason;
    EXPECT_EQ(r.skipped[0].bad_region, bad_region);
    EXPECT_EQ(r.skipped[0].box.x, regions[left_out].box.x);
    for (std::size_t k = 0; k < 2; ++k) {
      const std::size_t i = r.indices[k];
      EXPECT_NE(i, left_out);
      EXPECT_LT((r.people[k].pose.joints - truth[i]).cwiseAbs().maxCoeff(), 1e-6);
    }
    EXPECT_LT(r.indices[0], r.indices[1]);
  };
  crowd.fails = 1;
  expect_all_but(estimate_people(crowd, camera, image.view(), regions, options), 1,
                 "the runtime failed on this crop", false);
  crowd.fails = -1;
  crowd.call = 0;
  crowd.people[2].not_finite = true;
  expect_all_but(estimate_people(crowd, camera, image.view(), regions, options), 2,
                 "the network's output is not finite", false);
  crowd.people[2].not_finite = false;
  crowd.call = 0;
  crowd.people[0].presence = 0.39;
  expect_all_but(estimate_people(crowd, camera, image.view(), regions, options), 0,
                 "presence 0.39 is below the minimum 0.50", false);
  crowd.call = 0;
  options.min_presence = 0.3;
  EXPECT_EQ(estimate_people(crowd, camera, image.view(), regions, options).people.size(), 3u);
  crowd.people[0].presence = 1;
  // A region outside the image: refused before the network runs, so the network's second call
  // is the third person's.
  std::vector<PersonRegion> with_bad = regions;
  with_bad[1].box = Box{5000, 100, 50, 50};
  Crowd shifted{{crowd.people[0], crowd.people[2]}};
  const PeopleEstimate r = estimate_people(shifted, camera, image.view(), with_bad, options);
  ASSERT_EQ(r.skipped.size(), 1u);
  EXPECT_EQ(r.skipped[0].index, 1u);
  EXPECT_TRUE(r.skipped[0].bad_region);
  EXPECT_NE(r.skipped[0].reason.find("outside the image"), std::string::npos);
  ASSERT_EQ(r.people.size(), 2u);
  EXPECT_LT((r.people[1].pose.joints - truth[2]).cwiseAbs().maxCoeff(), 1e-6);
  // Whatever the network throws.
  struct Odd {
    CropOptions crop_options() const { return {}; }
    CropPrediction predict(const ImageView<const std::uint8_t>&) { throw 42; }
  } odd;
  const PeopleEstimate o = estimate_people(odd, camera, image.view(), regions, options);
  EXPECT_TRUE(o.people.empty());
  ASSERT_EQ(o.skipped.size(), 3u);
  EXPECT_NE(o.skipped[2].reason.find("no std::exception"), std::string::npos);
  // A network whose outputs cannot be read is a wrong model, not one person's failure.
  struct WrongModel {
    CropOptions crop_options() const { return {}; }
    CropPrediction predict(const ImageView<const std::uint8_t>&) {
      throw NetworkLayoutError("the output layout does not match");
    }
  } wrong;
  EXPECT_THROW(estimate_people(wrong, camera, image.view(), regions, options), NetworkLayoutError);
  options.min_presence = 1.5;
  EXPECT_THROW(estimate_people(crowd, camera, image.view(), regions, options),
               std::invalid_argument);
}

}  // namespace
}  // namespace fishproj
