# Kalibr's AprilGrid (kalibr_create_target_pdf --type apriltag --nx 6 --ny 6 --tsize 0.04
# --tspace 0.3): 6 x 6 AprilTags 36h11, ids 0 to 35 row by row from the bottom left.
target_type: 'aprilgrid'
tagCols: 6          # tags per row
tagRows: 6          # tags per column
tagSize: 0.04       # edge of a tag, its black border included [m]
tagSpacing: 0.3     # gap between two tags / tagSize
