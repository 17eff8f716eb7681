set(lab_libs vseg_delaunay)
