# Two double-sphere cameras with their IMU poses (TUM-VI 512x512 intrinsics; poses synthetic).
# The same calibration as basalt_ds_stereo.json.
cam0:
  T_cam_imu:
  - [-0.30335638053896297, -0.5470471996904167, -0.7802014276436395, 0.047]
  - [-0.20488917369744641, 0.8370804524326296, -0.5072639772906821, -0.047]
  - [0.930588702321212, 0.005973061698773319, -0.36601774498795153, -0.068]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [1]
  camera_model: ds
  distortion_coeffs: []
  distortion_model: none
  intrinsics: [-0.172, 0.593, 158.28, 158.27, 254.96, 256.88]
  resolution: [512, 512]
  rostopic: /cam0/image_raw
  timeshift_cam_imu: 0.0
cam1:
  T_cam_imu:
  - [-0.3256757269271098, -0.5349093925322801, -0.7796199475842353, -0.053]
  - [-0.17611293011802295, 0.8444638669202462, -0.5058310126033684, -0.047]
  - [0.9289346353407989, -0.02743572938435887, -0.3692258441894408, -0.07]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0]
  camera_model: ds
  distortion_coeffs: []
  distortion_model: none
  intrinsics: [-0.171, 0.592, 157.91, 157.89, 252.56, 255.02]
  resolution: [512, 512]
  rostopic: /cam1/image_raw
  timeshift_cam_imu: 0.0
