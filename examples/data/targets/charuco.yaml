# A ChArUco board (fishproj's description; Kalibr has none): the board that
# cv::aruco::CharucoBoard::create(8, 6, 0.04, 0.03, DICT_5X5_100) draws, 8 x 6 squares with the
# top-left one black and a marker in every white square, ids 0 to 23 row by row from the top
# left. Its 7 x 5 inner corners are calibrated with, ids row by row from the top left.
target_type: 'charuco'
squaresX: 8               # squares per row
squaresY: 6               # squares per column
squareSize: 0.04          # edge of a square [m]
markerSize: 0.03          # edge of a marker, its black border included [m]
dictionary: DICT_5X5_100  # one of OpenCV's predefined dictionaries (cv::aruco::DICT_...)
