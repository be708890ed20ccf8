not a calibration: 1
