target_type: 'circlegrids'
targetCols: 6
targetRows: 7
spacingMeters: 0.02
