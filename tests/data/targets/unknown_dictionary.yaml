target_type: 'charuco'
squaresX: 8
squaresY: 6
squareSize: 0.04
markerSize: 0.03
dictionary: DICT_9X9_100
