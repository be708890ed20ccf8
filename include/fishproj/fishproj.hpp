// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Everything in fishproj's core (Eigen only). The Ceres-based calibration (fishproj/calib/),
/// the file readers (fishproj/io/) and the OpenCV interop (fishproj/interop/) have their own
/// dependencies and are included on their own.
#pragma once

#include "fishproj/camera/any_camera.hpp"
#include "fishproj/camera/batch.hpp"
#include "fishproj/camera/central_cylindrical.hpp"
#include "fishproj/camera/double_sphere.hpp"
#include "fishproj/camera/equidistant.hpp"
#include "fishproj/camera/equidistant_cylindrical.hpp"
#include "fishproj/camera/extended_unified.hpp"
#include "fishproj/camera/field_of_view.hpp"
#include "fishproj/camera/kannala_brandt4.hpp"
#include "fishproj/camera/omnidirectional.hpp"
#include "fishproj/camera/pinhole.hpp"
#include "fishproj/camera/pinhole_radtan.hpp"
#include "fishproj/camera/unified.hpp"
#include "fishproj/geometry/look_at.hpp"
#include "fishproj/pose/absolute_pose.hpp"
#include "fishproj/pose/assignment.hpp"
#include "fishproj/pose/detect_schedule.hpp"
#include "fishproj/pose/extent.hpp"
#include "fishproj/pose/hybrid.hpp"
#include "fishproj/pose/landmark_roi.hpp"
#include "fishproj/pose/metrics.hpp"
#include "fishproj/pose/one_euro.hpp"
#include "fishproj/pose/tracker.hpp"
#include "fishproj/warp/crop_camera.hpp"
#include "fishproj/warp/fused_warp.hpp"
#include "fishproj/warp/image_view.hpp"
#include "fishproj/warp/merge.hpp"
#include "fishproj/warp/roi.hpp"
#include "fishproj/warp/views.hpp"
#include "fishproj/warp/warp_map.hpp"
