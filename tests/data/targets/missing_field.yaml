target_type: 'aprilgrid'
tagCols: 6
tagRows: 6
tagSpacing: 0.3
