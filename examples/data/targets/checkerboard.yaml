# Kalibr's checkerboard: the same board as --rows 6 --cols 9 --square 0.04.
target_type: 'checkerboard'
targetCols: 9             # inner corners per row
targetRows: 6             # inner corners per column
rowSpacingMeters: 0.04    # distance between two rows of corners [m]
colSpacingMeters: 0.04    # distance between two columns of corners [m]
